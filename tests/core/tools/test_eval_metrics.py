# SPDX-License-Identifier: GPL-3.0-or-later
"""The evaluation metrics on cases whose answer is known."""

import numpy as np
import pytest

from pcdance_addon.motion.skeleton import JOINT_INDEX, forward_kinematics
from tools.eval.eval_metrics import (
    diversity,
    frechet_distance,
    geometric_features,
    jerk,
    kinetic_features,
    normalise,
    pfc,
)


def _standing(frames=90):
    """The canonical T-pose standing still, [T, 22, 3]."""
    rot = np.broadcast_to(np.eye(3), (frames, 22, 3, 3))
    return forward_kinematics(rot, np.tile([0.0, 0.95, 0.0], (frames, 1)))


def test_fid_is_zero_for_the_same_set_and_the_squared_shift_for_a_shifted_one():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(4000, 3))
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-8)
    shift = np.array([1.0, 2.0, 0.0])
    assert frechet_distance(a, a + shift) == pytest.approx(5.0, rel=1e-6)
    # Scaled by 2: the covariance term is (1 + 4 - 2 * 2) = 1 per dimension, about 3 in all.
    assert frechet_distance(a, 2 * a) == pytest.approx(3.0, rel=0.05)


def test_diversity_and_normalisation():
    assert diversity(np.array([[0.0, 0.0], [3.0, 4.0]])) == pytest.approx(5.0)
    ref, other = normalise(np.array([[0.0], [2.0]]), np.array([[4.0]]))
    assert ref.ravel().tolist() == [-1.0, 1.0] and other.ravel().tolist() == [3.0]


def test_kinetic_features_of_a_body_gliding_at_constant_speed():
    pos = _standing()
    pos = pos + (np.arange(len(pos)) / 30.0)[:, None, None] * np.array([0.6, 0.0, 0.8])  # 1 m/s on the floor
    k = kinetic_features(pos, 30.0).reshape(22, 3)
    assert np.allclose(k[:, 0], 1.0) and np.allclose(k[:, 1], 0.0) and np.allclose(k[:, 2], 0.0, atol=1e-9)


def test_geometric_features_of_standing_still():
    g = geometric_features(_standing(), 30.0)
    assert g.shape == (32,)
    assert (g[[12, 13, 21, 22, 31]] == 0).all()  # nothing moves fast
    assert g[28] == 0.0  # not lying down (the trunk is not within 70-110 degrees of the up axis)
    assert g[23] == 1.0 and g[24] == 1.0  # T-pose: both upper arms away from the trunk
    assert g[6] == 0.0 and g[19] == 0.0  # straight elbows and knees: not bent below 110 degrees


def test_a_raised_foot_is_seen():
    pos = _standing()
    pos[:, [JOINT_INDEX["r_ankle"], JOINT_INDEX["r_foot"]], 1] += 0.5  # right foot 50 cm up
    assert geometric_features(pos, 30.0)[16] == 1.0 and geometric_features(_standing(), 30.0)[16] == 0.0


def test_pfc_is_zero_with_planted_feet_and_positive_when_they_slide_while_the_body_accelerates():
    still = _standing()
    assert pfc(still + 0.0, 30.0) == 0.0
    t = np.arange(len(still)) / 30.0
    sliding = still + (0.5 * t**2)[:, None, None] * np.array([1.0, 0.0, 0.0])  # all of it accelerating
    assert pfc(sliding, 30.0) > 0.0


def test_jerk_is_zero_for_a_parabola_and_constant_for_a_cubic():
    t = np.arange(60) / 30.0
    pos = _standing(60)
    assert np.allclose(jerk(pos + (t**2)[:, None, None] * [1.0, 0, 0], 30.0), 0.0, atol=1e-6)
    assert np.allclose(jerk(pos + (t**3)[:, None, None] * [1.0, 0, 0], 30.0), 6.0, atol=1e-6)


def test_a_claim_holds_only_when_the_intervals_part():
    from tools.eval.report import claim_verdict

    assert claim_verdict(1.0, 2.0, (0.8, 1.2), (1.5, 2.5), lower=True) == "holds"
    assert claim_verdict(1.0, 2.0, (0.8, 1.6), (1.5, 2.5), lower=True).startswith("tie")
    assert claim_verdict(1.0, 2.0, (0.8, 1.2), (1.5, 2.5), lower=False) == "no"
    assert claim_verdict(2.0, 1.0, (1.5, 2.5), (0.8, 1.2), lower=False) == "holds"
