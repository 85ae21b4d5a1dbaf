# SPDX-License-Identifier: GPL-3.0-or-later
"""Anchor poses on disk: a JSON file the Blender layer writes and the command line reads.

    {"version": 1, "anchors": [{"time": 3.5, "rotations": {"pelvis": [x, y, z, w], ...}}, ...]}

Rotations are canonical local rotations as quaternions (scipy's x, y, z, w order); a joint left
out keeps its rest (identity) rotation.
"""

import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputFileError
from ..files import atomic_write, read_json
from ..motion.skeleton import JOINT_INDEX, JOINT_NAMES, N_JOINTS
from ..synthesis.synthesize import Anchor

VERSION = 1


def save_anchors(anchors: list[Anchor], path) -> Path:
    """Write ``anchors`` to ``path`` atomically."""
    path = Path(path)
    data = {
        "version": VERSION,
        "anchors": [
            {
                "time": float(a.time),
                "rotations": {
                    name: [round(float(v), 8) for v in Rotation.from_matrix(a.local_rot[j]).as_quat()]
                    for j, name in enumerate(JOINT_NAMES)
                },
            }
            for a in anchors
        ],
    }
    with atomic_write(path, "w") as handle:
        json.dump(data, handle, indent=1)
    return path


def anchor_items(path, version: int = VERSION) -> list:
    """The 'anchors' list of an anchor file (either format), after checking the file's shape and version."""
    data = read_json(path, "anchor file")
    if not isinstance(data, dict) or not isinstance(data.get("anchors"), list):
        raise InputFileError(path, "needs an 'anchors' list")
    if data.get("version", version) != version:
        raise InputFileError(path, f"anchor file version {data.get('version')}, this add-on reads {version}")
    return data["anchors"]


def load_anchors(path) -> list[Anchor]:
    """Read an anchor file; every problem names the file, the anchor and the joint."""
    path = Path(path)
    anchors = []
    for k, item in enumerate(anchor_items(path)):
        where = f"anchor {k}"
        if not isinstance(item, dict) or not isinstance(item.get("time"), (int, float)):
            raise InputFileError(path, f"{where} needs a numeric 'time' (seconds)")
        if not np.isfinite(item["time"]):
            raise InputFileError(path, f"{where}: time is not finite")
        rot = np.broadcast_to(np.eye(3), (N_JOINTS, 3, 3)).copy()
        for name, quat in (item.get("rotations") or {}).items():
            if name not in JOINT_INDEX:
                raise InputFileError(path, f"{where}: '{name}' is not a canonical joint")
            q = np.asarray(quat, dtype=np.float64) if isinstance(quat, list) else np.zeros(0)
            if q.shape != (4,) or not np.isfinite(q).all() or np.linalg.norm(q) < 1e-6:
                raise InputFileError(path, f"{where}, joint '{name}': needs a non-zero quaternion [x, y, z, w]")
            rot[JOINT_INDEX[name]] = Rotation.from_quat(q).as_matrix()
        anchors.append(Anchor(float(item["time"]), rot))
    return anchors
