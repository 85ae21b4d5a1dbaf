# SPDX-License-Identifier: GPL-3.0-or-later
"""Fit canonical joint rotations to joint positions (for motion capture that gives positions only).

Each joint's world rotation is the TRIAD alignment of its canonical rest directions with the
observed ones: the primary child direction exactly (swing), and a secondary direction that fixes
the twist: the hip line for the pelvis, the shoulder line for the upper spine, the elbow's bend
for the upper arm, the foot's pointing for the leg, and otherwise the parent's own axis (no
twist relative to the parent). Bone offsets are then the least-squares rigid offsets in the
parent frames, which absorbs the marker data's frame-to-frame bone-length changes.
"""

from dataclasses import dataclass

import numpy as np

from pcdance_addon.motion.rotation import triad
from pcdance_addon.motion.skeleton import JOINT_INDEX, N_JOINTS, OFFSETS, PARENTS, forward_kinematics
from pcdance_addon.rig.canonicalize import PRIMARY_CHILD

_REST = forward_kinematics(np.broadcast_to(np.eye(3), (1, N_JOINTS, 3, 3)), np.zeros((1, 3)))[0]
_X, _Y, _Z = np.eye(3)
# Weight of the parent-frame fallback in the bend-based twist: small enough that any clear bend
# wins, large enough that a straight limb keeps its parent's twist instead of noise.
_BEND_FALLBACK = 0.15

# joint -> secondary: ("line", a, b) = P[a] - P[b]; ("axis", v) = parent's axis v;
# ("bend", a, b, v) = P[a] - P[b] with rest v, falling back on the parent's axis v.
# The pelvis is turned by its rigid part: the hip line exactly, and the rise from the hips' midpoint
# to the pelvis joint for its tilt (the spine points are interpolated and bend, the hips do not).
PRIMARY_LINE = {JOINT_INDEX["pelvis"]: (JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"])}
SECONDARY = {
    JOINT_INDEX["pelvis"]: ("above_hips",),
    JOINT_INDEX["spine1"]: ("axis", _X),
    JOINT_INDEX["spine2"]: ("line", JOINT_INDEX["l_shoulder"], JOINT_INDEX["r_shoulder"]),
    JOINT_INDEX["spine3"]: ("line", JOINT_INDEX["l_shoulder"], JOINT_INDEX["r_shoulder"]),
    JOINT_INDEX["neck"]: ("axis", _X),
    JOINT_INDEX["l_collar"]: ("axis", _Y),
    JOINT_INDEX["r_collar"]: ("axis", _Y),
    JOINT_INDEX["l_shoulder"]: ("bend", JOINT_INDEX["l_wrist"], JOINT_INDEX["l_elbow"], _Z),
    JOINT_INDEX["r_shoulder"]: ("bend", JOINT_INDEX["r_wrist"], JOINT_INDEX["r_elbow"], _Z),
    JOINT_INDEX["l_elbow"]: ("axis", _Z),
    JOINT_INDEX["r_elbow"]: ("axis", _Z),
    JOINT_INDEX["l_hip"]: ("bend", JOINT_INDEX["l_foot"], JOINT_INDEX["l_ankle"], OFFSETS[JOINT_INDEX["l_foot"]]),
    JOINT_INDEX["r_hip"]: ("bend", JOINT_INDEX["r_foot"], JOINT_INDEX["r_ankle"], OFFSETS[JOINT_INDEX["r_foot"]]),
    JOINT_INDEX["l_knee"]: ("bend", JOINT_INDEX["l_foot"], JOINT_INDEX["l_ankle"], OFFSETS[JOINT_INDEX["l_foot"]]),
    JOINT_INDEX["r_knee"]: ("bend", JOINT_INDEX["r_foot"], JOINT_INDEX["r_ankle"], OFFSETS[JOINT_INDEX["r_foot"]]),
    JOINT_INDEX["l_ankle"]: ("axis", _X),
    JOINT_INDEX["r_ankle"]: ("axis", _X),
}


@dataclass
class PositionFit:
    """Fitted local rotations [T, 22, 3, 3], clip offsets [22, 3], and the per-joint error of FK."""

    local_rot: np.ndarray
    offsets: np.ndarray
    root_pos: np.ndarray
    error: np.ndarray  # [T, 22] distance between FK and the given positions


def fit_rotations(positions: np.ndarray, leaf_frames: dict | None = None) -> PositionFit:
    """Fit rotations to canonical joint positions [T, 22, 3] (any unit; y up, facing +z at rest).

    ``leaf_frames`` optionally gives a leaf joint its own TRIAD input:
    {joint: (primary_obs [T, 3], primary_rest [3], secondary_obs [T, 3] or None, secondary_rest [3])},
    e.g. the head's ear line; None takes the parent's own axis ``secondary_rest`` (no twist
    relative to the parent). Other leaves keep their parent's orientation.
    """
    positions = np.asarray(positions, dtype=np.float64)
    n_frames = positions.shape[0]
    world = np.empty((n_frames, N_JOINTS, 3, 3))
    leaf_frames = leaf_frames or {}
    for j in range(N_JOINTS):
        parent_rot = world[:, PARENTS[j]] if j else np.broadcast_to(np.eye(3), (n_frames, 3, 3))
        if j in leaf_frames:
            p_obs, p_rest, s_obs, s_rest = leaf_frames[j]
            if s_obs is None:
                s_obs = parent_rot @ s_rest
            world[:, j] = triad(p_rest, s_rest, p_obs, s_obs)
            continue
        if j not in PRIMARY_CHILD:
            world[:, j] = parent_rot
            continue
        a, b = PRIMARY_LINE.get(j, (PRIMARY_CHILD[j], j))
        p_obs, p_rest = positions[:, a] - positions[:, b], _REST[a] - _REST[b]
        kind = SECONDARY[j]
        if kind[0] == "line":
            s_obs, s_rest = positions[:, kind[1]] - positions[:, kind[2]], _REST[kind[1]] - _REST[kind[2]]
        elif kind[0] == "above_hips":
            hips = [JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]]
            s_obs = positions[:, j] - positions[:, hips].mean(axis=1)
            s_rest = _REST[j] - _REST[hips].mean(axis=0)
        elif kind[0] == "axis":
            s_obs, s_rest = parent_rot @ kind[1], kind[1]
        else:
            _, a, b, rest_vec = kind
            bend = positions[:, a] - positions[:, b]
            bend = bend / np.maximum(np.linalg.norm(bend, axis=-1, keepdims=True), 1e-12)
            unit_p = p_obs / np.maximum(np.linalg.norm(p_obs, axis=-1, keepdims=True), 1e-12)
            bend_perp = bend - np.sum(bend * unit_p, axis=-1, keepdims=True) * unit_p
            rest_perp = rest_vec - (rest_vec @ p_rest) / (p_rest @ p_rest) * p_rest
            s_obs = bend_perp + _BEND_FALLBACK * (parent_rot @ rest_perp)
            s_rest = rest_perp
        world[:, j] = triad(p_rest, s_rest, p_obs, s_obs)

    local = world.copy()
    offsets = np.zeros((N_JOINTS, 3))
    for j in range(1, N_JOINTS):
        p = PARENTS[j]
        local[:, j] = np.swapaxes(world[:, p], -1, -2) @ world[:, j]
        rel = np.einsum("tba,tb->ta", world[:, p], positions[:, j] - positions[:, p])
        offsets[j] = rel.mean(axis=0)
    root = positions[:, 0]
    fk = forward_kinematics(local, root, offsets, PARENTS)
    return PositionFit(local, offsets, root, np.linalg.norm(fk - positions, axis=-1))
