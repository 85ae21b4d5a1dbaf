# SPDX-License-Identifier: GPL-3.0-or-later
"""Where a song repeats itself: which 2-s units come back (a chorus, a riff played again).

The search lets a dance come back where its music does and nowhere else (search.py,
``music_repeats``). A unit repeats an earlier one when the music around both is alike: the
log-mel spectrum's mean and spread over each unit (the 96 bands of music.features, standardised
over the song's units), compared by cosine similarity, averaged along the diagonal over the unit
and its two neighbours (a section comes back, not a lone bar), at least ``REPEAT_SIMILARITY`` and
``MIN_LAG_UNITS`` earlier. Standardising makes the similarity relative to the song: in a song that
sounds the same throughout, only what is closer than the rest counts.
"""

import numpy as np

# Cosine similarity of two units' standardised spectra, averaged over three units along the
# diagonal, above which the later repeats the earlier. Not tuned: on 4 of get-music.sh's songs and 2
# Dance with Melody validation songs 0 to 1.8 % of unit pairs reach it; 0.9 only 0 to 0.2 %.
REPEAT_SIMILARITY = 0.8
MIN_LAG_UNITS = 4  # 8 s: a unit 2 to 6 s earlier is the same passage going on, not a repeat
CONTEXT_UNITS = 1  # units on each side that must match too


def unit_repeats(logmel: np.ndarray) -> np.ndarray:
    """[N, N] booleans from the song's log-mel units [N, 1, 96, F]: True at (t, s), s < t, where
    unit t repeats unit s."""
    logmel = np.asarray(logmel)
    if logmel.ndim != 4:
        raise ValueError(f"log-mel units have shape {logmel.shape}, expected [units, 1, bands, frames]")
    n = len(logmel)
    out = np.zeros((n, n), dtype=bool)
    if n <= MIN_LAG_UNITS:
        return out
    bands = logmel[:, 0]  # float32 kept as it is: an hour of it is 140 MB, twice that in float64
    features = np.concatenate([bands.mean(axis=2, dtype=np.float64), bands.std(axis=2, dtype=np.float64)], axis=1)
    features = (features - features.mean(axis=0)) / (features.std(axis=0) + 1e-9)
    features /= np.linalg.norm(features, axis=1, keepdims=True) + 1e-9
    similarity = features @ features.T
    # Along the diagonal: unit t against s, t - 1 against s - 1 and t + 1 against s + 1.
    smooth = np.zeros_like(similarity)
    count = np.zeros_like(similarity)
    for k in range(-CONTEXT_UNITS, CONTEXT_UNITS + 1):
        lo, hi = max(0, -k), min(n, n - k)
        smooth[lo:hi, lo:hi] += similarity[lo + k : hi + k, lo + k : hi + k]
        count[lo:hi, lo:hi] += 1
    smooth /= count
    t, s = np.tril_indices(n, k=-MIN_LAG_UNITS)
    out[t, s] = smooth[t, s] >= REPEAT_SIMILARITY
    return out
