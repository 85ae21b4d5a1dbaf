# SPDX-License-Identifier: GPL-3.0-or-later
"""Anchor poses of a rig, as a pipeline writes them: scene frames and pose-bone rotations by bone name.

    {"version": 1,
     "anchors": [{"frame": 121, "enabled": true,
                  "bones": {"l_knee": [w, x, y, z], "spine3": [w, x, y, z], ...}}, ...]}

Rotations are the bones' own pose rotations as Blender shows them in Pose Mode (quaternion
w, x, y, z, relative to the bone's rest); a bone left out keeps its rest pose. Frames are scene
frames, the song starting at frame 1. This is what the add-on stores on an armature when the user
presses Add Anchor, and what batch mode's ``--anchors`` reads. (The core's own ``anchors`` format
holds canonical-skeleton rotations at times in seconds instead.)
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputFileError
from ..files import atomic_write
from .anchors import anchor_items

VERSION = 1


@dataclass
class PoseAnchor:
    frame: int
    bones: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    enabled: bool = True


def save_pose_anchors(anchors: list[PoseAnchor], path) -> Path:
    """Write ``anchors`` to ``path`` atomically."""
    data = {
        "version": VERSION,
        "anchors": [
            {
                "frame": a.frame,
                "enabled": a.enabled,
                "bones": {k: [round(float(x), 8) for x in q] for k, q in a.bones.items()},
            }
            for a in anchors
        ],
    }
    with atomic_write(Path(path), "w") as handle:
        json.dump(data, handle, indent=1)
    return Path(path)


def load_pose_anchors(path, bone_names=None) -> list[PoseAnchor]:
    """Read an anchor file; ``bone_names`` (the rig's bones) lets a misspelt bone be named in the error."""
    path = Path(path)
    known = set(bone_names) if bone_names is not None else None
    anchors, frames = [], set()
    for k, item in enumerate(anchor_items(path, VERSION)):
        where = f"anchor {k}"
        if not isinstance(item, dict) or not isinstance(item.get("frame"), int) or isinstance(item["frame"], bool):
            raise InputFileError(path, f"{where} needs a whole-number 'frame'")
        if item["frame"] in frames:
            raise InputFileError(path, f"{where}: a second anchor at frame {item['frame']}")
        frames.add(item["frame"])
        bones = item.get("bones", {})
        if not isinstance(bones, dict):
            raise InputFileError(path, f"{where}: 'bones' must map bone names to [w, x, y, z]")
        parsed = {}
        for name, quat in bones.items():
            if known is not None and name not in known:
                raise InputFileError(path, f"{where}: the armature has no bone '{name}'")
            ok = isinstance(quat, list) and len(quat) == 4 and all(isinstance(v, (int, float)) for v in quat)
            if not ok or not all(math.isfinite(v) for v in quat) or math.hypot(*quat) < 1e-6:
                raise InputFileError(path, f"{where}, bone '{name}': needs a non-zero quaternion [w, x, y, z]")
            norm = math.hypot(*quat)
            parsed[name] = tuple(float(v) / norm for v in quat)
        anchors.append(PoseAnchor(item["frame"], parsed, bool(item.get("enabled", True))))
    return anchors
