# SPDX-License-Identifier: GPL-3.0-or-later
"""Compose the units of a searched path into one motion (paper section 5.2).

Each unit is placed where the previous one ended: its root starts one frame-step beyond the
previous unit's last root position and its heading continues the previous one's. Consecutive units
of one source clip continue as they were recorded. At every other cut the discontinuity is spread
over ``blend_frames`` frames on both sides (after Arikan and Forsyth, ref. [2], whose blend evens out
the pose): each side's motion is carried on to the instant between the two boundary frames, and
both sides take half of the gap there, in pose and in velocity, with an offset that fades out over
the blend (``rotation.quintic_fade``). So the joined motion keeps its speed through the cut instead
of stalling on a shared midpoint pose. The offsets are rotation vectors for the joints (applied in
each joint's own frame, so they stay rotations) and metres for the root.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..formats.database import MotionDatabase
from ..motion.canonical import CanonicalMotion
from ..motion.rotation import quintic_fade, sixd_to_matrix, yaw_matrix, yaw_of
from ..timing import TARGET_FPS, UNIT_FRAMES
from .settings import BLEND_FRAMES


@dataclass
class ComposedMotion:
    motion: CanonicalMotion
    cuts: np.ndarray  # frame index of the first frame after each smoothed cut


def unit_rotations(db: MotionDatabase, unit: int) -> np.ndarray:
    """Local rotation matrices [60, 22, 3, 3] of one database unit."""
    return sixd_to_matrix(np.transpose(db.rot6d[unit], (2, 1, 0)))


def compose(db: MotionDatabase, path, blend_frames: int = BLEND_FRAMES, on_unit=None) -> ComposedMotion:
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
        if db.frame_start[unit] == 0:
            _hold_opening_frame(rot, root)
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


def _hold_opening_frame(rot: np.ndarray, root: np.ndarray) -> None:
    """Give a clip's first frame its second frame's pose, in place (the root steps back by the next
    step). A take may open on its calibration pose: every CMU salsa take in the default database
    does, a T-pose 16 to 18 m/s from the dance in one frame, which flashed on screen wherever a dance
    cut into a clip's first unit and which a cut's velocity would carry into the frames around it."""
    rot[0] = rot[1]
    root[0] = 2.0 * root[1] - root[2]


def _follows(db: MotionDatabase, a: int, b: int) -> bool:
    return bool(db.clip_index[a] == db.clip_index[b] and db.frame_end[a] == db.frame_start[b])


def _smooth_cut(local: np.ndarray, root: np.ndarray, cut: int, width: int) -> None:
    """Spread the jump in pose and velocity between frames cut - 1 and cut over ``width`` frames on
    each side, in place."""
    if width < 1:
        return
    a, b = cut - 1, cut
    if a < 1 or b + 1 >= len(local):
        return  # no velocity on one side: the composed path's cuts are always a unit inside
    # Each side's per-frame velocity at its boundary (rotation vectors in the joint's own frame).
    v_before = _turn_between(local[a - 1], local[a])
    v_after = _turn_between(local[b], local[b + 1])
    # Each side carried on half a frame, to the instant of the cut; the gap is what turns the after
    # side's pose there onto the before side's.
    met_before = Rotation.from_matrix(local[a]) * Rotation.from_rotvec(0.5 * v_before)
    met_after = Rotation.from_matrix(local[b]) * Rotation.from_rotvec(-0.5 * v_after)
    gap = (met_after.inv() * met_before).as_rotvec()
    root_v_before, root_v_after = root[a] - root[a - 1], root[b + 1] - root[b]
    root_gap = (root[a] + 0.5 * root_v_before) - (root[b] - 0.5 * root_v_after)
    steps = np.arange(width)
    h0, h1 = quintic_fade(steps + 0.5, width)  # frame k of a side is k + 1/2 frames from the cut
    for side, frames in ((1.0, b + steps), (-1.0, a - steps)):
        keep = (frames >= 0) & (frames < len(local))
        frames, p, v = frames[keep], h0[keep], width * h1[keep]
        # The after side takes +gap/2 and the before side -gap/2; both move their velocity half way to
        # the other's (the slope is the same seen from either side, as distance runs away from the cut).
        offsets = side * 0.5 * gap * p[:, None, None] + 0.5 * (v_before - v_after) * v[:, None, None]
        turn = Rotation.from_rotvec(offsets.reshape(-1, 3)).as_matrix().reshape(len(frames), -1, 3, 3)
        local[frames] = local[frames] @ turn
        root[frames] += side * 0.5 * root_gap * p[:, None] + 0.5 * (root_v_before - root_v_after) * v[:, None]


def _turn_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation vectors [J, 3] of a^-1 b, joint by joint: b seen from a."""
    return (Rotation.from_matrix(a).inv() * Rotation.from_matrix(b)).as_rotvec()
