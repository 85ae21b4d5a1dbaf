# SPDX-License-Identifier: GPL-3.0-or-later
"""Motion beats and the beat alignment score (Bailando's protocol, times in seconds).

Motion beats are the local minima of the mean joint speed after Gaussian smoothing (sigma 5 frames
at 60 fps = 1/12 s). For ballroom dance, whose gliding steps keep the body moving through the beat,
:func:`rise_fall_beats` gives the lowest points of the body's rise and fall instead (the "down" a
waltz takes on its first beat). The beat alignment score is the mean over music beats of
exp(-d^2 / (2 sigma^2)), d the distance to the nearest motion beat, sigma 3 frames at 60 fps = 0.05 s.

The database stores every unit's motion beats (:func:`clip_beats`, :func:`unit_beats`) so that beat
sync and its tempo cost read them instead of finding them again in a composed dance, where the
blends at cuts would make beats of their own.
"""

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

SMOOTH_SECONDS = 5 / 60
BAS_SIGMA_SECONDS = 3 / 60
RISE_FALL_SMOOTH_SECONDS = 0.06
MAX_UNIT_BEATS = 16  # per 2-s unit; minima of a 1/12-s smoothed speed are rarely closer than 0.15 s
STRONG_BEAT = 0.05  # confidence below which a dip is a ripple, not a beat of the unit's pulse
PULSE_CONTEXT_SECONDS = 1.0  # a unit's pulse is read from its beats and this much of the clip each side
SPEED_MINIMA = "joint speed minima"
RISE_FALL = "rise and fall"
BEAT_KINDS = (SPEED_MINIMA, RISE_FALL)  # the database stores the index


def motion_beats(positions: np.ndarray, fps: float) -> np.ndarray:
    """Times (s) of the local minima of the smoothed mean joint speed of positions [T, J, 3]."""
    return speed_minima_beats(positions, fps)[0]


def rise_fall_beats(positions: np.ndarray, fps: float, up_axis: int = 1, prominence: float = 0.005) -> np.ndarray:
    """Times (s) of the lowest points of the body's rise and fall: minima of the smoothed mean joint
    height of positions [T, J, 3] (metres) at least ``prominence`` deep."""
    return rise_fall_beats_with_confidence(positions, fps, up_axis, prominence)[0]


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


def speed_minima_beats(positions: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Local minima of the smoothed mean joint speed of positions [T, J, 3]: times (s), and a
    confidence per beat, how deep the speed dips there (its prominence) against the clip's median
    speed, clipped to [0, 1]."""
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=-1).mean(axis=1) * fps
    smooth = gaussian_filter1d(speed, SMOOTH_SECONDS * fps)
    # find_peaks, unlike a strict comparison with both neighbours, also finds a minimum that falls
    # between two equal samples (it takes the middle of such a plateau).
    minima, props = find_peaks(-smooth, prominence=0.0)
    scale = max(float(np.median(smooth)), 1e-6)
    # A speed sample sits between two frames, hence the half frame.
    return (minima + 0.5) / fps, np.clip(props["prominences"] / scale, 0.0, 1.0)


def rise_fall_beats_with_confidence(positions: np.ndarray, fps: float, up_axis: int = 1, prominence: float = 0.005):
    """The lowest points of the body's rise and fall, minima of the smoothed mean joint height at
    least ``prominence`` (m) deep: times (s), and a confidence per beat, its depth against 2 cm,
    clipped to [0, 1]."""
    height = gaussian_filter1d(positions[:, :, up_axis].mean(axis=1), RISE_FALL_SMOOTH_SECONDS * fps)
    minima, props = find_peaks(-height, distance=max(int(0.2 * fps), 1), prominence=prominence)
    return minima / fps, np.clip(props["prominences"] / 0.02, 0.0, 1.0)


def pulse_irregularity(times: np.ndarray, confidence: np.ndarray) -> float:
    """How unsteady a beat sequence is: the coefficient of variation of its strong beats' intervals
    (infinite with fewer than 4 strong beats)."""
    strong = np.asarray(times)[np.asarray(confidence) >= STRONG_BEAT]
    if len(strong) < 4:
        return float("inf")
    gaps = np.diff(strong)
    return float(np.std(gaps) / max(np.mean(gaps), 1e-9))


def clip_beats(positions: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray, str]:
    """A whole clip's motion beats: times (s), confidences in [0, 1], and which kind they are.

    Joint speed minima are the default: they are the beats a viewer sees, and the ones the beat
    alignment score counts. A gliding style (waltz, slow ballet) keeps the body moving through its
    beats, and its pulse shows as the rise and fall of the body instead; that kind is taken when
    its beats are at least twice as steady (:func:`pulse_irregularity`), since a dancer's beats
    keep a tempo.
    """
    speed = speed_minima_beats(positions, fps)
    rise = rise_fall_beats_with_confidence(positions, fps)
    if pulse_irregularity(*rise) < 0.5 * pulse_irregularity(*speed):
        return rise[0], rise[1], RISE_FALL
    return speed[0], speed[1], SPEED_MINIMA


def unit_beats(times, confidence, starts: np.ndarray, unit_frames: int, fps: float):
    """Per unit starting at frame ``starts`` (of ``unit_frames`` frames at ``fps``): its beats as
    seconds from the unit's start [N, MAX_UNIT_BEATS] (-1 where there is none), their confidences
    (0 there), and the unit's beat interval in seconds (0 for a unit without a pulse).

    The interval is the median gap between the strong beats of the unit and
    ``PULSE_CONTEXT_SECONDS`` of its clip on each side, so a unit with one or two beats still
    knows the tempo its clip was danced at.
    """
    times, confidence = np.asarray(times, dtype=np.float64), np.asarray(confidence, dtype=np.float64)
    n = len(starts)
    beat_times = np.full((n, MAX_UNIT_BEATS), -1.0, dtype=np.float32)
    beat_conf = np.zeros((n, MAX_UNIT_BEATS), dtype=np.float32)
    interval = np.zeros(n, dtype=np.float32)
    strong = times[confidence >= STRONG_BEAT]
    length = unit_frames / fps
    for k, start in enumerate(np.asarray(starts) / fps):
        inside = (times >= start) & (times < start + length)
        # The strongest beats first, when a unit holds more than there is room for.
        order = np.argsort(-confidence[inside], kind="stable")[:MAX_UNIT_BEATS]
        keep = np.sort(np.flatnonzero(inside)[order])
        beat_times[k, : len(keep)] = times[keep] - start
        beat_conf[k, : len(keep)] = confidence[keep]
        near = strong[(strong >= start - PULSE_CONTEXT_SECONDS) & (strong < start + length + PULSE_CONTEXT_SECONDS)]
        if len(near) >= 3:
            interval[k] = np.median(np.diff(near))
    return beat_times, beat_conf, interval
