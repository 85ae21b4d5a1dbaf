# SPDX-License-Identifier: GPL-3.0-or-later
"""Beats from trackers the add-on does not use, for checks independent of its analysis: librosa's
own tracker on librosa's own decoding, and essentia's (AGPL, installed only for the checks)."""

from pathlib import Path

import numpy as np


def librosa_beats(song: Path) -> np.ndarray:
    """Beat times (s) from librosa's own tracker, on the song decoded by librosa at 22.05 kHz."""
    import librosa

    y, sr = librosa.load(str(song), sr=22050, mono=True)
    _, frames = librosa.beat.beat_track(y=y, sr=sr, units="frames")
    return librosa.frames_to_time(frames, sr=sr)


def essentia_beats(song: Path) -> np.ndarray | None:
    """Beat times (s) from essentia's multi-feature tracker, or None without essentia."""
    try:
        import essentia.standard as es
    except ImportError:
        return None
    audio = es.MonoLoader(filename=str(song), sampleRate=44100)()
    return np.asarray(es.RhythmExtractor2013(method="multifeature")(audio)[1], dtype=np.float64)
