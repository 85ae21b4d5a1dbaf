# SPDX-License-Identifier: GPL-3.0-or-later
"""Compose the units of a searched path into one motion (paper section 5.2).

Each unit is placed where the previous one ended: its root starts one frame-step beyond the
previous unit's last root position and its heading continues the previous one's. Consecutive units
of one source clip continue as they were recorded. At every other cut the discontinuity is spread
over ``blend_frames`` frames on both sides (Arikan and Forsyth, ref. [2]): both sides turn towards
the pose halfway between the two boundary poses, with an offset that decays smoothly to nothing,
in rotation space for the joints (rotation vectors of the offset, so it stays a rotation) and
linearly for the root height.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..formats.database import MotionDatabase
from ..motion.canonical import CanonicalMotion
from ..motion.rotation import blend_offsets, raised_cosine, sixd_to_matrix, yaw_matrix, yaw_of
from ..timing import TARGET_FPS, UNIT_FRAMES


@dataclass
class ComposedMotion:
    motion: CanonicalMotion
    cuts: np.ndarray  # frame index of the first frame after each smoothed cut


def unit_rotations(db: MotionDatabase, unit: int) -> np.ndarray:
    """Local rotation matrices [60, 22, 3, 3] of one database unit."""
    return sixd_to_matrix(np.transpose(db.rot6d[unit], (2, 1, 0)))


def compose(db: MotionDatabase, path, blend_frames: int = 4, on_unit=None) -> ComposedMotion:
    """One motion at 30 fps from the database units in ``path``; ``on_unit(fraction)`` is called per unit
    (progress, or a cancel that raises)."""
    path = [int(u) for u in path]
    if not path:
        raise ValueError("an empty path composes no motion")
    rots, roots, cuts = [], [], []
    placement = None  # (turn about +y, shift) that put the previous unit in place
    for k, unit in enumerate(path):
        if on_unit is not None:
            on_unit(k / len(path))
        rot = unit_rotations(db, unit).copy()
        root = db.root_pos[unit].astype(np.float64)
        if k > 0 and _follows(db, path[k - 1], unit):
            turn, shift = placement  # recorded continuation: the same rigid placement as before
        else:
            if k == 0:
                target_pos, target_yaw = root[0] * np.array([1.0, 0.0, 1.0]), yaw_of(rot[0, 0])
            else:
                cuts.append(k * UNIT_FRAMES)
                prev_rot, prev_root = rots[-1], roots[-1]
                step = (prev_root[-1] - prev_root[-2]) * np.array([1.0, 0.0, 1.0])
                target_pos = prev_root[-1] * np.array([1.0, 0.0, 1.0]) + step
                spin = np.angle(np.exp(1j * (yaw_of(prev_rot[-1, 0]) - yaw_of(prev_rot[-2, 0]))))
                target_yaw = yaw_of(prev_rot[-1, 0]) + spin
            turn = yaw_matrix(target_yaw - yaw_of(rot[0, 0]))
            shift = target_pos - turn @ (root[0] * np.array([1.0, 0.0, 1.0]))
        placement = (turn, shift)
        rot[:, 0] = turn @ rot[:, 0]
        rots.append(rot)
        roots.append(root @ turn.T + shift)
    local = np.concatenate(rots)
    root = np.concatenate(roots)
    for cut in cuts:
        _smooth_cut(local, root, cut, blend_frames)
    return ComposedMotion(CanonicalMotion(local, root, TARGET_FPS, {"path": path}), np.array(cuts, dtype=int))


def _follows(db: MotionDatabase, a: int, b: int) -> bool:
    return bool(db.clip_index[a] == db.clip_index[b] and db.frame_end[a] == db.frame_start[b])


def _smooth_cut(local: np.ndarray, root: np.ndarray, cut: int, width: int) -> None:
    """Blend frames [cut - width, cut + width) towards the midpoint of frames cut - 1 and cut, in place."""
    if width < 1:
        return
    a, b = cut - 1, cut
    before = np.arange(a, max(a - width, -1), -1)
    after = np.arange(b, min(b + width, len(local)))
    # The midpoint of each joint's two boundary rotations A and B is A exp(h), h = log(A^-1 B) / 2
    # (slerp at one half), so the offsets that turn A and B onto it are h and -h.
    half = 0.5 * (Rotation.from_matrix(local[a]).inv() * Rotation.from_matrix(local[b])).as_rotvec()
    for frames, offsets in ((before, half), (after, -half)):
        blend_offsets(local, frames, np.arange(len(frames)), offsets, width)
    mid_y = 0.5 * (root[a, 1] + root[b, 1])
    for anchor, step in ((a, -1), (b, 1)):
        delta = mid_y - root[anchor, 1]
        for dist in range(width):
            f = anchor + step * dist
            if 0 <= f < len(root):
                root[f, 1] += raised_cosine(dist, width) * delta
