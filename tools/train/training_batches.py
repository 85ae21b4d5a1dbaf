# SPDX-License-Identifier: GPL-3.0-or-later
"""What one training epoch of the encoders draws from the pairs file (tools/data/paired_dataset.py), in
numpy (tools/train/train_encoders.py turns the arrays into tensors).

An epoch draws as many music rows as the training dances have original units, with every style
equally likely and every row of a style equally likely (waltz is 70 % of the units: a balanced
sampler instead of class weights); each drawn pair takes the dance's mirror image half the time and
a gain of 0 to -6 dB on its music unit.
"""

import numpy as np

from pcdance_addon.music.features import DB_RANGE

# The longest run; the cross-validation folds choose how many the final fit trains. 60 because an
# 80-epoch run on a validation split (seed 0, 2026-12-15) had flattened out by epoch 35 to 60.
EPOCHS = 60
GAIN_DB = (-6.0, 0.0)  # per-unit gain of the music: a passage quieter than the song's loudest
MIRROR_CHANCE = 0.5


def balanced_weights(styles: np.ndarray) -> np.ndarray:
    """Draw probabilities over rows that give every style present the same total."""
    styles = np.asarray(styles)
    counts = np.bincount(styles)
    weight = 1.0 / counts[styles]
    return weight / weight.sum()


def draw_epoch(rng: np.random.Generator, rows: np.ndarray, weights: np.ndarray, n: int):
    """``n`` music rows drawn with ``weights``, whether each takes the mirror image, and its gain (dB)."""
    drawn = rng.choice(rows, size=n, p=weights)
    mirror = rng.random(n) < MIRROR_CHANCE
    gain = rng.uniform(*GAIN_DB, size=n)
    return drawn, mirror, gain


def augmented_arrays(data: dict, music_rows, mirror, gain_db) -> tuple[np.ndarray, ...]:
    """log-mel, music rhythm, rot6d and dance rhythm of the drawn pairs: the music rows with the gain
    on their log-mel and RMS rows, and the dance rows under them (the mirror image where ``mirror``)."""
    dance_rows = data["dance_of_music"][music_rows, np.asarray(mirror).astype(np.int64)]
    # Levels are dB / (DB_RANGE / 2) + 1, floored at -1: a gain shifts them. The onset row is a
    # difference of log powers, which a gain does not change.
    shift = (np.asarray(gain_db) / (DB_RANGE / 2)).astype(np.float32)
    logmel = np.maximum(data["music_logmel"][music_rows] + shift[:, None, None, None], -1.0)
    rhythm = data["music_rhythm"][music_rows].copy()
    rhythm[:, 1] = np.maximum(rhythm[:, 1] + shift[:, None], -1.0)
    return logmel, rhythm, data["dance_rot6d"][dance_rows], data["dance_rhythm"][dance_rows]
