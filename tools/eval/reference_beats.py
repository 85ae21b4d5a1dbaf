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


def madmom_beats(song: Path) -> np.ndarray:
    """Beat times (s) from madmom's own RNN beat tracker (RNNBeatProcessor, then its DBN), on the
    whole song at once: not through the add-on's chunked front end. Decoded by librosa at 44.1 kHz
    (madmom's own loader needs ffmpeg)."""
    import librosa
    from madmom.audio.signal import Signal
    from madmom.features.beats import DBNBeatTrackingProcessor, RNNBeatProcessor

    y, sr = librosa.load(str(song), sr=44100, mono=True)
    activation = RNNBeatProcessor()(Signal(y, sample_rate=sr, num_channels=1))
    return np.asarray(DBNBeatTrackingProcessor(fps=100)(activation), dtype=np.float64)


AGREE_F = 0.6  # the medoid must agree with one of the other two at this F-measure or more
MEDOID_TRACKERS = ("librosa", "essentia", "madmom")


def medoid_beats(song: Path, found: dict | None = None) -> dict:
    """The beat rule's reference: of librosa's, essentia's and madmom's RNN beats, the tracker with
    the highest mean F-measure (70 ms, mir_eval) against the other two. ``judged`` is False when it
    agrees with neither of them at F >= 0.6 (the song's beat is ambiguous: reported, not judged), or
    when a tracker is missing. ``found`` may give a tracker's beats already known (by name).

    Returns {"tracker", "beats", "judged", "f" (pairwise F by "a/b"), "reason"}."""
    import mir_eval

    found = dict(found or {})
    trackers = {"librosa": librosa_beats, "essentia": essentia_beats, "madmom": madmom_beats}
    for name in MEDOID_TRACKERS:
        if name not in found:
            found[name] = trackers[name](song)
    missing = [name for name in MEDOID_TRACKERS if found[name] is None]
    if missing:
        return {"tracker": None, "beats": None, "judged": False, "f": {}, "reason": f"{', '.join(missing)} missing"}
    pair_f = {}
    for a in MEDOID_TRACKERS:
        for b in MEDOID_TRACKERS:
            if a < b:
                pair_f[f"{a}/{b}"] = float(mir_eval.beat.f_measure(found[a], found[b], f_measure_threshold=0.07))

    def f(a, b):
        return pair_f[f"{min(a, b)}/{max(a, b)}"]

    mean_f = {a: np.mean([f(a, b) for b in MEDOID_TRACKERS if b != a]) for a in MEDOID_TRACKERS}
    medoid = max(MEDOID_TRACKERS, key=lambda a: mean_f[a])
    best = max(f(medoid, b) for b in MEDOID_TRACKERS if b != medoid)
    judged = best >= AGREE_F
    reason = "" if judged else f"{medoid} agrees with neither other tracker (best F {best:.2f} < {AGREE_F})"
    return {"tracker": medoid, "beats": found[medoid], "judged": judged, "f": pair_f, "reason": reason}
