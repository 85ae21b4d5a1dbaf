# SPDX-License-Identifier: GPL-3.0-or-later
"""Dance with Melody for the evaluation: the encoder issue's split, the test dances with their song
excerpts (features, beats), and the training dances as a motion database.

Each test dance is read with the set's clock correction and offset (tools/data/dance_with_melody_alignment.json):
skeleton frame i plays at song time start + scale * i / 25 + offset. The excerpt is the song under
the dance, in whole 2-s units; the real dance is resampled onto that clock at 30 fps. The per-dance
offsets were chosen to maximise BAS, so each test song also carries the dance read without them
(``real_untuned``: the pairing's start position and the clock scale alone), for a real row that is
not tuned on the metric it is scored with.

Beats of the excerpt from three trackers: the add-on's default (``beats``, what PC-Dance dances to),
madmom's and librosa's own (``beats_madmom``, ``beats_librosa``), the evaluation's BAS columns.
"""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcdance_addon.files import atomic_write
from pcdance_addon.formats.database import SCHEMA_VERSION, MotionDatabase, build_database, load_database, save_database
from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.music.beats import BEAT_RATES, track
from pcdance_addon.music.decode import decode
from pcdance_addon.music.features import FRAME_RATE, FRAMES_PER_UNIT, song_frames, unit_count, unit_features
from pcdance_addon.music.trackers import DEFAULT_TRACKER
from pcdance_addon.timing import TARGET_FPS
from tools.data.dance_with_melody import FPS as DANCE_FPS
from tools.data.dance_with_melody import clock_alignment, load_dance, on_song_clock
from tools.data.shared_data import REPO, SPLIT_FILE, data_set
from tools.eval.reference_beats import librosa_beats, medoid_beats

STYLES = ("C", "R", "T", "W")
CACHE = REPO / "build" / "eval"


@dataclass
class TestSong:
    name: str
    style: str  # C, R, T or W
    logmel: np.ndarray  # [N, 1, 96, 200]
    rhythm: np.ndarray  # [N, 2, 200]
    beats: np.ndarray  # s, excerpt time: the add-on's default tracker
    real: CanonicalMotion  # the real dance on the excerpt's clock, 30 fps, N units long
    beats_madmom: np.ndarray = None  # s, excerpt time
    beats_librosa: np.ndarray = None  # s, excerpt time: librosa.beat.beat_track on the song itself
    real_untuned: CanonicalMotion = None  # the real dance without the BAS-tuned offset, N units long
    # s, excerpt time: the beat rule's reference (reference_beats.medoid_beats), None where the three
    # trackers do not agree on the song (reported, not judged); ``rule`` says which tracker and why.
    beats_rule: np.ndarray | None = None
    rule: dict = None

    @property
    def n_units(self) -> int:
        return len(self.logmel)


def split(limit_train: int | None = None, limit_test: int | None = None) -> tuple[list[str], list[str]]:
    """The evaluation's database dances (every dance outside the test split, which are also the
    encoders' training dances) and the test dances, from tools/data/split.json."""
    data = json.loads(SPLIT_FILE.read_text())
    return sorted(data["train"] + data.get("validation", []))[:limit_train], data["test"][:limit_test]


def validation_split() -> tuple[list[str], list[str]]:
    """The dances outside the test split, split once more (tools/data/split.json: 'train' and
    'validation'), for choosing synthesis settings without the test dances: the database is made of
    the 'train' dances, the validation dances are the songs. The encoders trained on both (their
    epochs come from cross-validation folds), so a figure here is a choice's evidence, not a
    held-out score."""
    data = json.loads(SPLIT_FILE.read_text())
    return data["train"], data["validation"]


def test_song(name: str, max_units: int | None = None) -> TestSong:
    """One held-out dance with the features and beats of the song excerpt under it."""
    folder = data_set("dance-with-melody") / name
    dance = load_dance(folder)
    scale, offsets = clock_alignment()
    start = (dance.start_position or 0) / DANCE_FPS
    t0 = start + offsets.get(name, 0.0)
    real, t0 = on_song_clock(dance.motion, scale, t0, TARGET_FPS)
    # The product's default tracker: PC-Dance dances to the beats a user gets.
    song = decode(folder / "audio.mp3", beat_rate=BEAT_RATES[DEFAULT_TRACKER])
    n_song, _ = unit_count(len(song.audio))
    frames = song_frames(song.audio, n_song)
    beats = track(song.beat_audio, frames["onset"], n_song * FRAMES_PER_UNIT, DEFAULT_TRACKER).beats
    madmom = decode(folder / "audio.mp3", beat_rate=BEAT_RATES["madmom"]).beat_audio
    beats_madmom = track(madmom, frames["onset"], n_song * FRAMES_PER_UNIT, "madmom").beats
    beats_librosa = librosa_beats(folder / "audio.mp3")
    rule = medoid_beats(folder / "audio.mp3", {"librosa": beats_librosa})
    first = int(round(t0 * FRAME_RATE))
    n = min(real.n_frames // 60, (frames["onset"].shape[-1] - first) // FRAMES_PER_UNIT)
    if max_units:
        n = min(n, max_units)
    span = slice(first, first + n * FRAMES_PER_UNIT)
    logmel, rhythm = unit_features({k: v[..., span] for k, v in frames.items()}, n)

    def excerpt(times):
        return times[(times >= t0) & (times < t0 + 2.0 * n)] - t0

    real = CanonicalMotion(real.local_rot[: 60 * n], real.root_pos[: 60 * n], TARGET_FPS, real.source)
    # The same dance placed by its start position alone: at that placement, the same excerpt's clock.
    untuned, u0 = on_song_clock(dance.motion, scale, start, TARGET_FPS)
    lead = int(round((t0 - u0) * TARGET_FPS))  # frames of the untuned dance before the excerpt starts
    idx = np.clip(np.arange(60 * n) + lead, 0, untuned.n_frames - 1)
    untuned = CanonicalMotion(untuned.local_rot[idx], untuned.root_pos[idx], TARGET_FPS, untuned.source)
    return TestSong(
        name,
        name.split("_")[1],
        logmel,
        rhythm,
        excerpt(beats),
        real,
        beats_madmom=excerpt(beats_madmom),
        beats_librosa=excerpt(beats_librosa),
        real_untuned=untuned,
        beats_rule=excerpt(rule["beats"]) if rule["judged"] else None,
        rule={k: rule[k] for k in ("tracker", "judged", "reason")},
    )


def song_tempo(name: str) -> float:
    """A Dance with Melody song's tempo (bpm): the median beat interval of librosa's own tracker on
    the whole song, cached in build/eval (the style baselines' one input)."""
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"tempo_{name}.json"
    if path.exists():
        return float(json.loads(path.read_text())["bpm"])
    beats = librosa_beats(data_set("dance-with-melody") / name / "audio.mp3")
    bpm = 60.0 / float(np.median(np.diff(beats))) if len(beats) > 1 else float("nan")
    with atomic_write(path, "w") as handle:
        json.dump({"bpm": bpm}, handle)
    return bpm


def training_database(names: list[str], mirror: bool = False) -> tuple[MotionDatabase, np.ndarray]:
    """The training dances as a database (no embeddings), cached, and each unit's style letter;
    ``mirror`` adds every dance's left-right mirror image (as the shipped database does)."""
    CACHE.mkdir(parents=True, exist_ok=True)
    # The schema version is in the key, so a database from an older add-on is built again.
    parts = [f"schema {SCHEMA_VERSION}", *names] + (["mirrored"] if mirror else [])
    key = hashlib.sha256("\n".join(parts).encode()).hexdigest()[:12]
    path = CACHE / f"train_db_{len(names)}_{key}.npz"
    if path.exists():
        db = load_database(path)
    else:
        motions = []
        for name in names:
            clip = load_dance(data_set("dance-with-melody") / name)
            clip.motion.source["name"] = name
            motions.append(clip.motion)
        db = build_database(motions, mirror=mirror)
        save_database(db, path)
    styles = np.array([Path(db.sources[int(k)]["name"]).name.split("_")[1] for k in db.source_index])
    return db, styles
