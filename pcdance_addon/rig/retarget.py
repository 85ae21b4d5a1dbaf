# SPDX-License-Identifier: GPL-3.0-or-later
"""Retargeting: a canonical motion onto any armature, and a pose of that armature back to canonical.

The target is described by its rest pose only (bone names, parents, rest heads and orientations in
armature space, Blender's z up), so this module needs no bpy. A bone map {canonical joint: bone}
binds the two skeletons:

- Rest alignment: the canonical joints are placed on the target (mapped ones at their bones' heads,
  missing ones between their neighbours) and, per joint, the rotation ``A`` that turns the canonical
  T-pose directions into the target's rest directions is found exactly as ``canonicalize`` does for
  source clips (TRIAD on the bone direction and a twist axis). An A-pose rig's arms therefore get
  the rotation from T to A folded in.
- Forward: every mapped bone takes the canonical joint's world rotation ``W`` as ``BLENDER_AXES W A^T BLENDER_AXES^T``
  (world axes, relative to its rest), so its direction follows the canonical bone and its twist is
  carried over; where the target skips a canonical joint (no third spine bone) the bone is swung
  onto the observed direction. Unmapped bones follow their parent. Pose-bone rotations are these
  world rotations taken relative to the parent's, in each bone's rest frame.
- Root: the pelvis trajectory is scaled by the ratio of leg lengths, written as the location of the
  lowest common ancestor of the mapped bones, and lifted per frame so the lowest foot is as high
  above the target's floor as the canonical lowest foot (scaled) is above its floor.
- Inverse: a pose (pose-bone rotations by name) gives the mapped bones' world rotations by forward
  kinematics, then ``W = BLENDER_AXES^T G BLENDER_AXES A`` and canonical local rotations.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import SettingError
from ..motion.rotation import swing_between
from ..motion.skeleton import (
    FEET,
    JOINT_INDEX,
    JOINT_NAMES,
    N_JOINTS,
    OFFSETS,
    PARENTS,
    PRIMARY_CHILD,
    REST_PELVIS_HEIGHT,
    joint_positions,
    world_rotations,
)
from ..motion.source import SourceMotion
from .canonicalize import place_joints, rest_alignment
from .joint_maps import RIG_TABLES, check_mapping, detect_mapping, normalise_name
from .rig_pose import BLENDER_AXES, matrix_from_wxyz, quat_wxyz


@dataclass
class TargetRig:
    """An armature's rest pose in armature space (metres, z up), its bones put parents before
    children (forward kinematics chains them in that order), otherwise in the order given."""

    name: str
    bone_names: list[str]
    parents: list[int]
    rest_heads: np.ndarray  # [B, 3]
    rest_rots: np.ndarray  # [B, 3, 3] bone rest orientation (Blender's matrix_local rotation)

    def __post_init__(self):
        # An armature lists its bones in the order they were made: a root bone added under an
        # existing rig comes after the pelvis it now carries, which left that chain reading a position
        # not computed yet.
        order = parents_first(self.parents)
        if order != list(range(len(order))):
            new = {old: k for k, old in enumerate(order)}
            self.bone_names = [self.bone_names[o] for o in order]
            self.parents = [new[self.parents[o]] if self.parents[o] >= 0 else -1 for o in order]
            self.rest_heads = np.asarray(self.rest_heads)[order]
            self.rest_rots = np.asarray(self.rest_rots)[order]

    def index(self, bone: str) -> int:
        return self.bone_names.index(bone)

    def ancestors(self, b: int) -> list[int]:
        out = []
        while self.parents[b] >= 0:
            b = self.parents[b]
            out.append(b)
        return out


def parents_first(parents: list[int]) -> list[int]:
    """The bones in an order that puts every parent before its children, keeping the given order
    wherever it already does; ValueError where the parents form a cycle."""
    placed, order, pending = set(), [], list(range(len(parents)))
    while pending:
        later = []
        for b in pending:
            if parents[b] < 0 or parents[b] in placed:
                order.append(b)
                placed.add(b)
            else:
                later.append(b)
        if len(later) == len(pending):
            raise ValueError(f"the bone parents form a cycle: {later}")
        pending = later
    return order


@dataclass
class Binding:
    """A bone map checked against a rig, with everything the transfer needs precomputed."""

    rig: TargetRig
    mapping: dict[str, str]  # canonical joint -> bone name
    family: str
    bone_of: np.ndarray  # [22] bone index per canonical joint, -1 when unmapped
    align: np.ndarray  # [22, 3, 3] rest alignment A (y-up world)
    keyed: list[int]  # bones that get rotation keys: mapped ones and the unmapped ones above them
    root_bone: int  # lowest common ancestor of the mapped bones: it carries the translation
    scale: float  # target leg length / canonical leg length
    floor: float  # the target's floor height (armature z of its lowest rest foot joint)
    chain_child: dict = field(default_factory=dict)  # joint -> next mapped joint on its chain


def detect_bone_map(rig: TargetRig) -> tuple[str, dict[str, str]]:
    """The rig family whose names fit best and its bone map; SettingError naming the missing joints."""
    from ..errors import InputFileError

    try:
        return detect_mapping(rig.bone_names, rig.name, rig.parents)
    except InputFileError as exc:
        raise SettingError("bone map", f"armature '{rig.name}': {exc.reason}") from None


def family_of(mapping: dict[str, str]) -> str:
    """Which name table a map matches best (for the report), or 'custom'."""
    best, score = "custom", (0, 0)
    for family, table in RIG_TABLES.items():
        hits = sum(normalise_name(table.get(j, "")) == normalise_name(b) for j, b in mapping.items())
        exact = sum(table.get(j) == b for j, b in mapping.items())
        if (hits, exact) > score:
            best, score = family, (hits, exact)
    return best if score[0] == len(mapping) else "custom"


def bind(rig: TargetRig, mapping: dict[str, str]) -> Binding:
    """Check ``mapping`` against ``rig`` and precompute the transfer; SettingError says what is wrong."""
    where = f"armature '{rig.name}'"
    check_mapping(mapping, rig.bone_names, setting="bone map", owner=where)
    bone_of = np.full(N_JOINTS, -1)
    for joint, bone in mapping.items():
        bone_of[JOINT_INDEX[joint]] = rig.index(bone)
    _check_chains(rig, bone_of, where)

    # Rest alignment, as canonicalize does for clips: the rig as a one-frame y-up source.
    heads_y = rig.rest_heads @ BLENDER_AXES  # BLENDER_AXES^T h per row
    offsets = np.array([heads_y[b] - (heads_y[p] if p >= 0 else 0.0) for b, p in enumerate(rig.parents)])
    ident = np.broadcast_to(np.eye(3), (1, len(rig.bone_names), 3, 3))
    source = SourceMotion(rig.name, rig.bone_names, rig.parents, offsets, ident, np.zeros((1, 3)), 30.0)
    _driver, rest = place_joints(source, mapping, heads_y - heads_y[rig.parents.index(-1)])
    align = rest_alignment(rest, where)

    mapped_bones = sorted(int(b) for b in bone_of if b >= 0)
    keyed = set(mapped_bones)
    for b in mapped_bones:
        keyed.update(rig.ancestors(b))
    common = set([mapped_bones[0], *rig.ancestors(mapped_bones[0])])
    for b in mapped_bones[1:]:
        common &= set([b, *rig.ancestors(b)])
    root_bone = max(common, key=lambda b: len(rig.ancestors(b)))
    legs = [np.linalg.norm(rest[k] - rest[h]) + np.linalg.norm(rest[a] - rest[k]) for h, k, a in ((1, 4, 7), (2, 5, 8))]
    canonical_leg = np.mean([np.linalg.norm(OFFSETS[k]) + np.linalg.norm(OFFSETS[a]) for k, a in ((4, 7), (5, 8))])
    feet = [int(bone_of[j]) for j in FEET if bone_of[j] >= 0]
    chain_child = {}
    for j in np.nonzero(bone_of >= 0)[0].tolist():
        k = j
        while k in PRIMARY_CHILD:
            k = PRIMARY_CHILD[k]
            if bone_of[k] >= 0:
                chain_child[j] = k
                break
    return Binding(
        rig=rig,
        mapping=dict(mapping),
        family=family_of(mapping),
        bone_of=bone_of,
        align=align,
        keyed=sorted(keyed),
        root_bone=int(root_bone),
        scale=float(np.mean(legs) / canonical_leg),
        floor=float(rig.rest_heads[feet, 2].min()),
        chain_child=chain_child,
    )


def _check_chains(rig: TargetRig, bone_of: np.ndarray, where: str) -> None:
    """Each mapped bone must hang below the bone of its nearest mapped canonical ancestor."""
    for j in range(1, N_JOINTS):
        if bone_of[j] < 0:
            continue
        a = PARENTS[j]
        while a >= 0 and bone_of[a] < 0:
            a = PARENTS[a]
        if a >= 0 and bone_of[a] not in rig.ancestors(int(bone_of[j])):
            raise SettingError(
                "bone map",
                f"{where}: bone '{rig.bone_names[bone_of[j]]}' ({JOINT_NAMES[j]}) is not below "
                f"'{rig.bone_names[bone_of[a]]}' ({JOINT_NAMES[a]}): its parent chain differs from the skeleton's",
            )


@dataclass
class RetargetedMotion:
    """Pose-bone channels for the rig: rotations of ``bones`` [T, K, 4] (w, x, y, z) and the root's location."""

    bones: list[str]
    quats: np.ndarray
    root_bone: str
    root_location: np.ndarray  # [T, 3] in the root bone's rest frame
    positions: np.ndarray  # [T, B, 3] armature-space bone heads the channels give (forward kinematics)
    foot_lift_cm: float  # largest lift that put the feet on the floor: how much the proportions differ


def _bone_world(binding: Binding, world_canonical: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """World rotations relative to rest [T, B, 3, 3] (armature axes) of every bone of the rig."""
    rig = binding.rig
    t = len(world_canonical)
    g = np.empty((t, len(rig.bone_names), 3, 3))
    joint_of = {int(b): j for j, b in enumerate(binding.bone_of) if b >= 0}
    for b, p in enumerate(rig.parents):
        if b not in joint_of:
            g[:, b] = g[:, p] if p >= 0 else np.eye(3)
            continue
        j = joint_of[b]
        rot = np.einsum("ab,tbc,dc->tad", BLENDER_AXES, world_canonical[:, j] @ binding.align[j].T, BLENDER_AXES)
        k = binding.chain_child.get(j)
        if k is not None and PRIMARY_CHILD.get(j) != k:
            # The rig skips a canonical joint here: swing the bone onto the observed direction.
            rest_dir = rig.rest_heads[binding.bone_of[k]] - rig.rest_heads[b]
            want = (positions[:, k] - positions[:, j]) @ BLENDER_AXES.T
            rot = swing_between(rot @ rest_dir, want) @ rot
        g[:, b] = rot
    return g


def rig_forward_kinematics(binding: Binding, g: np.ndarray, root_head: np.ndarray) -> np.ndarray:
    """Armature-space bone heads [T, B, 3] for world rotations ``g`` and the root bone's head track."""
    rig = binding.rig
    offsets = np.array([rig.rest_heads[b] - (rig.rest_heads[p] if p >= 0 else 0.0) for b, p in enumerate(rig.parents)])
    pos = joint_positions(g, np.zeros((len(g), 3)), offsets, rig.parents)
    # The root bone and everything below it moves along root_head; its ancestors stay at rest.
    r = binding.root_bone
    below = np.array([b == r or r in rig.ancestors(b) for b in range(len(rig.parents))])
    pos[:, below] += (root_head - pos[:, r])[:, None, :]
    return pos


def retarget(binding: Binding, local_rot: np.ndarray, root_pos: np.ndarray) -> RetargetedMotion:
    """Channels that make the rig perform the canonical motion (local rotations [T, 22, 3, 3], root [T, 3])."""
    rig = binding.rig
    world = world_rotations(local_rot)
    positions = joint_positions(world, root_pos)
    g = _bone_world(binding, world, positions)
    # The pelvis bone's head follows the canonical pelvis, scaled; the root bone carries it there.
    pelvis = int(binding.bone_of[0])
    rest_pelvis = np.array([0.0, REST_PELVIS_HEIGHT, 0.0])
    want_pelvis = rig.rest_heads[pelvis] + binding.scale * (
        (positions[:, 0] @ BLENDER_AXES.T) - BLENDER_AXES @ rest_pelvis
    )
    pos = rig_forward_kinematics(binding, g, np.zeros((len(g), 3)))
    root_head = want_pelvis - pos[:, pelvis]
    pos = rig_forward_kinematics(binding, g, root_head)
    # Feet on the floor: the lowest mapped foot joint as high above the rig's floor as the canonical
    # one is above its own (scaled).
    feet = [j for j in FEET if binding.bone_of[j] >= 0]
    have = pos[:, binding.bone_of[feet], 2].min(axis=1) - binding.floor
    want = binding.scale * positions[:, feet, 1].min(axis=1)
    lift = want - have
    root_head = root_head + np.outer(lift, [0.0, 0.0, 1.0])
    pos = rig_forward_kinematics(binding, g, root_head)

    basis = np.empty((len(g), len(binding.keyed), 3, 3))
    for k, b in enumerate(binding.keyed):
        p = rig.parents[b]
        parent = g[:, p] if p >= 0 else np.broadcast_to(np.eye(3), g[:, b].shape)
        rest = rig.rest_rots[b]
        basis[:, k] = np.einsum("ba,tcb,tcd,de->tae", rest, parent, g[:, b], rest)  # R^T Gp^T Gb R
    quats = quat_wxyz(basis)  # sign-continuous in time per bone
    r = binding.root_bone
    rest_head = rig.rest_heads[r]
    # Above the root bone nothing moves (its ancestors are keyed at rest), so its location is the
    # head's displacement in its rest frame.
    location = (root_head - rest_head) @ rig.rest_rots[r]
    return RetargetedMotion(
        bones=[rig.bone_names[b] for b in binding.keyed],
        quats=quats,
        root_bone=rig.bone_names[r],
        root_location=location,
        positions=pos,
        foot_lift_cm=float(100 * np.abs(lift).max()),
    )


def pose_to_canonical(binding: Binding, pose: dict[str, tuple]) -> np.ndarray:
    """Canonical local rotations [22, 3, 3] of a rig pose (pose-bone quaternions w, x, y, z by bone name)."""
    rig = binding.rig
    g = np.empty((len(rig.bone_names), 3, 3))
    for b, p in enumerate(rig.parents):
        basis = matrix_from_wxyz(np.asarray(pose.get(rig.bone_names[b], (1.0, 0.0, 0.0, 0.0))))
        rest = rig.rest_rots[b]
        delta = rest @ basis @ rest.T
        g[b] = delta if p < 0 else g[p] @ delta
    world = np.empty((N_JOINTS, 3, 3))
    for j in range(N_JOINTS):
        b = binding.bone_of[j]
        if b >= 0:
            world[j] = BLENDER_AXES.T @ g[b] @ BLENDER_AXES @ binding.align[j]
        else:
            world[j] = world[PARENTS[j]]
    local = world.copy()
    for j in range(1, N_JOINTS):
        local[j] = world[PARENTS[j]].T @ world[j]
    return local
