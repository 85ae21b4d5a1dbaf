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


def librosa_click_lag(bpms=(90, 120, 150), sr: int = 22050) -> float:
    """How late (s) librosa's tracker puts its beats on click tracks, where the true beats are known:
    the median over ``bpms`` of the median of (librosa's beat - nearest click). Clicks from
    ``librosa.clicks``, written to and read from a temporary WAV as a song is."""
    import tempfile

    import librosa
    import soundfile as sf

    lags = []
    with tempfile.TemporaryDirectory() as tmp:
        for bpm in bpms:
            truth = np.arange(1.0, 40.0, 60.0 / bpm)
            path = Path(tmp) / f"clicks_{bpm}.wav"
            sf.write(path, librosa.clicks(times=truth, sr=sr, length=int(42 * sr)), sr)
            found = librosa_beats(path)
            lags.append(float(np.median(found - truth[np.abs(found[:, None] - truth[None, :]).argmin(axis=1)])))
    return float(np.median(lags))


def essentia_beats(song: Path) -> np.ndarray | None:
    """Beat times (s) from essentia's multi-feature tracker, or None without essentia."""
    try:
        import essentia.standard as es
    except ImportError:
        return None
    audio = es.MonoLoader(filename=str(song), sampleRate=44100)()
    return np.asarray(es.RhythmExtractor2013(method="multifeature")(audio)[1], dtype=np.float64)
