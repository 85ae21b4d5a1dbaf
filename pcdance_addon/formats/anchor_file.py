# SPDX-License-Identifier: GPL-3.0-or-later
"""Anchor poses on disk: the one anchor file format that the command line, batch mode and the add-on read.

    {"version": 2,
     "anchors": [{"frame": 121, "enabled": true,
                  "bones": {"l_knee": [w, x, y, z], "spine3": [w, x, y, z], ...}},
                 {"time": 7.5, "bones": {...}}]}

Each anchor has either ``frame`` (a scene frame, the song starting at frame 1) or ``time`` (seconds
from the song's start), never both. ``bones`` holds each bone's rotation relative to its rest, as a
quaternion w, x, y, z (Blender's Pose Mode order); a bone left out stays at rest. On an armature the
names are its bones. On the command line, which has no armature, they are the canonical joints
(``pcdance_addon.motion.skeleton.JOINT_NAMES``), whose rest frames are the canonical skeleton's
(world axes, y up, T-pose), and frames count at the BVH's 30 fps.

Older files are converted on reading. A file without a ``version`` is version 1. Version 1 as batch
mode wrote it (``frame`` and ``bones``) is version 2 without ``time``; version 1 of the core's own
form (``time`` in seconds and ``rotations`` as x, y, z, w quaternions of canonical joints) becomes
``time`` and ``bones``.
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputFileError
from ..files import atomic_write, read_json
from ..timing import SONG_START_FRAME, song_frame, song_seconds

VERSION = 2
READABLE_VERSIONS = (1, 2)


@dataclass
class PoseAnchor:
    """One anchor: where it sits (``frame`` or ``time``) and bone rotations (w, x, y, z) by bone name."""

    frame: int | None = None
    bones: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    enabled: bool = True
    time: float | None = None

    def seconds(self, fps: float, start: int = SONG_START_FRAME) -> float:
        """Song time (s) of the anchor in a scene of ``fps`` frames per second, its song from ``start``."""
        return self.time if self.time is not None else song_seconds(self.frame, fps, start)

    def scene_frame(self, fps: float, start: int = SONG_START_FRAME) -> int:
        """The scene frame of the anchor at ``fps``, the song from ``start`` (a time is rounded to the
        nearest frame)."""
        return self.frame if self.frame is not None else song_frame(self.time, fps, start)

    def label(self) -> str:
        """How the user knows the anchor, for messages."""
        return f"frame {self.frame}" if self.frame is not None else f"time {self.time:g} s"


def save_anchor_file(anchors: list[PoseAnchor], path) -> Path:
    """Write ``anchors`` to ``path`` atomically, in the current version."""
    items = []
    for a in anchors:
        item = {"frame": a.frame} if a.frame is not None else {"time": float(a.time)}
        item["enabled"] = a.enabled
        item["bones"] = {k: [round(float(x), 8) for x in q] for k, q in a.bones.items()}
        items.append(item)
    with atomic_write(Path(path), "w") as handle:
        json.dump({"version": VERSION, "anchors": items}, handle, indent=1)
    return Path(path)


def _is_number(value) -> bool:
    # JSON's true and false are not numbers, although Python's bool is an int.
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _quaternion(path, where: str, name: str, quat, order: str) -> tuple[float, float, float, float]:
    ok = isinstance(quat, list) and len(quat) == 4 and all(_is_number(v) for v in quat)
    if not ok or not all(math.isfinite(v) for v in quat) or math.hypot(*quat) < 1e-6:
        raise InputFileError(path, f"{where}, bone '{name}': needs a non-zero quaternion [{order}]")
    norm = math.hypot(*quat)
    q = tuple(float(v) / norm for v in quat)
    return q if order == "w, x, y, z" else (q[3], q[0], q[1], q[2])


def _where(item) -> tuple[int | None, float | None]:
    """The item's frame and time, converted from either form; raises ValueError with the reason."""
    has_frame, has_time = "frame" in item, "time" in item
    if has_frame == has_time:
        raise ValueError("needs either a whole-number 'frame' or a 'time' in seconds, not both")
    if has_frame:
        if not isinstance(item["frame"], int) or isinstance(item["frame"], bool):
            raise ValueError("'frame' must be a whole number")
        return item["frame"], None
    if not _is_number(item["time"]) or not math.isfinite(item["time"]) or item["time"] < 0:
        raise ValueError("'time' must be a number of seconds, zero or more")
    return None, float(item["time"])


def load_anchor_file(path, bone_names=None, owner: str = "the armature") -> list[PoseAnchor]:
    """Read an anchor file of any readable version; every problem names the file, the anchor and the bone.

    ``bone_names`` (the armature's bones, or the canonical joints) lets a misspelt bone be named, as a
    bone that ``owner`` does not have.
    """
    path = Path(path)
    data = read_json(path, "anchor file")
    if not isinstance(data, dict) or not isinstance(data.get("anchors"), list):
        raise InputFileError(path, "needs an 'anchors' list")
    version = data.get("version", 1)  # version 1 files were allowed to leave it out
    if not _is_number(version) or version not in READABLE_VERSIONS:
        raise InputFileError(path, f"anchor file version {version!r}; this add-on reads versions 1 and 2")
    known = set(bone_names) if bone_names is not None else None
    anchors, seen = [], set()
    for k, item in enumerate(data["anchors"]):
        where = f"anchor {k}"
        if not isinstance(item, dict):
            raise InputFileError(path, f"{where} must be an object")
        try:
            frame, time = _where(item)
        except ValueError as exc:
            raise InputFileError(path, f"{where}: {exc}") from None
        key = ("frame", frame) if frame is not None else ("time", time)
        if key in seen:
            raise InputFileError(path, f"{where}: a second anchor at {key[0]} {key[1]}")
        seen.add(key)
        # Version 1 of the core's form kept canonical rotations as x, y, z, w under 'rotations'.
        old_form = "rotations" in item and "bones" not in item
        bones = item.get("rotations" if old_form else "bones", {})
        if not isinstance(bones, dict):
            raise InputFileError(path, f"{where}: 'bones' must map bone names to [w, x, y, z]")
        enabled = item.get("enabled", True)
        if not isinstance(enabled, bool):
            raise InputFileError(path, f"{where}: 'enabled' must be true or false")
        order = "x, y, z, w" if old_form else "w, x, y, z"
        parsed = {}
        for name, quat in bones.items():
            if known is not None and name not in known:
                raise InputFileError(path, f"{where}: {owner} has no bone '{name}'")
            parsed[name] = _quaternion(path, where, name, quat, order)
        anchors.append(PoseAnchor(frame, parsed, enabled, time))
    return anchors
