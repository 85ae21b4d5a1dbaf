# SPDX-License-Identifier: GPL-3.0-or-later
"""Music analysis, the first stage of the pipeline: any song in, the paper's features and beats out."""

import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import InputFileError
from ..timing import UNIT_SECONDS
from .beat_grid import AS_TRACKED, regrid
from .beats import BEAT_RATES, beat_features, tempo_from_beats, track
from .decode import decode
from .features import FRAMES_PER_UNIT, song_frames, unit_count, unit_features
from .trackers import DEFAULT_TRACKER, check_tracker

SILENT_LEVEL = -0.5
BEAT_SOUND_FRAMES = 5  # 50 ms either side at 100 fps


@dataclass
class MusicAnalysis:
    """Everything later stages need from a song. Arrays have a leading unit axis N."""

    path: str
    duration: float  # seconds of audio (before padding)
    logmel: np.ndarray  # [N, 1, 96, 200]
    rhythm: np.ndarray  # [N, 2, 200] onset strength, RMS energy
    beat_feature: np.ndarray  # [N, 32] what the rhythm pseudo-labels are clustered on
    last_unit_partial: bool
    beats: np.ndarray  # beat times, seconds
    tempo_bpm: float
    tracker: str
    beat_activation: np.ndarray  # [N * 200] at 100 fps
    timings: dict = field(default_factory=dict)  # seconds per stage: decode, features, beats
    warnings: list = field(default_factory=list)
    beats_per_bar: int = 0  # 3 or 4 as the downbeat decoder heard it (BeatNet's); 0: unknown
    beat_grid: str = AS_TRACKED  # how the tracker's beats were moved (beat_grid.py)

    @property
    def n_units(self) -> int:
        return int(self.logmel.shape[0])

    def summary(self) -> dict:
        return {
            "path": self.path,
            "duration": round(self.duration, 3),
            "units": self.n_units,
            "last_unit_partial": self.last_unit_partial,
            "tempo_bpm": round(self.tempo_bpm, 2),
            "beats": int(len(self.beats)),
            "tracker": self.tracker,
            "beats_per_bar": self.beats_per_bar,
            "timings": {k: round(v, 3) for k, v in self.timings.items()},
            "warnings": self.warnings,
            "beat_grid": self.beat_grid,
        }

    def on_grid(self, grid: str) -> "MusicAnalysis":
        """This analysis with its beats moved onto ``grid`` (beat_grid.BEAT_GRIDS) and its tempo
        from them; itself for the tracker's own beats. The cached analysis is never changed."""
        if grid == AS_TRACKED and self.beat_grid == AS_TRACKED:
            return self
        if self.beat_grid != AS_TRACKED:
            raise ValueError(f"the beats are already on the grid '{self.beat_grid}'")
        beats = regrid(self.beats, grid, self.duration)
        return replace(self, beats=beats, tempo_bpm=tempo_from_beats(beats), beat_grid=grid)


def analyze(path, tracker: str = DEFAULT_TRACKER, progress=None) -> MusicAnalysis:
    """Analyse the song at ``path``, its beats by ``tracker`` (see ``beats.TRACKERS``).
    ``progress(stage, fraction)`` reports long work.

    Raises InputFileError for a file that is missing, empty, not audio, truncated, silent or shorter
    than one 2-s unit, and SettingError for a tracker that is unknown or not installed.
    """
    check_tracker(tracker)

    def report(stage):
        return (lambda done, total=1.0: progress(stage, done / total if total else 0.0)) if progress else None

    t0 = time.perf_counter()
    song = decode(path, beat_rate=BEAT_RATES[tracker], progress=report("decode"))
    if song.duration < UNIT_SECONDS:
        raise InputFileError(path, f"{song.duration:.2f} s long, shorter than one {UNIT_SECONDS:.0f}-s unit")
    t1 = time.perf_counter()
    n_units, partial = unit_count(len(song.audio))
    frames = song_frames(song.audio, n_units, progress=report("features"))
    logmel, rhythm = unit_features(frames, n_units)
    t2 = time.perf_counter()
    # Both rates start at t = 0, so activation frame k is feature frame k; the activation is
    # zero-filled to the padded length.
    n_frames = n_units * FRAMES_PER_UNIT
    bt = track(song.beat_audio, frames["onset"], n_frames, tracker, progress=report("beats"))
    beats = bt.beats[bt.beats < song.duration]
    # The DBN keeps a steady pulse going through silence; a beat where nothing sounds is not one to
    # dance on. RMS levels map -80..0 dB to -1..1, so -0.5 is 60 dB below the song's loudest frame.
    # The loudest frame within BEAT_SOUND_FRAMES of the beat counts: a tracker on 20-ms frames may
    # put a click's beat a frame before its first sample.
    rms = frames["rms"]
    near = np.clip(
        np.round(beats * 100).astype(int)[:, None] + np.arange(-BEAT_SOUND_FRAMES, BEAT_SOUND_FRAMES + 1),
        0,
        len(rms) - 1,
    )
    beats = beats[rms[near].max(axis=1) > SILENT_LEVEL]
    t3 = time.perf_counter()
    warnings = list(song.warnings)
    if len(beats) < 2:
        warnings.append("fewer than two beats found: the song has no steady pulse to dance to")
    return MusicAnalysis(
        path=str(path),
        duration=song.duration,
        logmel=logmel,
        rhythm=rhythm,
        beat_feature=beat_features(bt.activation, n_units, FRAMES_PER_UNIT),
        last_unit_partial=partial,
        beats=beats,
        tempo_bpm=tempo_from_beats(beats),  # of the beats kept: where sound is
        tracker=bt.tracker,
        beat_activation=bt.activation,
        timings={"decode": t1 - t0, "features": t2 - t1, "beats": t3 - t2},
        warnings=warnings,
        beats_per_bar=bt.beats_per_bar if len(beats) >= 2 else 0,
    )


_CACHE: dict = {}
_CACHE_SIZE = 4
_LOCK = threading.Lock()
_RUNNING: dict = {}  # key -> Event set when the thread analysing that song ends
WAIT_POLL_SECONDS = 0.1


def analyze_cached(path, tracker: str = DEFAULT_TRACKER, progress=None) -> MusicAnalysis:
    """:func:`analyze`, remembered per file (path, size, modification time) and tracker for this process.

    Choosing a song in the UI analyses it to show its tempo; generating then reuses that analysis
    instead of decoding the song again. A changed file is analysed anew. Safe across threads: a
    caller that asks for a song another thread is analysing waits for that analysis (reporting
    ``progress("waiting for the song analysis", 0)`` meanwhile, so it can still be cancelled)
    instead of starting a second one.
    """
    p = Path(path)
    try:
        stat = p.stat()
    except OSError:
        return analyze(path, tracker, progress=progress)  # analyze raises the clear error
    key = (str(p.resolve()), stat.st_size, stat.st_mtime_ns, tracker)
    while True:
        with _LOCK:
            if key in _CACHE:
                if progress:
                    progress("analysis", 1.0)
                return _CACHE[key]
            running = _RUNNING.get(key)
            if running is None:
                _RUNNING[key] = threading.Event()
                break
        while not running.wait(WAIT_POLL_SECONDS):
            if progress:
                progress("waiting for the song analysis", 0.0)
        # That analysis ended: cached now, or it failed or was cancelled and this caller tries.
    try:
        analysis = analyze(path, tracker, progress=progress)
        with _LOCK:
            if len(_CACHE) >= _CACHE_SIZE:
                _CACHE.pop(next(iter(_CACHE)))
            _CACHE[key] = analysis
        return analysis
    finally:
        with _LOCK:
            _RUNNING.pop(key).set()
