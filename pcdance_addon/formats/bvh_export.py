# SPDX-License-Identifier: GPL-3.0-or-later
"""Write a canonical motion as BVH (metres, y up; Blender's importer reads it at scale 1)."""

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..files import atomic_write
from ..motion.canonical import CanonicalMotion
from ..motion.skeleton import JOINT_NAMES, OFFSETS, children

# Intrinsic Z, X, Y: the order most BVH tools write; Blender's importer reads any order.
ORDER = "ZXY"
_CHANNEL = {"X": "Xrotation", "Y": "Yrotation", "Z": "Zrotation"}
# Tip offsets of the leaves (End Site), so viewers draw the last bones with a length.
_END_SITE = {"l_foot": (0.0, 0.0, 0.05), "r_foot": (0.0, 0.0, 0.05), "head": (0.0, 0.12, 0.0)}
_END_SITE.update({"l_wrist": (0.08, 0.0, 0.0), "r_wrist": (-0.08, 0.0, 0.0)})


def _hierarchy(lines: list[str], joint: int, depth: int) -> None:
    pad = "  " * depth
    name = JOINT_NAMES[joint]
    lines.append(f"{pad}{'ROOT' if joint == 0 else 'JOINT'} {name}")
    lines.append(f"{pad}{{")
    lines.append(f"{pad}  OFFSET {' '.join(f'{v:.6f}' for v in OFFSETS[joint])}")
    rot = " ".join(_CHANNEL[a] for a in ORDER)
    if joint == 0:
        lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {rot}")
    else:
        lines.append(f"{pad}  CHANNELS 3 {rot}")
    kids = children(joint)
    for kid in kids:
        _hierarchy(lines, kid, depth + 1)
    if not kids:
        lines.append(f"{pad}  End Site")
        lines.append(f"{pad}  {{")
        lines.append(f"{pad}    OFFSET {' '.join(f'{v:.6f}' for v in _END_SITE.get(name, (0.0, 0.05, 0.0)))}")
        lines.append(f"{pad}  }}")
    lines.append(f"{pad}}}")


def _depth_first() -> list[int]:
    order: list[int] = []

    def visit(j):
        order.append(j)
        for k in children(j):
            visit(k)

    visit(0)
    return order


def write_bvh(motion: CanonicalMotion, path) -> Path:
    """Write ``motion`` to ``path`` (atomically: a failed write leaves no partial file)."""
    path = Path(path)
    lines = ["HIERARCHY"]
    _hierarchy(lines, 0, 0)
    order = _depth_first()
    n = motion.n_frames
    euler = Rotation.from_matrix(motion.local_rot[:, order].reshape(-1, 3, 3)).as_euler(ORDER, degrees=True)
    channels = np.concatenate([motion.root_pos, euler.reshape(n, -1)], axis=1)
    lines += ["MOTION", f"Frames: {n}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in channels]
    with atomic_write(path, "w") as handle:
        handle.write("\n".join(lines) + "\n")
    return path
