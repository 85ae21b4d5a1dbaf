# SPDX-License-Identifier: GPL-3.0-or-later
"""Canonical <-> pose-bone rotations: the two directions undo each other, and signs stay continuous."""

import numpy as np
from scipy.spatial.transform import Rotation

from pcdance_addon.rig.rig_pose import basis_to_canonical, canonical_to_basis, matrix_from_wxyz, quat_wxyz


def test_basis_round_trip_is_the_identity():
    rng = np.random.default_rng(3)
    local = Rotation.random(5 * 22, random_state=1).as_matrix().reshape(5, 22, 3, 3)
    rest = Rotation.random(22, random_state=2).as_matrix()
    quats, loc = canonical_to_basis(local, rng.normal(size=(5, 3)), rest, np.zeros(3))
    assert quats.shape == (5, 22, 4) and loc.shape == (5, 3)
    for t in range(5):
        assert np.abs(basis_to_canonical(quats[t], rest) - local[t]).max() < 1e-10


def test_quaternions_do_not_flip_between_frames():
    angles = np.linspace(0, 4 * np.pi, 200)  # two full turns pass through q -> -q
    rot = Rotation.from_rotvec(np.outer(angles, [0, 0, 1])).as_matrix()[:, None]
    q = quat_wxyz(rot)
    assert (np.sum(q[1:] * q[:-1], axis=-1) > 0).all()
    assert np.abs(matrix_from_wxyz(q) - rot).max() < 1e-12
