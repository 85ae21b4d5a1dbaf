# SPDX-License-Identifier: GPL-3.0-or-later
"""Rigify's IK controls posed from its FK pose, so the IK limbs play the dance the FK limbs were keyed with.

A generated Rigify rig has an FK and an IK chain on every limb, and a switch between them (the
``IK_FK`` property on ``thigh_parent.L`` and the like). The dance is keyed on the FK controls; this
gives, frame by frame, where the IK controls go for the IK chain to land on the same pose:

- the IK end control (``foot_ik.L``, ``hand_ik.L``) and the toe follow their FK bones rigidly, as they
  sat at rest (``follow``);
- the pole target (``thigh_ik_target.L``) keeps the place it has at rest in the frame the limb makes
  (hip to ankle, and the knee's side of that line), so the IK knee bends where the FK knee does
  (``pole_positions``).

Matrices are armature-space 4x4 (Blender's ``PoseBone.matrix`` and ``Bone.matrix_local``), read by
the bpy layer (``scene/rigify_ik.py``), which also writes the keys.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class IKLimb:
    """One Rigify limb: its IK/FK switch bone, FK chain (root, middle, end), IK pole target, the
    (FK bone, IK control) pairs whose IK control follows the FK bone (the first one the limb's end,
    the rest hung below it), and the IK chain's middle bone (its head: the IK knee or elbow)."""

    switch: str
    fk_chain: tuple[str, str, str]
    pole: str
    followers: tuple[tuple[str, str], ...]
    ik_middle: str

    def bones(self) -> list[str]:
        """Every bone this limb's IK bake reads or writes."""
        pairs = (b for pair in self.followers for b in pair)
        return [self.switch, *self.fk_chain, self.pole, *pairs, self.ik_middle]


RIGIFY_IK_LIMBS = tuple(
    limb
    for s in ("L", "R")
    for limb in (
        IKLimb(
            f"thigh_parent.{s}",
            (f"thigh_fk.{s}", f"shin_fk.{s}", f"foot_fk.{s}"),
            f"thigh_ik_target.{s}",
            ((f"foot_fk.{s}", f"foot_ik.{s}"), (f"toe_fk.{s}", f"toe_ik.{s}")),
            f"MCH-shin_ik.{s}",
        ),
        IKLimb(
            f"upper_arm_parent.{s}",
            (f"upper_arm_fk.{s}", f"forearm_fk.{s}", f"hand_fk.{s}"),
            f"upper_arm_ik_target.{s}",
            ((f"hand_fk.{s}", f"hand_ik.{s}"),),
            f"MCH-forearm_ik.{s}",
        ),
    )
)


def missing_ik_bones(bone_names) -> list[str]:
    """The bones of Rigify's four IK limbs that ``bone_names`` lacks (none: the rig can take IK keys)."""
    have = set(bone_names)
    return [b for limb in RIGIFY_IK_LIMBS for b in limb.bones() if b not in have]


def follow(fk_now: np.ndarray, fk_rest: np.ndarray, ik_rest: np.ndarray) -> np.ndarray:
    """Where an IK control goes [..., 4, 4] when its FK bone is at ``fk_now`` [..., 4, 4]: carried with
    it as it sat at rest (``fk_rest``, ``ik_rest`` [4, 4])."""
    return fk_now @ (np.linalg.inv(fk_rest) @ ik_rest)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _limb_frames(root: np.ndarray, mid: np.ndarray, end: np.ndarray, side_hint: np.ndarray) -> np.ndarray:
    """Orthonormal frames [..., 3, 3] (columns: root to end, the middle joint's side of that line, their
    cross product). Where the limb is nearly straight, the side fades into ``side_hint``'s."""
    along = _unit(end - root)
    off = mid - root
    off = off - np.sum(off * along, axis=-1, keepdims=True) * along
    hint = side_hint - np.sum(side_hint * along, axis=-1, keepdims=True) * along
    length = np.linalg.norm(end - root, axis=-1, keepdims=True)
    # Bent by more than 1 % of the limb's reach: the middle joint's side alone; straighter, blended.
    weight = np.clip(np.linalg.norm(off, axis=-1, keepdims=True) / np.maximum(0.01 * length, 1e-12), 0.0, 1.0)
    side = _unit(weight * _unit(off) + (1.0 - weight) * _unit(hint))
    return np.stack([along, side, np.cross(along, side)], axis=-1)


def pole_positions(chain_now: np.ndarray, chain_rest: np.ndarray, root_rot_now, root_rot_rest, pole_rest):
    """Pole target positions [T, 3] for the limb at ``chain_now`` [T, 3 joints, 3] (root, middle, end
    heads, armature space), keeping the pole's rest place (``pole_rest`` [3]) in the limb's frame,
    measured from the middle joint. A straight limb takes its side from the root bone's turn
    (``root_rot_now`` [T, 3, 3] against ``root_rot_rest`` [3, 3]), which carries the rest side along."""
    root, mid, end = chain_rest
    if np.linalg.norm(np.cross(_unit(mid - root), _unit(end - root))) < 1e-6:
        # Rigify's IK needs a bend at rest too; a limb dead straight there has no side for its pole.
        raise ValueError("the limb is straight in its rest pose: no side for its pole")
    rest = _limb_frames(root, mid, end, mid - root)
    carried_side = (root_rot_now @ root_rot_rest.T) @ rest[:, 1]
    now = _limb_frames(chain_now[:, 0], chain_now[:, 1], chain_now[:, 2], carried_side)
    local = rest.T @ (np.asarray(pole_rest) - chain_rest[1])
    return chain_now[:, 1] + now @ local
