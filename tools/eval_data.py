# SPDX-License-Identifier: GPL-3.0-or-later
"""Dance with Melody for the evaluation: the encoder issue's split, the test dances with their song
excerpts (features, beats), and the training dances as a motion database.

Each test dance is read with the set's clock correction and offset (tools/dance_with_melody_alignment.json):
skeleton frame i plays at song time start + scale * i / 25 + offset. The excerpt is the song under
the dance, in whole 2-s units; the real dance is resampled onto that clock at 30 fps.
"""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcdance_addon.formats.database import SCHEMA_VERSION, MotionDatabase, build_database, load_database, save_database
from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.music.beats import BEAT_RATES, DEFAULT_TRACKER, track
from pcdance_addon.music.decode import decode
from pcdance_addon.music.features import FRAME_RATE, FRAMES_PER_UNIT, song_frames, unit_count, unit_features
from pcdance_addon.timing import TARGET_FPS
from tools.dance_with_melody import FPS as DANCE_FPS
from tools.dance_with_melody import load_dance
from tools.shared_data import REPO, data_set

STYLES = ("C", "R", "T", "W")
SPLIT = REPO / "tools" / "split.json"
ALIGNMENT = REPO / "tools" / "dance_with_melody_alignment.json"
CACHE = REPO / "build" / "eval"


@dataclass
class TestSong:
    name: str
    style: str  # C, R, T or W
    logmel: np.ndarray  # [N, 1, 96, 200]
    rhythm: np.ndarray  # [N, 2, 200]
    beats: np.ndarray  # s, excerpt time
    real: CanonicalMotion  # the real dance on the excerpt's clock, 30 fps, N units long

    @property
    def n_units(self) -> int:
        return len(self.logmel)


def split(limit_train: int | None = None, limit_test: int | None = None) -> tuple[list[str], list[str]]:
    data = json.loads(SPLIT.read_text())
    return data["train"][:limit_train], data["test"][:limit_test]


VALIDATION_SEED = 1


def validation_split() -> tuple[list[str], list[str]]:
    """The training dances split once more, for choosing synthesis settings without the test dances:
    a fifth of each style with at least three dances (seeded, whole dances) is held out, and the
    database is made of the rest. The encoders were trained on all the training dances, these
    included, so a figure here is a choice's evidence, not a held-out score."""
    train, _ = split()
    rng = np.random.default_rng(VALIDATION_SEED)
    held = []
    for style in STYLES:
        dances = sorted(n for n in train if n.split("_")[1] == style)
        if len(dances) >= 3:
            held += sorted(rng.choice(dances, max(1, round(len(dances) / 5)), replace=False).tolist())
    return [n for n in train if n not in held], held


def _alignment() -> tuple[float, dict]:
    if not ALIGNMENT.exists():
        return 1.0, {}
    data = json.loads(ALIGNMENT.read_text())
    return float(data["time_scale"]), data.get("offsets", {})


def test_song(name: str, max_units: int | None = None) -> TestSong:
    """One held-out dance with the features and beats of the song excerpt under it."""
    folder = data_set("dance-with-melody") / name
    dance = load_dance(folder)
    scale, offsets = _alignment()
    t0 = (dance.start_position or 0) / DANCE_FPS + offsets.get(name, 0.0)
    # On the song's clock the dance lasts scale times longer: resample it as if recorded at 25 / scale.
    real = CanonicalMotion(dance.motion.local_rot, dance.motion.root_pos, DANCE_FPS / scale, dict(dance.motion.source))
    real = real.resampled(TARGET_FPS)
    if t0 < 0:
        # The dance starts before the song's first sample: drop that part of it.
        skip = int(np.ceil(-t0 * TARGET_FPS))
        real = CanonicalMotion(real.local_rot[skip:], real.root_pos[skip:], TARGET_FPS, real.source)
        t0 += skip / TARGET_FPS
    # The product's default tracker: the evaluation scores the beats a user gets.
    song = decode(folder / "audio.mp3", beat_rate=BEAT_RATES[DEFAULT_TRACKER])
    n_song, _ = unit_count(len(song.audio))
    frames = song_frames(song.audio, n_song)
    beats = track(song.beat_audio, frames["onset"], n_song * FRAMES_PER_UNIT, DEFAULT_TRACKER).beats
    first = int(round(t0 * FRAME_RATE))
    n = min(real.n_frames // 60, (frames["onset"].shape[-1] - first) // FRAMES_PER_UNIT)
    if max_units:
        n = min(n, max_units)
    span = slice(first, first + n * FRAMES_PER_UNIT)
    logmel, rhythm = unit_features({k: v[..., span] for k, v in frames.items()}, n)
    excerpt_beats = beats[(beats >= t0) & (beats < t0 + 2.0 * n)] - t0
    real = CanonicalMotion(real.local_rot[: 60 * n], real.root_pos[: 60 * n], TARGET_FPS, real.source)
    return TestSong(name, name.split("_")[1], logmel, rhythm, excerpt_beats, real)


def training_database(names: list[str]) -> tuple[MotionDatabase, np.ndarray]:
    """The training dances as a database (no embeddings), cached, and each unit's style letter."""
    CACHE.mkdir(parents=True, exist_ok=True)
    # The schema version is in the key, so a database from an older add-on is built again.
    key = hashlib.sha256("\n".join([f"schema {SCHEMA_VERSION}", *names]).encode()).hexdigest()[:12]
    path = CACHE / f"train_db_{len(names)}_{key}.npz"
    if path.exists():
        db = load_database(path)
    else:
        motions = []
        for name in names:
            clip = load_dance(data_set("dance-with-melody") / name)
            clip.motion.source["name"] = name
            motions.append(clip.motion)
        db = build_database(motions)
        save_database(db, path)
    styles = np.array([Path(db.sources[int(k)]["name"]).name.split("_")[1] for k in db.source_index])
    return db, styles
