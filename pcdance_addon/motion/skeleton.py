# SPDX-License-Identifier: GPL-3.0-or-later
"""The canonical 22-joint skeleton every motion in PC-Dance is expressed on.

The joint set and order are SMPL's first 22 joints (the body without hands), as in the paper's
[6, 22, 60] dance input. Conventions, fixed here and nowhere else:

- metres, y up, the character faces +z at rest and its left side is +x (SMPL's and BVH's convention;
  the Blender layer turns y-up into Blender's z-up);
- the rest pose is a T-pose; a joint's rotation is relative to that rest pose, so the identity
  rotation on every joint is the T-pose;
- ``OFFSETS[j]`` is joint j's position relative to its parent in the rest pose.
"""

from dataclasses import dataclass

import numpy as np

JOINT_NAMES: tuple[str, ...] = (
    "pelvis",
    "l_hip",
    "r_hip",
    "spine1",
    "l_knee",
    "r_knee",
    "spine2",
    "l_ankle",
    "r_ankle",
    "spine3",
    "l_foot",
    "r_foot",
    "neck",
    "l_collar",
    "r_collar",
    "head",
    "l_shoulder",
    "r_shoulder",
    "l_elbow",
    "r_elbow",
    "l_wrist",
    "r_wrist",
)

PARENTS: tuple[int, ...] = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19)

# Rest offsets in metres: an adult of about 1.75 m, hips 0.92 m above the floor at rest.
_LEFT_OFFSETS = {
    "l_hip": (0.09, -0.08, 0.0),
    "l_knee": (0.0, -0.38, 0.0),
    "l_ankle": (0.0, -0.40, -0.01),
    "l_foot": (0.0, -0.05, 0.13),
    "l_collar": (0.07, 0.11, -0.01),
    "l_shoulder": (0.11, 0.03, 0.0),
    "l_elbow": (0.27, 0.0, 0.0),
    "l_wrist": (0.25, 0.0, 0.0),
}
_CENTRE_OFFSETS = {
    "pelvis": (0.0, 0.0, 0.0),
    "spine1": (0.0, 0.11, -0.01),
    "spine2": (0.0, 0.13, 0.0),
    "spine3": (0.0, 0.06, 0.01),
    "neck": (0.0, 0.21, -0.02),
    "head": (0.0, 0.09, 0.04),
}


def _rest_offsets() -> np.ndarray:
    table = dict(_CENTRE_OFFSETS)
    for name, (x, y, z) in _LEFT_OFFSETS.items():
        table[name] = (x, y, z)
        table["r_" + name[2:]] = (-x, y, z)
    return np.array([table[name] for name in JOINT_NAMES], dtype=np.float64)


OFFSETS: np.ndarray = _rest_offsets()
OFFSETS.setflags(write=False)

N_JOINTS = len(JOINT_NAMES)
# Each joint's main child: the one that gives its bone's direction along the body's chains (the
# spine up to the head, each leg to the toes, each arm to the wrist; the pelvis points up the spine).
PRIMARY_CHILD = {0: 3, 3: 6, 6: 9, 9: 12, 12: 15, 13: 16, 14: 17, 16: 18, 17: 19, 18: 20, 19: 21}
PRIMARY_CHILD.update({1: 4, 2: 5, 4: 7, 5: 8, 7: 10, 8: 11})
JOINT_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}

# Height of the pelvis above the floor in the canonical rest pose: hip drop + leg + foot.
REST_PELVIS_HEIGHT = float(-(OFFSETS[1, 1] + OFFSETS[4, 1] + OFFSETS[7, 1] + OFFSETS[10, 1]))

# Joints a source must provide; the others can be placed from their neighbours.
ESSENTIAL_JOINTS: tuple[str, ...] = (
    "pelvis",
    "l_hip",
    "r_hip",
    "l_knee",
    "r_knee",
    "l_ankle",
    "r_ankle",
    "l_shoulder",
    "r_shoulder",
    "l_elbow",
    "r_elbow",
    "l_wrist",
    "r_wrist",
)

FEET = (JOINT_INDEX["l_ankle"], JOINT_INDEX["r_ankle"], JOINT_INDEX["l_foot"], JOINT_INDEX["r_foot"])
HANDS = (JOINT_INDEX["l_wrist"], JOINT_INDEX["r_wrist"])


def children(joint: int) -> list[int]:
    """Indices of the joints whose parent is ``joint``."""
    return [j for j, p in enumerate(PARENTS) if p == joint]


@dataclass(frozen=True)
class SkeletonSpec:
    """A skeleton as stored in a database file: names, parents and rest offsets."""

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray

    def matches_canonical(self) -> bool:
        """True when names and parents are the canonical ones (offsets may differ in scale)."""
        return self.names == JOINT_NAMES and self.parents == PARENTS


CANONICAL = SkeletonSpec(JOINT_NAMES, PARENTS, OFFSETS)


def world_rotations(local_rot: np.ndarray, parents=PARENTS) -> np.ndarray:
    """World rotations [T, J, 3, 3] from local rotations [T, J, 3, 3] on a tree whose parents come first."""
    local_rot = np.asarray(local_rot, dtype=np.float64)
    world_rot = np.empty_like(local_rot)
    for j, p in enumerate(parents):
        world_rot[:, j] = local_rot[:, j] if p < 0 else world_rot[:, p] @ local_rot[:, j]
    return world_rot


def joint_positions(world_rot: np.ndarray, root_pos: np.ndarray, offsets=OFFSETS, parents=PARENTS) -> np.ndarray:
    """Joint positions [T, J, 3]: each joint its parent's position plus the parent's world rotation of
    its offset; a root joint (parent -1) sits at ``root_pos`` [T, 3] plus its own offset.

    ``offsets`` is [J, 3] (one skeleton) or [T, J, 3]. This is the one place positions are chained.
    """
    n_frames, n_joints = world_rot.shape[:2]
    offsets = np.broadcast_to(np.asarray(offsets, dtype=np.float64), (n_frames, n_joints, 3))
    pos = np.empty((n_frames, n_joints, 3))
    for j, p in enumerate(parents):
        if p < 0:
            pos[:, j] = root_pos + offsets[:, j]
        else:
            pos[:, j] = pos[:, p] + np.einsum("tab,tb->ta", world_rot[:, p], offsets[:, j])
    return pos


def forward_kinematics(local_rot: np.ndarray, root_pos: np.ndarray, offsets=OFFSETS, parents=PARENTS) -> np.ndarray:
    """World joint positions [T, J, 3] from local rotation matrices [T, J, 3, 3] and root positions [T, 3].

    The canonical skeleton by default; any tree whose parents come before their children with
    ``offsets`` and ``parents``. Callers that also need the world rotations compose
    :func:`world_rotations` and :func:`joint_positions` themselves.
    """
    return joint_positions(world_rotations(local_rot, parents), root_pos, offsets, parents)
