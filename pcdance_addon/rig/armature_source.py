# SPDX-License-Identifier: GPL-3.0-or-later
"""Sampled armature poses (as Blender gives them) to a :class:`SourceMotion`, without bpy.

The Blender layer samples, per frame, every bone's world matrix; this module turns those into the
source convention every loader shares: y up, rotations relative to the rest pose in world axes,
rest offsets in metres. Blender is z up, so ``BLENDER_AXES`` (canonical (x, y, z) -> Blender (x, -z, y)) is
undone here.
"""

import numpy as np

from ..errors import InputFileError
from ..motion.source import SourceMotion
from .rig_pose import BLENDER_AXES


def _rotation_part(m: np.ndarray) -> np.ndarray:
    """The rotation of affine 3x3 blocks [..., 3, 3], scale removed (columns normalised, then polar)."""
    u, _, vt = np.linalg.svd(m)
    r = u @ vt
    # A mirrored bone (negative scale) has no rotation: the caller reports it.
    return r


def source_from_samples(
    name: str,
    bone_names: list[str],
    parents: list[int],
    rest_world: np.ndarray,
    pose_world: np.ndarray,
    fps: float,
) -> SourceMotion:
    """A SourceMotion from rest matrices [J, 4, 4] and posed matrices [T, J, 4, 4], world space, metres.

    ``parents`` index ``bone_names`` (-1 for roots); parents must come before children, as
    Blender lists bones. Raises InputFileError naming the armature for an unusable sample.
    """
    rest_world = np.asarray(rest_world, dtype=np.float64)
    pose_world = np.asarray(pose_world, dtype=np.float64)
    n = len(bone_names)
    if pose_world.ndim != 4 or pose_world.shape[1:] != (n, 4, 4) or rest_world.shape != (n, 4, 4):
        raise InputFileError(name, f"pose samples of shape {pose_world.shape} do not match {n} bones")
    if len(pose_world) < 2:
        raise InputFileError(name, "its action has fewer than two frames")
    if not np.isfinite(pose_world).all():
        raise InputFileError(name, "its action gives NaN or infinite bone transforms")
    if sum(p < 0 for p in parents) != 1:
        raise InputFileError(name, "needs exactly one root bone (the hips); it has several unparented bones")
    if any(p >= j for j, p in enumerate(parents)):
        raise InputFileError(name, "bones are not ordered parents first")
    for j, bone in enumerate(bone_names):
        if np.linalg.det(rest_world[j, :3, :3]) <= 0:
            raise InputFileError(name, f"bone '{bone}' is mirrored (negative scale): apply the scale first")
    rest_rot = _rotation_part(rest_world[:, :3, :3])
    pose_rot = _rotation_part(pose_world[:, :, :3, :3])
    # Rotation relative to rest, in world axes, then into the y-up frame.
    rel = pose_rot @ np.swapaxes(rest_rot, -1, -2)[None]
    rel = np.einsum("ba,tjbc,cd->tjad", BLENDER_AXES, rel, BLENDER_AXES)
    local = rel.copy()
    for j, p in enumerate(parents):
        if p >= 0:
            local[:, j] = np.swapaxes(rel[:, p], -1, -2) @ rel[:, j]
    heads = rest_world[:, :3, 3] @ BLENDER_AXES  # BLENDER_AXES^T h for each row
    offsets = np.zeros((n, 3))
    for j, p in enumerate(parents):
        offsets[j] = heads[j] - heads[p] if p >= 0 else 0.0
    root = pose_world[:, parents.index(-1), :3, 3] @ BLENDER_AXES
    source = SourceMotion(name, list(bone_names), list(parents), offsets, local, root, float(fps), 1.0)
    source.check_finite()
    return source
