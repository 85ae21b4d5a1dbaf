# SPDX-License-Identifier: GPL-3.0-or-later
"""Foot lock: a foot planted on the floor stays where it landed (PC-Dance's own, beyond the paper).

Cut-and-blend dances slide their feet: a unit's contact seldom lines up with the next unit's, beat
sync plays the material faster or slower than recorded, and much of the motion capture slides on
its own. The lock works on the canonical motion, so every rig gets the same feet before
retargeting:

- **Contacts** come from the motion itself, per foot and frame: the lower of the ankle (less its
  height above the sole) and the toe within ``CONTACT_HEIGHT`` of the floor, and the slower of the
  two moving at most ``CONTACT_SPEED`` over it; median-filtered over ``MEDIAN_FRAMES`` and runs
  shorter than ``MIN_CONTACT_FRAMES`` dropped, as EDGE (Tseng et al. 2023) and orangeduck's
  Motion-Matching label their contacts from height and speed.
- **The lock.** Each contact run holds the ankle at one place: its mean position over the run (the
  place it slid around; holding the landing point instead doubles the largest reach). Two-bone IK
  on hip, knee and ankle moves it there; the ankle keeps its world rotation, so the foot keeps its
  angle on the floor. The hold blends in over the ``BLEND_FRAMES`` before the run and out over
  those after it, while the foot is in the air (``lock_offsets``).
- **The knee** bends only in its own plane and never straightens past the rest pose: a target
  beyond ``REACH`` of the leg's length is pulled in to it (the foot then slides by what the leg
  cannot reach, rather than the knee snapping straight). A knee the material bends backwards, past
  its rest pose, comes out of the IK bent the normal way.
- **Timing** is untouched: the lock changes where a foot is, never when anything happens, so beat
  sync's beats stay where the warp put them.
"""

import numpy as np
from scipy.ndimage import median_filter
from scipy.spatial.transform import Rotation

from .canonical import CanonicalMotion
from .features import ANKLE_ABOVE_SOLE
from .rotation import raised_cosine, swing_between
from .skeleton import JOINT_INDEX, OFFSETS, PARENTS, joint_positions, world_rotations

CONTACT_HEIGHT = 0.05  # m: a foot lower than this may be planted ...
CONTACT_SPEED = 0.5  # m/s: ... if it moves over the floor no faster than this
MEDIAN_FRAMES = 5  # at 30 fps, 1/6 s: one noisy frame neither starts nor ends a contact
MIN_CONTACT_FRAMES = 3  # a shorter touch is a tap, not a plant
BLEND_FRAMES = 4  # frames on each side of a contact over which the hold fades in and out
CHUNK_FRAMES = 9000  # 5 minutes at 30 fps: the IK's working set
REACH = 0.995  # share of the leg's length a locked ankle may be from the hip: the knee never locks straight

LEGS = (
    ("l_hip", "l_knee", "l_ankle", "l_foot"),
    ("r_hip", "r_knee", "r_ankle", "r_foot"),
)


def contacts(positions: np.ndarray, fps: float) -> np.ndarray:
    """Per frame and foot (left, right), whether the foot is planted: [T, 2] booleans from world
    joint positions [T, 22, 3] (metres, y up, floor at 0)."""
    positions = np.asarray(positions, dtype=np.float64)
    out = np.zeros((len(positions), len(LEGS)), dtype=bool)
    if len(positions) < 2:
        return out
    vel = np.gradient(positions[..., [0, 2]], 1.0 / fps, axis=0)
    ground_speed = np.linalg.norm(vel, axis=-1)
    for leg, (_, _, ankle, toe) in enumerate(LEGS):
        a, t = JOINT_INDEX[ankle], JOINT_INDEX[toe]
        height = np.minimum(positions[:, a, 1] - ANKLE_ABOVE_SOLE, positions[:, t, 1])
        speed = np.minimum(ground_speed[:, a], ground_speed[:, t])
        planted = (height < CONTACT_HEIGHT) & (speed < CONTACT_SPEED)
        planted = median_filter(planted.astype(np.uint8), size=MEDIAN_FRAMES, mode="nearest").astype(bool)
        for start, end in _runs(planted):
            if end - start < MIN_CONTACT_FRAMES:
                planted[start:end] = False
        out[:, leg] = planted
    return out


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of every run of True in ``flags``, end exclusive."""
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def lock_offsets(ankle: np.ndarray, planted: np.ndarray, blend: int = BLEND_FRAMES) -> np.ndarray:
    """How far the lock moves one ankle, per frame [T, 3] from its positions [T, 3].

    Each run of ``planted`` holds the run's mean position: the offset is the hold less where the
    ankle is. Before and after the run its first and last offsets fade out over ``blend`` frames
    (raised cosine), or over the frames up to the next run where that is nearer, so that two fades
    in one gap add up and every offset is continuous. (Switching from one hold to the next in the
    gap would jump the foot by half the distance between them.)"""
    offsets = np.zeros((len(ankle), 3))
    runs = _runs(planted)
    for k, (start, end) in enumerate(runs):
        held = ankle[start:end].mean(axis=0)
        offsets[start:end] = held - ankle[start:end]
        before = start - (runs[k - 1][1] if k else 0)  # free frames back to the previous run
        after = (runs[k + 1][0] if k + 1 < len(runs) else len(ankle)) - end
        for frame, edge, room, sign in ((start, start, before, -1), (end - 1, end - 1, after, 1)):
            width = min(blend, room) + 1
            for step in range(1, width):
                offsets[frame + sign * step] += raised_cosine(step, width) * (held - ankle[edge])
    return offsets


def _turn(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices [F, 3, 3] by ``angle`` [F] about unit ``axis`` [F, 3]."""
    return Rotation.from_rotvec(axis * angle[:, None]).as_matrix()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def two_bone_ik(world: np.ndarray, pos: np.ndarray, leg: tuple[str, ...], target: np.ndarray) -> None:
    """Move the ankle of ``leg`` (hip, knee, ankle, toe names) onto ``target`` [F, 3], in place on the
    world rotations [F, 22, 3, 3] and positions [F, 22, 3] of those frames.

    The knee turns about its own bend axis until the hip-ankle distance is the target's (clamped to
    ``REACH`` of the leg), then the whole leg swings about the hip onto the target by the smallest
    rotation. The ankle keeps its world rotation, so the foot keeps its angle."""
    hip, knee, ankle, toe = (JOINT_INDEX[name] for name in leg)
    a, b, c = pos[:, hip], pos[:, knee], pos[:, ankle]
    thigh, shin = np.linalg.norm(b - a, axis=-1), np.linalg.norm(c - b, axis=-1)
    wanted = np.clip(np.linalg.norm(target - a, axis=-1), np.abs(thigh - shin) + 1e-4, REACH * (thigh + shin))
    # The knee's interior angle now and the one that puts the ankle at the wanted distance.
    now = np.arccos(np.clip(np.sum(_unit(a - b) * _unit(c - b), axis=-1), -1.0, 1.0))
    cosine = (thigh**2 + shin**2 - wanted**2) / np.maximum(2.0 * thigh * shin, 1e-12)
    then = np.arccos(np.clip(cosine, -1.0, 1.0))
    # The bend axis: the knee's plane, or on a straight leg the knee's hinge (its -x, the way the
    # canonical knee bends, shin going back: turning about it opens the knee).
    axis = np.cross(a - b, c - b)
    hinge = world[:, knee] @ np.array([-1.0, 0.0, 0.0])
    axis = np.where(np.linalg.norm(axis, axis=-1, keepdims=True) > 1e-6, _unit(axis), hinge)
    # A knee the material bends past its rest pose (shin forward) is bent about the hinge the other
    # way: measured round the hinge its angle is beyond pi, and the new angle is a normal bend, so
    # the lock never bends a knee further past its rest (it took batcave's from -3.6 to -14 degrees).
    backwards = np.sum(axis * hinge, axis=-1) < 0.0
    axis = np.where(backwards[:, None], -axis, axis)
    now = np.where(backwards, 2.0 * np.pi - now, now)
    bend = _turn(axis, then - now)
    bent_ankle = b + np.einsum("fab,fb->fa", bend, c - b)
    swing = swing_between(bent_ankle - a, target - a)
    keep_ankle = world[:, ankle].copy()
    world[:, hip] = swing @ world[:, hip]
    world[:, knee] = swing @ bend @ world[:, knee]
    world[:, ankle] = keep_ankle
    pos[:, knee] = a + world[:, hip] @ OFFSETS[knee]
    pos[:, ankle] = pos[:, knee] + world[:, knee] @ OFFSETS[ankle]
    pos[:, toe] = pos[:, ankle] + world[:, ankle] @ OFFSETS[toe]


def lock_feet(motion: CanonicalMotion) -> tuple[CanonicalMotion, dict]:
    """``motion`` with its planted feet held in place, and a summary: the share of frames each foot
    is planted and the largest distance (cm) a foot was moved. The IK runs over CHUNK_FRAMES at a
    time, so an hour's dance needs its world rotations 5 minutes at a time, not all at once."""
    pos = motion.positions()
    planted = contacts(pos, motion.fps)
    ankles = [JOINT_INDEX[names[2]] for names in LEGS]
    offsets = [lock_offsets(pos[:, ankle], planted[:, leg]) for leg, ankle in enumerate(ankles)]
    moved = max((float(np.linalg.norm(o, axis=-1).max(initial=0.0)) for o in offsets), default=0.0)
    local = motion.local_rot.copy()
    for start in range(0, motion.n_frames, CHUNK_FRAMES):
        end = min(start + CHUNK_FRAMES, motion.n_frames)
        moving = [start + np.flatnonzero(np.abs(o[start:end]).sum(axis=1) > 0) for o in offsets]
        if not any(len(frames) for frames in moving):
            continue
        world = world_rotations(motion.local_rot[start:end])
        chunk_pos = joint_positions(world, motion.root_pos[start:end])
        for names, ankle, offset, frames in zip(LEGS, ankles, offsets, moving, strict=True):
            if not len(frames):
                continue
            w, p = world[frames - start], chunk_pos[frames - start]
            two_bone_ik(w, p, names, pos[frames, ankle] + offset[frames])
            # Only the frames the lock moved take new local rotations (the rest keep theirs bit for bit).
            for name in names[:3]:
                j = JOINT_INDEX[name]
                local[frames, j] = np.swapaxes(w[:, PARENTS[j]], -1, -2) @ w[:, j]
    summary = {"planted": [float(v) for v in planted.mean(axis=0)], "largest_move_cm": 100.0 * moved}
    return CanonicalMotion(local, motion.root_pos.copy(), motion.fps, motion.source), summary


def describe_feet(summary: dict) -> str:
    """One line for a report: how much of the dance each foot is planted and the largest hold."""
    left, right = summary["planted"]
    held = summary["largest_move_cm"]
    return f"feet planted {left:.0%} and {right:.0%} of the time, held up to {held:.0f} cm from where they slid"
