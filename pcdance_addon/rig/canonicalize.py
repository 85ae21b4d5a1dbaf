# SPDX-License-Identifier: GPL-3.0-or-later
"""Map a :class:`SourceMotion` onto the canonical skeleton.

Each canonical joint takes the world rotation of the source joint that drives it, corrected by a
fixed rest alignment ``A`` (the rotation that turns the canonical T-pose bone directions into the
source's rest directions). With the clip's own bone offsets expressed in canonical frames, forward
kinematics then reproduces the source joint positions exactly wherever the source has no rotating
joint between two mapped ones; where it has (an ASF 'upperneck'), the single-child bones are
turned onto the observed direction ("snapped") so only bone-length changes remain.

Canonical joints the source lacks (spine3 in CMU's BVH) are placed on the segment between their
mapped neighbours in the rest pose and ride rigidly on the nearest mapped ancestor.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputFileError
from ..motion.canonical import CanonicalMotion
from ..motion.rotation import swing_between, triad
from ..motion.skeleton import (
    FEET,
    JOINT_NAMES,
    N_JOINTS,
    OFFSETS,
    PARENTS,
    PRIMARY_CHILD,
    children,
    forward_kinematics,
)
from ..motion.source import SourceMotion
from .joint_maps import check_mapping, detect_mapping

LEAVES = tuple(j for j in range(N_JOINTS) if not children(j))

# For the rest alignment: the main child gives each joint's direction (skeleton.PRIMARY_CHILD), and
# this rest axis (in the parent's frame) fixes the twist about it.
_X, _Y, _Z = np.eye(3)
TWIST_AXIS = {3: _X, 6: _X, 9: _X, 12: _X, 13: _Y, 14: _Y, 16: _Z, 17: _Z, 18: _Z, 19: _Z}
TWIST_AXIS.update({1: _Z, 2: _Z, 4: _Z, 5: _Z, 7: _X, 8: _X})


@dataclass
class CanonicalClip:
    """The result of mapping one source clip: the motion plus what the round-trip check needs."""

    motion: CanonicalMotion  # canonical skeleton, metres, feet on the floor
    local_rot: np.ndarray  # [T, 22, 3, 3], same as motion.local_rot
    root_pos_source: np.ndarray  # [T, 3] in source units
    clip_offsets: np.ndarray  # [22, 3] bone offsets of this clip's own skeleton, source units
    source_positions: np.ndarray  # [T, 22, 3] the source's joint positions, source units
    mapping: dict[str, str]
    rig: str
    unit_to_metres: float
    scale_to_canonical: float


def canonicalize(source: SourceMotion, mapping: dict[str, str] | None = None, source_info: dict | None = None):
    """Map ``source`` onto the canonical skeleton; ``mapping`` {canonical: source name} overrides detection."""
    if mapping is None:
        rig, mapping = detect_mapping(source.names, source.path, source.parents)
    else:
        rig, mapping = "explicit", check_mapping(mapping, source.names, source.path)
    if "pelvis" not in mapping:
        raise InputFileError(source.path, "no joint maps to the pelvis")
    pos_s, rot_s = source.world()
    rest_s = source.rest_positions()

    driver, rest = place_joints(source, mapping, rest_s)
    # Positions of every canonical joint in the source, virtual ones riding on their driver.
    rel = rest - rest_s[driver]
    src_pos = pos_s[:, driver] + np.einsum("tjab,jb->tja", rot_s[:, driver], rel)

    align = rest_alignment(rest, source.path)
    world = rot_s[:, driver] @ align
    clip_offsets = np.zeros((N_JOINTS, 3))
    for j in range(1, N_JOINTS):
        p = PARENTS[j]
        clip_offsets[j] = align[p].T @ (rest[j] - rest[p])
    world = _snap_single_child_bones(world, src_pos, clip_offsets)
    local = world.copy()
    for j in range(1, N_JOINTS):
        local[:, j] = np.swapaxes(world[:, PARENTS[j]], -1, -2) @ world[:, j]

    root_src = src_pos[:, 0]
    info = {"path": source.path, "fps": source.fps, "frames": [0, source.n_frames], "rig": rig}
    info.update(source_info or {})
    motion, scale = on_canonical_skeleton(local, root_src, clip_offsets, source.unit_to_metres, source.fps, info)
    return CanonicalClip(
        motion=motion,
        local_rot=local,
        root_pos_source=root_src,
        clip_offsets=clip_offsets,
        source_positions=src_pos,
        mapping=dict(mapping),
        rig=rig,
        unit_to_metres=source.unit_to_metres,
        scale_to_canonical=scale,
    )


def place_joints(source: SourceMotion, mapping, rest_s):
    """Driver source joint and rest position (source rest frame) of every canonical joint."""
    driver = np.zeros(N_JOINTS, dtype=int)
    rest = np.zeros((N_JOINTS, 3))
    mapped = np.zeros(N_JOINTS, dtype=bool)
    for c, name in mapping.items():
        j = JOINT_NAMES.index(c)
        driver[j] = source.index(name)
        rest[j] = rest_s[driver[j]]
        mapped[j] = True
    scale = _source_leg(rest, mapped) / _leg_length(OFFSETS)
    for j in range(N_JOINTS):  # parents come first, so ancestors are already placed
        if mapped[j]:
            continue
        anc = PARENTS[j]
        while not mapped[anc]:
            anc = PARENTS[anc]
        driver[j] = driver[anc]
        desc, length_to_j, length_total = j, 0.0, 0.0
        chain = [j]
        while not mapped[desc] and children(desc):
            desc = PRIMARY_CHILD.get(desc, children(desc)[0])
            chain.append(desc)
        if mapped[desc]:
            # On the rest segment between the mapped ancestor and descendant, at the canonical ratio.
            k = j
            while k != anc:
                length_to_j += np.linalg.norm(OFFSETS[k])
                k = PARENTS[k]
            length_total = length_to_j + sum(np.linalg.norm(OFFSETS[k]) for k in chain[1:])
            frac = length_to_j / length_total if length_total > 0 else 0.5
            rest[j] = rest[anc] + frac * (rest[desc] - rest[anc])
        else:
            rest[j] = rest[PARENTS[j]] + OFFSETS[j] * scale
    return driver, rest


def _source_leg(rest, mapped):
    legs = []
    for hip, knee, ankle in ((1, 4, 7), (2, 5, 8)):
        if mapped[hip] and mapped[knee] and mapped[ankle]:
            legs.append(np.linalg.norm(rest[knee] - rest[hip]) + np.linalg.norm(rest[ankle] - rest[knee]))
    return float(np.mean(legs)) if legs else _leg_length(OFFSETS)


def _leg_length(offsets) -> float:
    """Mean hip-to-ankle length (thigh + shin) of a skeleton's two legs."""
    return float(np.mean([np.linalg.norm(offsets[k]) + np.linalg.norm(offsets[a]) for k, a in ((4, 7), (5, 8))]))


def _primary_vector(j, rest, canonical):
    """Rest vector from joint j along its primary chain to the first joint that is not at j's place."""
    k, total_c = j, np.zeros(3)
    while k in PRIMARY_CHILD:
        k = PRIMARY_CHILD[k]
        total_c = canonical[k] - canonical[j]
        v = rest[k] - rest[j]
        if np.linalg.norm(v) > 1e-6 * max(np.ptp(rest[:, 1]), 1e-9):
            return total_c, v
    return None, None


def rest_alignment(rest, path):
    """Rotations A[j] taking the canonical rest directions of joint j onto the source's."""
    canonical = forward_kinematics(np.broadcast_to(np.eye(3), (1, N_JOINTS, 3, 3)), np.zeros((1, 3)))[0]
    align = np.broadcast_to(np.eye(3), (N_JOINTS, 3, 3)).copy()
    for j in range(N_JOINTS):
        if j in LEAVES:
            align[j] = align[PARENTS[j]]
            continue
        u, v = _primary_vector(j, rest, canonical)
        if u is None:
            raise InputFileError(path, f"the rest pose puts all joints below '{JOINT_NAMES[j]}' at one point")
        if j == 0:
            # The pelvis: the hip line fixes its heading.
            s_c, s_s = canonical[1] - canonical[2], rest[1] - rest[2]
        else:
            axis = TWIST_AXIS[j]
            s_c, s_s = axis, align[PARENTS[j]] @ axis
        align[j] = triad(u, s_c, v, s_s)
    return align


def _snap_single_child_bones(world, src_pos, clip_offsets):
    """Turn each single-child bone onto the observed direction of its child (a no-op when exact)."""
    out = world.copy()
    for j in range(1, N_JOINTS):
        kids = children(j)
        if len(kids) != 1 or np.linalg.norm(clip_offsets[kids[0]]) < 1e-9:
            continue
        k = kids[0]
        predicted = np.einsum("tab,b->ta", out[:, j], clip_offsets[k])
        observed = src_pos[:, k] - src_pos[:, j]
        out[:, j] = swing_between(predicted, observed) @ out[:, j]
    return out


def on_canonical_skeleton(local, root_src, clip_offsets, unit_to_metres, fps, info):
    """A :class:`CanonicalMotion` from rotations fitted on a clip's own skeleton.

    The root trajectory is scaled by the ratio of leg lengths (so steps keep their size relative to
    the body) and shifted so the feet rest on the floor. Returns (motion, scale).
    """
    scale = _leg_length(OFFSETS) / (_leg_length(clip_offsets) * unit_to_metres)
    root = _put_feet_on_floor(local, root_src * unit_to_metres * scale)
    return CanonicalMotion(local, root, fps, info), scale


def _put_feet_on_floor(local, root):
    """Shift the root vertically so the feet rest on y = 0 (5th percentile of the lowest foot joint)."""
    pos = forward_kinematics(local, root)
    lowest = pos[:, list(FEET), 1].min(axis=1)
    floor = np.percentile(lowest, 5)
    out = root.copy()
    out[:, 1] -= floor
    return out
