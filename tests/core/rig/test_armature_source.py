# SPDX-License-Identifier: GPL-3.0-or-later
"""Sampled Blender bone matrices -> SourceMotion: exact on a known motion, clear errors on bad samples."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.errors import InputFileError
from pcdance_addon.motion.skeleton import (
    JOINT_NAMES,
    OFFSETS,
    PARENTS,
    forward_kinematics,
    joint_positions,
    world_rotations,
)
from pcdance_addon.rig.armature_source import BLENDER_AXES, source_from_samples


def _samples(local, root, rest_rot):
    """World matrices (Blender axes) of bones whose rest orientation is ``rest_rot`` [J, 3, 3]."""
    rot = world_rotations(local, PARENTS)
    pos = joint_positions(rot, root, OFFSETS, PARENTS)
    rest_pos = forward_kinematics(np.eye(3)[None, None].repeat(22, 1), np.zeros((1, 3)), OFFSETS, PARENTS)
    rest = np.tile(np.eye(4), (22, 1, 1))
    rest[:, :3, :3] = rest_rot
    rest[:, :3, 3] = rest_pos[0] @ BLENDER_AXES.T
    pose = np.tile(np.eye(4), (len(local), 22, 1, 1))
    pose[..., :3, :3] = np.einsum(
        "ab,tjbc,dc,jde->tjae", BLENDER_AXES, rot, BLENDER_AXES, rest_rot
    )  # BLENDER_AXES G BLENDER_AXES^T B
    pose[..., :3, 3] = pos @ BLENDER_AXES.T
    return rest, pose


def test_known_motion_comes_back_exactly_whatever_the_bone_rest_orientation():
    local = Rotation.random(4 * 22, random_state=0).as_matrix().reshape(4, 22, 3, 3)
    root = np.random.default_rng(1).normal(size=(4, 3))
    rest_rot = Rotation.random(22, random_state=2).as_matrix()
    rest, pose = _samples(local, root, rest_rot)
    src = source_from_samples("rig/act", list(JOINT_NAMES), list(PARENTS), rest, pose, 30.0)
    assert np.abs(src.local_rot - local).max() < 1e-9
    assert np.abs(src.root_pos - root).max() < 1e-9
    assert np.abs(src.offsets - OFFSETS).max() < 1e-9


def test_scale_in_the_matrices_is_not_taken_for_rotation():
    local = Rotation.random(2 * 22, random_state=3).as_matrix().reshape(2, 22, 3, 3)
    rest, pose = _samples(local, np.zeros((2, 3)), np.tile(np.eye(3), (22, 1, 1)))
    rest[:, :3, :3] *= 2.0
    pose[..., :3, :3] *= 2.0
    src = source_from_samples("rig/act", list(JOINT_NAMES), list(PARENTS), rest, pose, 30.0)
    assert np.abs(src.local_rot - local).max() < 1e-9


@pytest.mark.parametrize(
    "spoil, message",
    [
        (lambda r, p, par: (r, p[:1], par), "fewer than two frames"),
        (lambda r, p, par: (r, np.where(np.arange(4)[:, None, None, None] == 1, np.nan, p), par), "NaN"),
        (lambda r, p, par: (r, p, [-1, -1] + par[2:]), "several unparented bones"),
        (lambda r, p, par: (r * np.diag([-1.0, 1, 1, 1]), p, par), "mirrored"),
        (lambda r, p, par: (r, p[:, :5], par), "do not match 22 bones"),
    ],
)
def test_bad_samples_name_the_armature(spoil, message):
    rest, pose = _samples(np.tile(np.eye(3), (4, 22, 1, 1)), np.zeros((4, 3)), np.tile(np.eye(3), (22, 1, 1)))
    rest, pose, parents = spoil(rest, pose, list(PARENTS))
    with pytest.raises(InputFileError, match=f"rig/act: .*{message}"):
        source_from_samples("rig/act", list(JOINT_NAMES), parents, rest, pose, 30.0)
