# SPDX-License-Identifier: GPL-3.0-or-later
"""The paper's per-unit music features (section 5.1), from 16 kHz mono audio, with librosa.

A unit is 2 s = 32000 samples = 200 frames of hop 160 (100 frames per second, the same grid as
madmom's beat activation). Frames are centred (frame k at sample 160 k), so unit u holds frames
200 u .. 200 u + 199. The song is zero-padded to whole units; the last unit is flagged partial.

One normalisation for all three curves: levels are relative to the song's own loudest frame, so a
quiet master and a loud one give the same features:
- log-mel [1, 96, 200]: 96 mel bands (n_fft 512, up to 8 kHz) in dB below the song's loudest
  band-frame, floored at -80 dB, mapped linearly to [-1, 1];
- rhythm [2, 200]: row 0 the onset strength with SuperFlux vibrato suppression (Böck and Widmer
  2013: a maximum filter of 3 mel bands across frequency, difference at lag 2), divided by the
  song's 99th percentile and clipped to [0, 2]; row 1 the RMS energy in dB below the song's loudest
  frame, floored at -80 dB, mapped to [-1, 1].
"""

import numpy as np

from .decode import FEATURE_SR

HOP = 160
N_FFT = 512
N_MELS = 96
FRAMES_PER_UNIT = 200
UNIT_SAMPLES = HOP * FRAMES_PER_UNIT  # 32000 = 2 s
FRAME_RATE = FEATURE_SR / HOP  # 100 frames per second
DB_RANGE = 80.0


CHUNK_FRAMES = 1500  # 15 s: features go chunk by chunk, so long songs stay in bounded memory and a cancel acts fast
# Samples of context each side of a chunk: more than half the largest FFT (1024) plus the onset lag,
# and a whole number of hops so the chunk's frames fall on the song's frame grid.
CONTEXT_HOPS = 13


def unit_count(n_samples: int) -> tuple[int, bool]:
    """Units needed to cover ``n_samples`` and whether the last one is partial (zero-padded)."""
    return max(1, int(np.ceil(n_samples / UNIT_SAMPLES))), n_samples % UNIT_SAMPLES != 0


def unit_intensity(rhythm: np.ndarray) -> np.ndarray:
    """Each unit's loudness ranked within its song, [N] in [0, 1] (0 the quietest, 1 the loudest).

    From the rhythm features [N, 2, 200]: the mean onset strength (how much happens) and the mean
    RMS level (how loud it is), each ranked over the song's units, and their mean ranked again.
    Ranks, so a quiet master and a loud one, or a song that is loud throughout, get the same
    spread of calm and lively passages (the energy term, synthesis/costs.py).
    """
    from scipy.stats import rankdata

    rhythm = np.asarray(rhythm, dtype=np.float64)
    if rhythm.ndim != 3 or rhythm.shape[1] != 2:
        raise ValueError(f"rhythm features have shape {rhythm.shape}, expected [units, 2, frames]")
    per_unit = rhythm.mean(axis=2)  # [N, 2]: onset strength, RMS level
    return fractional_ranks(rankdata(per_unit, axis=0).mean(axis=1))


def fractional_ranks(values: np.ndarray) -> np.ndarray:
    """Ranks of ``values`` scaled to [0, 1], ties sharing their mean rank (0.5 for a single value)."""
    from scipy.stats import rankdata

    values = np.asarray(values, dtype=np.float64)
    if len(values) < 2:
        return np.full(len(values), 0.5)
    return (rankdata(values) - 1.0) / (len(values) - 1.0)


def _level(power_db: np.ndarray) -> np.ndarray:
    return np.maximum(power_db, -DB_RANGE) / (DB_RANGE / 2) + 1.0


def _raw_frames(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mel power [96, F], onset strength [F] and RMS [F] of ``y``, frames centred every hop."""
    import librosa

    mel = librosa.feature.melspectrogram(
        y=y, sr=FEATURE_SR, n_fft=N_FFT, hop_length=HOP, n_mels=N_MELS, fmax=FEATURE_SR / 2, center=True
    )
    # The onset curve's log-mel is built here, not inside onset_strength: its default 80-dB floor is
    # relative to the loudest bin of the excerpt, which would make chunks differ from the whole song.
    onset_mel = librosa.feature.melspectrogram(
        y=y, sr=FEATURE_SR, n_fft=1024, hop_length=HOP, n_mels=138, fmin=27.5, fmax=8000, center=True
    )
    onset = librosa.onset.onset_strength(
        S=librosa.power_to_db(onset_mel, top_db=None), sr=FEATURE_SR, hop_length=HOP, n_fft=1024, lag=2, max_size=3
    )
    rms = librosa.feature.rms(y=y, frame_length=N_FFT, hop_length=HOP, center=True)[0]
    return mel, onset, rms


def song_frames(audio: np.ndarray, n_units: int, progress=None) -> dict[str, np.ndarray]:
    """Frame-level curves of the song zero-padded to ``n_units`` units: 'logmel' [96, F], 'onset' [F],
    'rms' [F], F = 200 per unit. Computed in 15-s chunks with context, which gives the frames a
    whole-song pass would (the tests compare the two)."""
    n_frames = n_units * FRAMES_PER_UNIT
    mel = np.empty((N_MELS, n_frames), dtype=np.float32)
    onset = np.empty(n_frames, dtype=np.float32)
    rms = np.empty(n_frames, dtype=np.float32)
    ctx = CONTEXT_HOPS * HOP
    for first in range(0, n_frames, CHUNK_FRAMES):
        last = min(first + CHUNK_FRAMES, n_frames)
        lo, hi = first * HOP - ctx, last * HOP + ctx
        piece = np.zeros(hi - lo, dtype=np.float32)  # zeros outside the song, as centred framing pads
        a, b = max(lo, 0), min(hi, len(audio))
        if b > a:
            piece[a - lo : b - lo] = audio[a:b]
        m, o, r = _raw_frames(piece)
        sl = slice(CONTEXT_HOPS, CONTEXT_HOPS + last - first)
        mel[:, first:last], onset[first:last], rms[first:last] = m[:, sl], o[sl], r[sl]
        if progress:
            progress(last / n_frames)
    import librosa

    logmel = _level(librosa.power_to_db(mel, ref=float(mel.max()) or 1.0, top_db=None))
    scale = np.percentile(onset, 99)
    onset = np.clip(onset / scale, 0.0, 2.0) if scale > 0 else np.zeros_like(onset)
    rms_level = _level(librosa.amplitude_to_db(rms, ref=float(rms.max()) or 1.0, top_db=None))
    return {"logmel": logmel.astype(np.float32), "onset": onset.astype(np.float32), "rms": rms_level.astype(np.float32)}


def unit_features(frames: dict[str, np.ndarray], n_units: int) -> tuple[np.ndarray, np.ndarray]:
    """Cut frame curves into units: log-mel [N, 1, 96, 200] and rhythm [N, 2, 200]."""
    f = FRAMES_PER_UNIT
    logmel = frames["logmel"][:, : n_units * f].reshape(N_MELS, n_units, f).transpose(1, 0, 2)[:, None]
    rhythm = np.stack([frames["onset"], frames["rms"]])[:, : n_units * f].reshape(2, n_units, f).transpose(1, 0, 2)
    return np.ascontiguousarray(logmel), np.ascontiguousarray(rhythm)
