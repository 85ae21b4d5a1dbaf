# SPDX-License-Identifier: GPL-3.0-or-later
"""Canonical rotations <-> Blender pose-bone rotations for an armature built on the canonical skeleton.

Axes: the canonical skeleton is y up and faces +z; Blender is z up and characters face -Y. ``BLENDER_AXES`` (C)
turns canonical (x, y, z) into Blender (x, -z, y). A pose bone's rotation (its basis) is relative
to its rest orientation ``B`` (armature space), so a canonical local rotation ``L`` (relative to
world-aligned rest frames) is the basis ``B^T (C L C^T) B``; the root's location is
``B^T (C p - head)``. No bpy here: the Blender layer passes the rest matrices in.
"""

import numpy as np
from scipy.spatial.transform import Rotation

BLENDER_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def quat_wxyz(rot: np.ndarray) -> np.ndarray:
    """Quaternions (w, x, y, z) of rotation matrices [..., 3, 3], Blender's order, sign-continuous in time.

    With a leading time axis ([T, J, 3, 3]) neighbouring frames are kept on one side (q and -q are
    the same rotation), so interpolated F-curves do not flip.
    """
    shape = rot.shape[:-2]
    xyzw = Rotation.from_matrix(rot.reshape(-1, 3, 3)).as_quat().reshape(*shape, 4)
    q = np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)
    return sign_continuous(q) if q.ndim == 3 else q


def sign_continuous(q: np.ndarray) -> np.ndarray:
    """Quaternions [T, ..., 4] with each frame's sign the one nearest the frame before (q and -q are
    the same rotation), so interpolated F-curves do not flip; in place, and returned."""
    flips = np.sign(np.sum(q[1:] * q[:-1], axis=-1))
    flips[flips == 0] = 1
    q[1:] *= np.cumprod(flips, axis=0)[..., None]
    return q


def matrix_from_wxyz(q: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] of Blender-order quaternions [..., 4] (normalised first)."""
    q = np.asarray(q, dtype=np.float64)
    xyzw = np.concatenate([q[..., 1:], q[..., :1]], axis=-1)
    return Rotation.from_quat(xyzw.reshape(-1, 4)).as_matrix().reshape(*q.shape[:-1], 3, 3)


def canonical_to_basis(local_rot: np.ndarray, root_pos: np.ndarray, rest: np.ndarray, root_head: np.ndarray):
    """Pose-bone quaternions [T, J, 4] (w, x, y, z) and root location [T, 3] for a canonical motion.

    ``rest`` [J, 3, 3] is each bone's rest orientation in armature space, in canonical joint order;
    ``root_head`` the root bone's rest head (armature space, metres).
    """
    world = np.einsum("ab,tjbc,dc->tjad", BLENDER_AXES, local_rot, BLENDER_AXES)  # C L C^T
    basis = np.einsum("jba,tjbc,jcd->tjad", rest, world, rest)  # B^T (C L C^T) B
    loc = np.einsum("ba,tb->ta", rest[0], root_pos @ BLENDER_AXES.T - root_head)
    return quat_wxyz(basis), loc


def basis_to_canonical(basis_wxyz: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Canonical local rotations [J, 3, 3] of a pose given as pose-bone quaternions [J, 4]: the inverse."""
    basis = matrix_from_wxyz(basis_wxyz)
    world = np.einsum("jab,jbc,jdc->jad", rest, basis, rest)  # B M B^T
    return np.einsum("ba,jbc,cd->jad", BLENDER_AXES, world, BLENDER_AXES)  # C^T (.) C
