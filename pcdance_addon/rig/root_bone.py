# SPDX-License-Identifier: GPL-3.0-or-later
"""Root Motion, Root Bone: the dance's travel on the rig's root bone (the Unreal and Unity convention).

The pelvis dances in place (``motion.root_motion.in_place``) and the rig's top bone above it carries
the ground travel and the turning: at every frame it moves the whole rig by the turn about the
vertical through the pelvis's first spot and the ground displacement since the first frame, so
every bone ends where the travelling dance has it.
"""

import numpy as np

from ..errors import SettingError
from ..motion.canonical import CanonicalMotion
from ..motion.rotation import yaw_matrix, yaw_of
from .retarget import Binding
from .rig_pose import BLENDER_AXES, quat_wxyz


def root_bone(binding: Binding) -> int:
    """The rig's top bone above its pelvis bone; SettingError naming the pelvis bone where it has none."""
    rig = binding.rig
    pelvis = int(binding.bone_of[0])
    top = pelvis
    while rig.parents[top] >= 0:
        top = int(rig.parents[top])
    if top == pelvis:
        raise SettingError(
            "root motion",
            f"Root Bone: the rig has no bone above its pelvis bone '{rig.bone_names[pelvis]}' to carry the travel "
            "(use In Place, or parent the pelvis to a root bone)",
        )
    return top


def root_bone_travel(binding: Binding, motion: CanonicalMotion, pivot: np.ndarray):
    """(The root bone's index, its pose location [T, 3] and rotation [T, 4] (w, x, y, z) in its rest
    frame) that, over ``motion`` in place (``in_place``), play ``motion`` on the rig. ``pivot``: the
    armature-space point the rig turns about (the pelvis head's spot of the first frame; only its
    ground position counts)."""
    rig = binding.rig
    top = root_bone(binding)
    heading = yaw_of(motion.local_rot[:, 0])
    # A turn about the canonical +y is one about Blender's +z; metres scale as the rig does.
    turn = BLENDER_AXES @ yaw_matrix(heading - heading[0]) @ BLENDER_AXES.T  # [T, 3, 3]
    ground = (motion.root_pos - motion.root_pos[0]) * np.array([1.0, 0.0, 1.0])
    shift = binding.scale * ground @ BLENDER_AXES.T  # [T, 3]
    pivot = np.asarray(pivot, dtype=np.float64) * np.array([1.0, 1.0, 0.0])
    # The travel x -> turn (x - pivot) + pivot + shift, seen from the root bone's rest frame (rotation
    # R, head h): its pose basis is R^T turn R, and its location R^T (turn (h - pivot) + pivot + shift - h).
    rest, head = rig.rest_rots[top], rig.rest_heads[top]
    basis = np.einsum("ba,tbc,cd->tad", rest, turn, rest)
    moved = np.einsum("tab,b->ta", turn, head - pivot) + pivot + shift - head
    location = moved @ rest  # R^T v per row
    return top, location, quat_wxyz(basis[:, None])[:, 0]  # sign-continuous in time
