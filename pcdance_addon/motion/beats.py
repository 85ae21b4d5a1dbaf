# SPDX-License-Identifier: GPL-3.0-or-later
"""Motion beats and the beat alignment score (Bailando's protocol, times in seconds).

Motion beats are the local minima of the mean joint speed after Gaussian smoothing (sigma 5 frames
at 60 fps = 1/12 s). For ballroom dance, whose gliding steps keep the body moving through the beat,
:func:`rise_fall_beats` gives the lowest points of the body's rise and fall instead (the "down" a
waltz takes on its first beat). The beat alignment score is the mean over music beats of
exp(-d^2 / (2 sigma^2)), d the distance to the nearest motion beat, sigma 3 frames at 60 fps = 0.05 s.
"""

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import argrelextrema

SMOOTH_SECONDS = 5 / 60
BAS_SIGMA_SECONDS = 3 / 60
RISE_FALL_SMOOTH_SECONDS = 0.06


def motion_beats(positions: np.ndarray, fps: float) -> np.ndarray:
    """Times (s) of the local minima of the smoothed mean joint speed of positions [T, J, 3]."""
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=-1).mean(axis=1) * fps
    smooth = gaussian_filter1d(speed, SMOOTH_SECONDS * fps)
    minima = argrelextrema(smooth, np.less)[0]
    return (minima + 0.5) / fps  # a speed sample sits between two frames


def rise_fall_beats(positions: np.ndarray, fps: float, up_axis: int = 1, prominence: float = 0.005) -> np.ndarray:
    """Times (s) of the lowest points of the body's rise and fall: minima of the smoothed mean joint
    height of positions [T, J, 3] (metres) at least ``prominence`` deep."""
    from scipy.signal import find_peaks

    height = gaussian_filter1d(positions[:, :, up_axis].mean(axis=1), RISE_FALL_SMOOTH_SECONDS * fps)
    minima, _ = find_peaks(-height, distance=max(int(0.2 * fps), 1), prominence=prominence)
    return minima / fps


def beat_alignment_score(music_beats: np.ndarray, dance_beats: np.ndarray) -> float:
    """Bailando's beat alignment score of music beats against motion beats (both in seconds)."""
    music_beats, dance_beats = np.asarray(music_beats), np.sort(np.asarray(dance_beats))
    if len(music_beats) == 0 or len(dance_beats) == 0:
        return 0.0
    idx = np.clip(np.searchsorted(dance_beats, music_beats), 1, len(dance_beats) - 1)
    nearest = np.minimum(np.abs(dance_beats[idx] - music_beats), np.abs(dance_beats[idx - 1] - music_beats))
    if len(dance_beats) == 1:
        nearest = np.abs(dance_beats[0] - music_beats)
    return float(np.mean(np.exp(-(nearest**2) / (2 * BAS_SIGMA_SECONDS**2))))
