# SPDX-License-Identifier: GPL-3.0-or-later
"""The motion database file: the units of the motion graph, their features and their provenance.

One ``.npz`` file (numpy's zip of arrays, compressed). ``schema_version`` and the skeleton it was
built on are inside; :func:`load_database` refuses a file of another version or with arrays of the
wrong shape, naming the file and the array. :func:`save_database` writes to a temporary file beside
the target and renames it into place, so a failed build never leaves a partial database.
"""

import hashlib
import json
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from ..errors import InputFileError
from ..files import atomic_write
from ..motion.beats import MAX_UNIT_BEATS
from ..motion.canonical import CanonicalMotion
from ..motion.mirror import clip_name, mirrored
from ..motion.skeleton import CANONICAL, JOINT_NAMES, N_JOINTS, SkeletonSpec
from ..motion.units import UnitArrays, cut_units
from ..timing import TARGET_FPS, UNIT_FRAMES

# 4: every unit carries its motion intensity (the energy term); 3: its motion beats (beat sync)
SCHEMA_VERSION = 4
# What each version added, for the message that asks an older database to be rebuilt.
ADDED_IN = {3: "their motion beats, which beat sync needs", 4: "their motion intensity, which the energy term needs"}
REBUILD_HINT = (
    "rebuild it from its motion files: `python -m pcdance_addon build-db FILES... --out DB` or, in Blender, "
    "PC-Dance > Motion Database > Build from BVH Files / Build from Selected Armatures"
)


# name -> shape after the unit axis (None = any length).
UNIT_ARRAYS = {
    "rot6d": (6, N_JOINTS, UNIT_FRAMES),
    "root_pos": (UNIT_FRAMES, 3),
    "positions": (UNIT_FRAMES, N_JOINTS, 3),
    "rhythm": (5, UNIT_FRAMES),
    "liveness": (),
    "intensity": (),
    "first_pose": (N_JOINTS, 3),
    "last_pose": (N_JOINTS, 3),
    "first_vel": (N_JOINTS, 3),
    "last_vel": (N_JOINTS, 3),
    "frame_start": (),
    "frame_end": (),
    "source_index": (),
    "clip_index": (),
    "beat_times": (MAX_UNIT_BEATS,),
    "beat_confidence": (MAX_UNIT_BEATS,),
    "beat_interval": (),
    "beat_kind": (),
}


@dataclass
class MotionDatabase:
    """Units (arrays with a leading unit axis, see ``UNIT_ARRAYS``) plus the sources they came from.

    ``sources`` is a list of dicts: name, path, license, style, fps, frames, rig, and ``mirrored``
    for the left-right mirror image of another source. ``clip_index`` numbers the clips, so that
    consecutive units of one clip are known as natural graph edges.
    """

    rot6d: np.ndarray
    root_pos: np.ndarray
    positions: np.ndarray
    rhythm: np.ndarray
    liveness: np.ndarray
    intensity: np.ndarray
    first_pose: np.ndarray
    last_pose: np.ndarray
    first_vel: np.ndarray
    last_vel: np.ndarray
    frame_start: np.ndarray
    frame_end: np.ndarray
    source_index: np.ndarray
    clip_index: np.ndarray
    beat_times: np.ndarray
    beat_confidence: np.ndarray
    beat_interval: np.ndarray
    beat_kind: np.ndarray
    sources: list
    skeleton: SkeletonSpec = CANONICAL
    fps: float = TARGET_FPS
    hop: int = UNIT_FRAMES
    # The dance encoder's embeddings of every unit, and the SHA-256 of the encoder files that made
    # them (empty when the database was built without encoders).
    style_embedding: np.ndarray | None = None
    rhythm_embedding: np.ndarray | None = None
    content_sha256: str = ""  # SHA-256 of the unit arrays, written by save_database (the graph cache key)
    encoder_sha256: str = ""

    @property
    def n_units(self) -> int:
        return int(self.rot6d.shape[0])

    def summary(self) -> dict:
        """Unit count, minutes of motion and per-source unit counts, for people and for --json."""
        counts = np.bincount(self.source_index, minlength=len(self.sources))
        return {
            "units": self.n_units,
            "minutes": self.n_units * self.hop / self.fps / 60.0,
            "unit_seconds": UNIT_FRAMES / self.fps,
            "sources": [
                {"name": s["name"], "style": s.get("style", ""), "license": s.get("license", ""), "units": int(n)}
                for s, n in zip(self.sources, counts, strict=True)
            ],
        }


def build_database(
    motions: list[CanonicalMotion], hop: int = UNIT_FRAMES, progress=None, mirror: bool = False
) -> MotionDatabase:
    """Cut every motion into units and gather them into one database.

    Each motion's ``source`` dict must hold at least 'name'; 'path', 'license', 'style', 'fps',
    'frames' and 'rig' are kept when present. With ``mirror`` every motion's left-right mirror image
    is added as a source of its own (named "... (mirrored)"): twice the material for the search and
    the beat warp. ``progress(done, total)`` is called after each clip.
    """
    if not motions:
        raise ValueError("no motions to build a database from")
    if mirror:
        motions = [m for motion in motions for m in (motion, mirrored(motion))]
    parts: list[UnitArrays] = []
    sources, source_idx, clip_idx = [], [], []
    names: dict[str, int] = {}
    for k, motion in enumerate(motions):
        info = dict(motion.source)
        units = cut_units(motion, hop, info.get("path", info.get("name", "")))
        key = info.get("name") or info.get("path") or f"clip{k}"
        if key not in names:
            names[key] = len(sources)
            sources.append({"name": key, **{f: info[f] for f in info if f != "name"}})
        parts.append(units)
        source_idx.append(np.full(len(units.liveness), names[key], dtype=np.int64))
        clip_idx.append(np.full(len(units.liveness), k, dtype=np.int64))
        if progress:
            progress(k + 1, len(motions))
    arrays = {f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(UnitArrays)}
    return MotionDatabase(
        **arrays,
        source_index=np.concatenate(source_idx),
        clip_index=np.concatenate(clip_idx),
        sources=_jsonable(sources),
        hop=hop,
    )


def _jsonable(obj):
    return json.loads(json.dumps(obj, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))


def mirror_twins(db: MotionDatabase) -> np.ndarray:
    """Each unit's mirror image in ``db`` (the unit at the same frames of the source marked
    ``mirrored`` whose name is this one's plus " (mirrored)", and back), -1 where it has none."""
    twins = np.full(db.n_units, -1, dtype=np.int64)
    by_name = {s["name"]: k for k, s in enumerate(db.sources)}
    for k, source in enumerate(db.sources):
        original = by_name.get(clip_name(source["name"])) if source.get("mirrored") else None
        if original is None or original == k:
            continue
        mine, theirs = np.flatnonzero(db.source_index == k), np.flatnonzero(db.source_index == original)
        if len(mine) != len(theirs) or not np.array_equal(db.frame_start[mine], db.frame_start[theirs]):
            continue  # not cut the same way: no unit has a twin to count
        twins[mine], twins[theirs] = theirs, mine
    return twins


def content_hash(db: MotionDatabase) -> str:
    """SHA-256 of the unit arrays (what the motion graph is built from): the graph cache's key.

    Stored in the file at build time, so using a database never hashes it again.
    """
    digest = hashlib.sha256()
    for name in UNIT_ARRAYS:
        array = np.ascontiguousarray(getattr(db, name))
        digest.update(f"{name}{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def save_database(db: MotionDatabase, path) -> Path:
    """Write ``db`` to ``path`` atomically (temporary file, then rename), with its content hash."""
    path = Path(path)
    db.content_sha256 = content_hash(db)
    payload = {name: getattr(db, name) for name in UNIT_ARRAYS}
    payload.update(
        schema_version=np.array(SCHEMA_VERSION),
        fps=np.array(db.fps),
        hop=np.array(db.hop),
        unit_frames=np.array(UNIT_FRAMES),
        skeleton_names=np.array(db.skeleton.names),
        skeleton_parents=np.array(db.skeleton.parents),
        skeleton_offsets=np.asarray(db.skeleton.offsets),
        sources_json=np.array(json.dumps(db.sources)),
        encoder_sha256=np.array(db.encoder_sha256),
        content_sha256=np.array(db.content_sha256),
    )
    if db.style_embedding is not None:
        payload.update(style_embedding=db.style_embedding, rhythm_embedding=db.rhythm_embedding)
    with atomic_write(path) as handle:
        np.savez_compressed(handle, **payload)
    return path


def load_database(path) -> MotionDatabase:
    """Read a database file, checking its schema version, skeleton and every array's shape."""
    path = Path(path)
    if not path.exists():
        raise InputFileError(path, "motion database file not found")
    try:
        with np.load(path, allow_pickle=False) as data:
            content = {key: data[key] for key in data.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise InputFileError(path, f"not a PC-Dance motion database (cannot be read as .npz: {exc})") from None
    if "schema_version" not in content:
        raise InputFileError(path, "not a PC-Dance motion database (no schema_version)")
    version = int(content["schema_version"])
    if version < SCHEMA_VERSION:
        lacking = ADDED_IN[min(v for v in ADDED_IN if v > version)]
        raise InputFileError(
            path,
            f"database schema version {version} was built before units carried {lacking} "
            f"(this add-on reads version {SCHEMA_VERSION}); {REBUILD_HINT}",
        )
    if version != SCHEMA_VERSION:
        raise InputFileError(
            path,
            f"database schema version {version} is newer than this add-on reads ({SCHEMA_VERSION}): update PC-Dance",
        )
    missing = [k for k in (*UNIT_ARRAYS, "skeleton_names", "skeleton_parents", "sources_json") if k not in content]
    if missing:
        raise InputFileError(path, f"database lacks the arrays {', '.join(missing)}")
    skeleton = SkeletonSpec(
        tuple(str(n) for n in content["skeleton_names"]),
        tuple(int(p) for p in content["skeleton_parents"]),
        content["skeleton_offsets"],
    )
    if not skeleton.matches_canonical():
        raise InputFileError(path, f"database skeleton is not the canonical {len(JOINT_NAMES)}-joint one")
    n_units = content["rot6d"].shape[0]
    for name, shape in UNIT_ARRAYS.items():
        if content[name].shape != (n_units, *shape):
            raise InputFileError(path, f"array '{name}' has shape {content[name].shape}, expected {(n_units, *shape)}")
    sources = json.loads(str(content["sources_json"]))
    if n_units and (content["source_index"].min() < 0 or content["source_index"].max() >= len(sources)):
        raise InputFileError(path, "a unit names a source the database does not list")
    for name in (
        "rot6d",
        "positions",
        "root_pos",
        "rhythm",
        "intensity",
        "beat_times",
        "beat_confidence",
        "beat_interval",
    ):
        if not np.isfinite(content[name]).all():
            raise InputFileError(path, f"array '{name}' holds NaN or infinity")
    embeddings = {}
    if "style_embedding" in content:
        for name in ("style_embedding", "rhythm_embedding"):
            if content[name].shape != (n_units, 32) or not np.isfinite(content[name]).all():
                raise InputFileError(path, f"array '{name}' has shape {content[name].shape} or non-finite values")
            embeddings[name] = content[name]
    db = MotionDatabase(
        **{name: content[name] for name in UNIT_ARRAYS},
        sources=sources,
        skeleton=skeleton,
        fps=float(content["fps"]),
        hop=int(content["hop"]),
        encoder_sha256=str(content.get("encoder_sha256", "")),
        **embeddings,
    )
    # A file written before the hash was stored gets it computed once, here.
    db.content_sha256 = str(content["content_sha256"]) if "content_sha256" in content else content_hash(db)
    return db
