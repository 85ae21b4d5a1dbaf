# SPDX-License-Identifier: GPL-3.0-or-later
"""Generated audio with known beats: click tracks at given times, and bars of 3 or 4 with an accented
first beat. The beat tracker's check (``tools.checks.check_beat_tracker``) and the tests use them."""

import numpy as np


def click_track(beat_times, duration, sr=44100):
    """Short 1 kHz clicks at the given times (s), mono float32."""
    y = np.zeros(int(duration * sr), dtype=np.float32)
    n = int(0.03 * sr)
    click = (np.sin(2 * np.pi * 1000 * np.arange(n) / sr) * np.exp(-np.arange(n) / (0.006 * sr))).astype(np.float32)
    for t in beat_times:
        i = int(round(t * sr))
        y[i : i + n] += click[: len(y) - i]
    return 0.5 * y


def bar_track(bpm: float, beats_per_bar: int, seconds: float = 30.0, sr: int = 44100) -> np.ndarray:
    """Oom-pah-pah: a loud high click with a bass note on each bar's first beat, softer clicks on the rest."""
    y = np.zeros(int(seconds * sr), dtype=np.float32)
    t = np.arange(int(0.08 * sr)) / sr
    beat, k = 60.0 / bpm, 0
    while k * beat < seconds - 0.2:
        down = k % beats_per_bar == 0
        note = (1.0 if down else 0.4) * np.sin(2 * np.pi * (880 if down else 440) * t) * np.exp(-t / 0.02)
        if down:
            note += 0.8 * np.sin(2 * np.pi * 110 * t) * np.exp(-t / 0.05)
        i = int(k * beat * sr)
        y[i : i + len(t)] += note[: len(y) - i].astype(np.float32)
        k += 1
    return 0.5 * y
