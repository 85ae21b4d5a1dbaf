# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from pcdance_addon.motion import rotation
from pcdance_addon.motion.rotation import (
    matrix_to_6d,
    resample_rotations,
    resample_rotations_at,
    sixd_to_matrix,
    swing_between,
    triad,
    yaw_matrix,
    yaw_of,
)


def test_6d_round_trip():
    rot = Rotation.random(50, random_state=1).as_matrix()
    assert np.allclose(sixd_to_matrix(matrix_to_6d(rot)), rot, atol=1e-12)
    assert matrix_to_6d(rot).shape == (50, 6)


def test_6d_of_noisy_input_is_a_rotation():
    sixd = matrix_to_6d(Rotation.random(10, random_state=2).as_matrix()) + 0.05
    rot = sixd_to_matrix(sixd)
    assert np.allclose(rot @ np.swapaxes(rot, -1, -2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(rot), 1.0)


def test_triad_maps_primary_exactly_and_secondary_best():
    true = Rotation.random(20, random_state=3).as_matrix()
    p_rest, s_rest = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.2, 0.0])
    rot = triad(p_rest, s_rest, true @ p_rest * 3.0, true @ s_rest)
    assert np.allclose(rot, true, atol=1e-12)


def test_swing_between_handles_antiparallel():
    a = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    b = np.array([[-1.0, 0, 0], [0, 0, 2.0], [0, 0, 1.0]])
    rot = swing_between(a, b)
    out = np.einsum("nab,nb->na", rot, a)
    assert np.allclose(out, b / np.linalg.norm(b, axis=1, keepdims=True), atol=1e-12)


def test_slerp_resampling_keeps_endpoints_and_interpolates_angle():
    angles = np.linspace(0, 90, 121)  # 1 s at 120 fps, turning 90 degrees about z
    rot = Rotation.from_euler("z", angles[:, None], degrees=True).as_matrix()[:, None]
    out = resample_rotations(rot, 120.0, 30.0)
    assert out.shape == (31, 1, 3, 3)
    got = Rotation.from_matrix(out[:, 0]).as_euler("xyz", degrees=True)[:, 2]
    assert np.allclose(got, np.linspace(0, 90, 31), atol=1e-9)


def test_resampling_is_scipys_slerp_for_every_joint_at_any_time(monkeypatch):
    """The one-call resampling against scipy's Slerp run joint by joint, at random times, the clip's
    ends included; a time outside the clip is refused, as Slerp refuses it."""
    rng = np.random.default_rng(4)
    steps = Rotation.from_rotvec(rng.normal(0.0, 0.3, (40 * 5, 3))).as_matrix().reshape(40, 5, 3, 3)
    rot = np.empty_like(steps)
    rot[0] = Rotation.random(5, random_state=5).as_matrix()
    for t in range(1, 40):
        rot[t] = rot[t - 1] @ steps[t]
    times = np.r_[0.0, np.sort(rng.uniform(0, 39 / 30, 200)), 39 / 30]
    want = np.stack(
        [Slerp(np.arange(40) / 30, Rotation.from_matrix(rot[:, j]))(times).as_matrix() for j in range(5)], 1
    )
    whole = resample_rotations_at(rot, 30.0, times)
    assert np.abs(whole - want).max() < 1e-12
    # In pieces of 7 times (a long dance goes in pieces, to bound its memory), the same to the last bit.
    monkeypatch.setattr(rotation, "RESAMPLE_PIECE", 7)
    assert np.array_equal(resample_rotations_at(rot, 30.0, times), whole)
    with pytest.raises(ValueError, match="within the clip"):
        resample_rotations_at(rot, 30.0, np.array([39 / 30 + 0.01]))


def test_yaw_round_trip():
    angle = np.array([-2.0, -0.3, 0.0, 1.0, 3.0])
    assert np.allclose(yaw_of(yaw_matrix(angle)), angle)
