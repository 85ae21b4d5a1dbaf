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
- **The knee** bends only in its own plane and never locks straight: a target beyond ``REACH`` of
  the leg's length lowers the pelvis until it is within reach (``pelvis_drop``, eased in and out,
  up to ``MAX_DROP``; the foot slides by what is left). Then, over the whole dance, no knee is
  bent less about its hinge than the rest pose's, nor backwards: the material's own are bent about
  the hinge alone, to at least the rest bend, the ankle kept (``_limit_knees``, ``hinge_knee``).
- **Timing** is untouched: the lock changes where a foot is, never when anything happens, so beat
  sync's beats stay where the warp put them.
"""

import numpy as np
from scipy.ndimage import maximum_filter1d, median_filter
from scipy.spatial.transform import Rotation

from .canonical import CanonicalMotion
from .features import ANKLE_ABOVE_SOLE
from .rotation import quintic_fade, swing_between
from .skeleton import JOINT_INDEX, OFFSETS, PARENTS, joint_positions, world_rotations

CONTACT_HEIGHT = 0.05  # m: a foot lower than this may be planted ...
CONTACT_SPEED = 0.5  # m/s: ... if it moves over the floor no faster than this
MEDIAN_FRAMES = 5  # at 30 fps, 1/6 s: one noisy frame neither starts nor ends a contact
MIN_CONTACT_FRAMES = 3  # a shorter touch is a tap, not a plant
# Frames on each side of a contact over which the foot goes from the hold to the free ankle. Chosen on
# the 6 Dance with Melody validation songs (tools.checks.check_feet, seed 0, 2026-12-21) as the narrowest of
# 4, 5, 6, 8 and 12 at which the jerk around the contacts' edges is no more with the lock than without
# it on every song: at 6, 352 to 468 against 357 to 484 m/s^3; at 5, one song over (455 against 443).
BLEND_FRAMES = 6
CHUNK_FRAMES = 9000  # 5 minutes at 30 fps: the IK's working set
REACH = 0.995  # share of the leg's length a locked ankle may be from the hip: the knee never locks straight
DROP_RAMP_FRAMES = 8  # at 30 fps, 0.27 s: the pelvis eases down and up again over this either side
MAX_DROP = 0.15  # m: the pelvis goes no lower than this for a foot it can't reach; the foot slides the rest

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
    ankle is. Before and after the run the foot goes from the hold to where the ankle is over
    ``blend`` frames, or over the frames up to the next run where that is nearer: the offset is
    the hold less the ankle, weighted by a fade from 1 to 0 with zero slope and curvature at both
    ends (``quintic_fade``'s first weight), so the foot leaves the hold and joins the free ankle
    with the velocity and acceleration of each. Two fades that share a whole gap add up to 1, so
    the foot goes from one hold to the next. (Switching from one hold to the next in the gap would
    jump the foot by half the distance between them; fading the edge's offset instead, as before,
    started the foot at the ankle's full speed the frame after the hold.)"""
    offsets = np.zeros((len(ankle), 3))
    runs = _runs(planted)
    for k, (start, end) in enumerate(runs):
        held = ankle[start:end].mean(axis=0)
        offsets[start:end] = held - ankle[start:end]
        before = start - (runs[k - 1][1] if k else 0)  # free frames back to the previous run
        after = (runs[k + 1][0] if k + 1 < len(runs) else len(ankle)) - end
        for frame, room, sign in ((start, before, -1), (end - 1, after, 1)):
            width = min(blend, room) + 1
            steps = np.arange(1, width)
            at = frame + sign * steps
            offsets[at] += quintic_fade(steps, width)[0][:, None] * (held - ankle[at])
    return offsets


def _turn(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices [F, 3, 3] by ``angle`` [F] about unit ``axis`` [F, 3]."""
    return Rotation.from_rotvec(axis * angle[:, None]).as_matrix()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _bend_axis(world: np.ndarray, pos: np.ndarray, leg: tuple[str, ...]):
    """The axis [F, 3] a knee bends about (turning about it opens the knee) and whether the material
    bends it backwards [F], past its rest pose (shin forward), from world rotations and positions.

    The knee's plane gives the axis, or on a straight leg the knee's hinge (its -x, the way the
    canonical knee bends, shin going back). A knee bent backwards is bent about the hinge the other
    way: measured round the hinge its angle is beyond pi, so the IK's new angle is a normal bend and
    never bends a knee further past its rest (the lock took batcave's from -3.6 to -14 degrees)."""
    hip, knee, ankle, _toe = (JOINT_INDEX[name] for name in leg)
    a, b, c = pos[:, hip], pos[:, knee], pos[:, ankle]
    axis = np.cross(a - b, c - b)
    hinge = world[:, knee] @ np.array([-1.0, 0.0, 0.0])
    axis = np.where(np.linalg.norm(axis, axis=-1, keepdims=True) > 1e-6, _unit(axis), hinge)
    backwards = np.sum(axis * hinge, axis=-1) < 0.0
    return np.where(backwards[:, None], -axis, axis), backwards


def two_bone_ik(world, pos, leg: tuple[str, ...], target: np.ndarray) -> None:
    """Move the ankle of ``leg`` (hip, knee, ankle, toe names) onto ``target`` [F, 3], in place on the
    world rotations [F, 22, 3, 3] and positions [F, 22, 3] of those frames.

    The knee turns about its own bend axis until the hip-ankle distance is the target's (clamped to
    ``REACH`` of the leg), then the whole leg swings about the hip onto
    the target by the smallest rotation. The ankle keeps its world rotation, so the foot keeps its angle."""
    hip, knee, ankle, toe = (JOINT_INDEX[name] for name in leg)
    a, b, c = pos[:, hip], pos[:, knee], pos[:, ankle]
    thigh, shin = np.linalg.norm(b - a, axis=-1), np.linalg.norm(c - b, axis=-1)
    wanted = np.clip(np.linalg.norm(target - a, axis=-1), np.abs(thigh - shin) + 1e-4, REACH * (thigh + shin))
    # The knee's interior angle now and the one that puts the ankle at the wanted distance.
    now = np.arccos(np.clip(np.sum(_unit(a - b) * _unit(c - b), axis=-1), -1.0, 1.0))
    cosine = (thigh**2 + shin**2 - wanted**2) / np.maximum(2.0 * thigh * shin, 1e-12)
    then = np.arccos(np.clip(cosine, -1.0, 1.0))
    axis, backwards = _bend_axis(world, pos, leg)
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


def _leg_length(leg: tuple[str, ...]) -> float:
    """Thigh plus shin of the canonical skeleton (m): the ankle's farthest from the hip."""
    return float(np.linalg.norm(OFFSETS[JOINT_INDEX[leg[1]]]) + np.linalg.norm(OFFSETS[JOINT_INDEX[leg[2]]]))


def rest_reach(leg: tuple[str, ...]) -> float:
    """The hip-to-ankle distance (m) of the rest pose, whose knees are 1.4 degrees short of straight:
    no knee is straightened past it."""
    return float(np.linalg.norm(OFFSETS[JOINT_INDEX[leg[1]]] + OFFSETS[JOINT_INDEX[leg[2]]]))


def pelvis_drop(pos: np.ndarray, targets: list, moved: list) -> np.ndarray:
    """How far (m) the pelvis goes down per frame [T] so that every locked ankle target is within
    ``REACH`` of its hip. ``targets``: each leg's ankle targets [T, 3]; ``moved``: the frames [T]
    the lock moves that ankle. The drop a frame needs is held over ``DROP_RAMP_FRAMES`` either side
    and eased in and out (a Hann window over a running maximum of the same width, so every frame
    still gets at least what it needs), and capped at ``MAX_DROP``."""
    need = np.zeros(len(pos))
    for leg, target, mask in zip(LEGS, targets, moved, strict=True):
        longest = REACH * _leg_length(leg)
        v = target - pos[:, JOINT_INDEX[leg[0]]]
        ground = np.linalg.norm(v[:, [0, 2]], axis=-1)
        over = mask & (np.linalg.norm(v, axis=-1) > longest)
        # The hip lowered until the target is at the leg's reach straight below and out from it;
        # a target farther out over the floor than the leg is long takes the hip down to its height.
        drop = np.where(ground < longest, -np.sqrt(np.maximum(longest**2 - ground**2, 0.0)) - v[:, 1], -v[:, 1])
        need = np.where(over, np.maximum(need, np.clip(drop, 0.0, MAX_DROP)), need)
    if not need.any():
        return need
    size = 2 * DROP_RAMP_FRAMES + 1
    held = maximum_filter1d(need, size=size, mode="nearest")
    window = np.hanning(size + 2)[1:-1]
    padded = np.pad(held, DROP_RAMP_FRAMES, mode="edge")
    return np.convolve(padded, window / window.sum(), mode="valid")


def lock_feet(motion: CanonicalMotion) -> tuple[CanonicalMotion, dict]:
    """``motion`` with its planted feet held in place, and a summary: the share of frames each foot
    is planted, the largest distance (cm) a foot was moved and the pelvis lowered (``pelvis_drop``).
    Then no knee is straighter than the rest pose's or bent backwards (``limit_knees``). The IK runs
    over CHUNK_FRAMES at a time, so an hour's dance needs its world rotations 5 minutes at a time,
    not all at once."""
    pos = motion.positions()
    planted = contacts(pos, motion.fps)
    ankles = [JOINT_INDEX[names[2]] for names in LEGS]
    offsets = [lock_offsets(pos[:, ankle], planted[:, leg]) for leg, ankle in enumerate(ankles)]
    moved = max((float(np.linalg.norm(o, axis=-1).max(initial=0.0)) for o in offsets), default=0.0)
    targets = [pos[:, ankle] + o for ankle, o in zip(ankles, offsets, strict=True)]
    locked = [np.abs(o).sum(axis=1) > 0 for o in offsets]
    drop = pelvis_drop(pos, targets, locked)
    root_pos = motion.root_pos.copy()
    root_pos[:, 1] -= drop
    local = motion.local_rot.copy()
    for start in range(0, motion.n_frames, CHUNK_FRAMES):
        end = min(start + CHUNK_FRAMES, motion.n_frames)
        # Where the pelvis goes down, both legs bend to keep their ankles where they were (or held).
        moving = [start + np.flatnonzero(m[start:end] | (drop[start:end] > 0)) for m in locked]
        if any(len(frames) for frames in moving):
            world = world_rotations(local[start:end])
            chunk_pos = joint_positions(world, root_pos[start:end])
            for names, target, frames in zip(LEGS, targets, moving, strict=True):
                if len(frames):
                    _solve(local, world, chunk_pos, start, frames, names, target[frames])
        _limit_knees(local, root_pos, start, end)
    summary = {
        "planted": [float(v) for v in planted.mean(axis=0)],
        "largest_move_cm": 100.0 * moved,
        "largest_drop_cm": 100.0 * float(drop.max(initial=0.0)),
    }
    return CanonicalMotion(local, root_pos, motion.fps, motion.source), summary


def _solve(local, world, pos, start: int, frames: np.ndarray, leg: tuple[str, ...], target, solver=None) -> None:
    """``solver`` (``two_bone_ik`` by default) moving the ankle of ``leg`` onto ``target`` on ``frames``
    (absolute; ``world`` and ``pos`` hold the chunk from ``start``), writing the new local rotations
    of hip, knee and ankle into ``local``. Only these frames take new rotations: the rest keep theirs
    bit for bit."""
    w, p = world[frames - start], pos[frames - start]
    (solver or two_bone_ik)(w, p, leg, target)
    for name in leg[:3]:
        j = JOINT_INDEX[name]
        local[frames, j] = np.swapaxes(w[:, PARENTS[j]], -1, -2) @ w[:, j]


def hinge_knee(world: np.ndarray, pos: np.ndarray, leg: tuple[str, ...], target: np.ndarray) -> None:
    """Bend the knee of ``leg`` about its own hinge alone (the canonical knee's x axis), by at least the
    rest pose's bend, and swing the leg about the hip so the ankle reaches ``target`` [F, 3] (within
    the rest pose's reach), in place on world rotations [F, 22, 3, 3] and positions [F, 22, 3]. The
    knee's twist and sideways bend are dropped; the ankle keeps its world rotation."""
    hip, knee, ankle, toe = (JOINT_INDEX[name] for name in leg)
    thigh, shin = float(np.linalg.norm(OFFSETS[knee])), float(np.linalg.norm(OFFSETS[ankle]))
    a = pos[:, hip]
    wanted = np.clip(np.linalg.norm(target - a, axis=-1), abs(thigh - shin) + 1e-4, rest_reach(leg) - 1e-7)
    interior = np.arccos(np.clip((thigh**2 + shin**2 - wanted**2) / (2.0 * thigh * shin), -1.0, 1.0))
    rest_interior = np.arccos(np.dot(_unit(-OFFSETS[knee]), _unit(OFFSETS[ankle])))
    # A turn about the knee's +x bends it the normal way (the shin back) from the rest pose.
    bend = _turn(np.tile([1.0, 0.0, 0.0], (len(a), 1)), np.maximum(rest_interior - interior, 0.0))
    knee_world = world[:, hip] @ bend
    bent_ankle = pos[:, knee] + knee_world @ OFFSETS[ankle]
    swing = swing_between(bent_ankle - a, target - a)
    keep_ankle = world[:, ankle].copy()
    world[:, hip] = swing @ world[:, hip]
    world[:, knee] = swing @ knee_world
    world[:, ankle] = keep_ankle
    pos[:, knee] = a + world[:, hip] @ OFFSETS[knee]
    pos[:, ankle] = pos[:, knee] + world[:, knee] @ OFFSETS[ankle]
    pos[:, toe] = pos[:, ankle] + world[:, ankle] @ OFFSETS[toe]


def knee_bend(world: np.ndarray, pos: np.ndarray, leg: tuple[str, ...]) -> np.ndarray:
    """Each frame's knee bend (rad) from the rest pose's [F]: the angle from the thigh's direction to
    the shin's about the knee's hinge (its own x axis), less the rest pose's. Below 0: straighter
    than the rest pose (whose knees are 1.4 degrees short of straight) or bent backwards."""
    hip, knee, ankle = (JOINT_INDEX[name] for name in leg[:3])

    def angle(a, b, axis):
        return np.arctan2(np.sum(np.cross(a, b) * axis, axis=-1), np.sum(a * b, axis=-1))

    rest = angle(OFFSETS[knee], OFFSETS[ankle], np.eye(3)[0])
    return angle(pos[:, knee] - pos[:, hip], pos[:, ankle] - pos[:, knee], world[:, knee, :, 0]) - rest


def _limit_knees(local: np.ndarray, root_pos: np.ndarray, start: int, end: int) -> None:
    """No knee of frames ``start`` to ``end`` bent less about its hinge than the rest pose's, nor
    backwards: such a knee is bent about its hinge alone, as much as it bends (or to the rest pose's
    bend where it is straighter; the ankle then moves by under 0.1 mm along the leg), the leg swung
    so the ankle stays (``hinge_knee``), in place on ``local``."""
    world = world_rotations(local[start:end])
    pos = joint_positions(world, root_pos[start:end])
    for leg in LEGS:
        frames = start + np.flatnonzero(knee_bend(world, pos, leg) < -1e-6)
        if len(frames):
            ankle = JOINT_INDEX[leg[2]]
            _solve(local, world, pos, start, frames, leg, pos[frames - start, ankle], hinge_knee)


def describe_feet(summary: dict) -> str:
    """One line for a report: how much of the dance each foot is planted and the largest hold."""
    left, right = summary["planted"]
    held = summary["largest_move_cm"]
    text = f"feet planted {left:.0%} and {right:.0%} of the time, held up to {held:.0f} cm from where they slid"
    drop = summary.get("largest_drop_cm", 0.0)
    return text + (f", the pelvis lowered up to {drop:.1f} cm where a leg could not reach" if drop >= 0.05 else "")
