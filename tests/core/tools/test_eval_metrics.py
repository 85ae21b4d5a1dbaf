# SPDX-License-Identifier: GPL-3.0-or-later
"""The evaluation metrics on cases whose answer is known."""

import numpy as np
import pytest

from pcdance_addon.motion.skeleton import JOINT_INDEX, forward_kinematics
from tools.eval.eval_metrics import (
    beat_f_measure,
    diversity,
    frechet_distance,
    geometric_features,
    jerk,
    kernel_distance,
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


def test_kid_is_unbiased_where_fid_grows_with_fewer_samples():
    """Two sets from one Gaussian: KID's mean over many small draws is 0 within its spread, while FID on
    the same draws sits clearly above 0 (its small-sample bias, which the bootstrap's repeats feed). A
    shifted set's KID is clearly positive. A biased estimate (the diagonal kept) fails the first."""
    rng = np.random.default_rng(1)
    kid, fid = [], []
    for _ in range(200):
        a, b = rng.normal(size=(40, 4)), rng.normal(size=(40, 4))
        kid.append(kernel_distance(a, b))
        fid.append(frechet_distance(a, b))
    assert abs(np.mean(kid)) < 3 * np.std(kid) / np.sqrt(len(kid))
    assert np.mean(fid) > 0.3
    shifted = [kernel_distance(rng.normal(size=(40, 4)), rng.normal(size=(40, 4)) + 1.0) for _ in range(20)]
    assert np.mean(shifted) > 10 * np.std(kid)
    assert np.isnan(kernel_distance(np.zeros((1, 4)), np.zeros((5, 4))))


def test_beat_f_measure_counts_each_beat_once_within_70_ms():
    music = np.array([1.0, 2.0, 3.0, 4.0])
    # 1.05 and 2.06 hit; 2.02 is a second motion beat near the same music beat, which counts once.
    score = beat_f_measure(music, np.array([1.05, 2.02, 2.06, 3.5]))
    assert score["precision"] == pytest.approx(2 / 4) and score["recall"] == pytest.approx(2 / 4)
    assert score["f"] == pytest.approx(0.5)
    assert beat_f_measure(music, music)["f"] == 1.0
    assert np.isnan(beat_f_measure(music, np.zeros(0))["f"])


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


def test_a_claim_is_judged_on_the_paired_difference_and_a_tie_does_not_pass_a_no_worse_claim():
    """Better: the whole interval of a - b on the claimed side. No worse: its worse end within 10 % of
    the other row. Two rows whose own intervals overlap can still differ, paired, and a tie (an
    interval holding 0 but reaching past the margin) no longer passes "no worse"."""
    from tools.eval.report import NO_WORSE, claim_verdict

    assert claim_verdict(-1.0, (-1.5, -0.5), lower=True) == "holds"
    assert claim_verdict(-1.0, (-1.5, -0.5), lower=False) == "no"
    assert claim_verdict(0.2, (-0.3, 0.7), lower=False).startswith("not shown")
    assert claim_verdict(1.0, (0.4, 1.6), lower=False) == "holds"
    # No worse than b (= 10): lower is better, a - b up to +1 allowed.
    assert claim_verdict(0.2, (-0.5, 0.9), lower=True, kind=NO_WORSE, other=10.0).startswith("holds")
    assert claim_verdict(0.5, (-0.5, 1.5), lower=True, kind=NO_WORSE, other=10.0).startswith("not shown")
    assert claim_verdict(3.0, (2.0, 4.0), lower=True, kind=NO_WORSE, other=10.0) == "no"


def test_the_bootstrap_draws_every_seed_pairs_the_rows_and_centres_a_biased_figure():
    """Rows whose dances differ only by seed: a row's interval reflects its seeds' spread (a draw over
    seed 0 alone would be a single point), two rows of the same records differ by exactly 0 in every
    draw (paired), and a figure the resampling biases (a maximum here) is moved back around its
    estimate."""
    from tools.eval.harness import COLUMNS, bootstrap_draws, difference_interval, interval

    class Flat:
        """A reference whose aggregate is a row's mean BAS (the rest constant)."""

    records = {
        "a": [[{"bas": v} for v in (0.1, 0.2, 0.3)], [{"bas": v} for v in (0.5, 0.6, 0.7)]],
        "b": [[{"bas": v} for v in (0.1, 0.2, 0.3)], [{"bas": v} for v in (0.5, 0.6, 0.7)]],
    }
    import tools.eval.harness as harness

    original = harness.aggregate
    harness.aggregate = lambda recs, ref: {c: float(np.mean([r["bas"] for r in recs])) for c in COLUMNS}
    try:
        draws = bootstrap_draws(records, Flat(), resamples=200)
    finally:
        harness.aggregate = original
    values = [d["BAS"] for d in draws["a"]]
    assert np.std(values) > 0.02 and min(values) < 0.4 < max(values)
    difference, span = difference_interval(0.4, 0.4, draws["a"], draws["b"], "BAS")
    assert difference == 0.0 and span == (0.0, 0.0)
    biased = np.random.default_rng(0).normal(1.0, 0.1, 500) + 0.5  # draws that sit 0.5 above the estimate
    low, high = interval(1.0, biased)
    assert low < 1.0 < high and abs((low + high) / 2 - 1.0) < 0.05


def test_the_cross_fitted_judge_only_judges_windows_of_material_it_never_saw():
    """Two folds of database dances: a window whose units all come from one fold is judged by that
    fold's judge (fit on the other), a window mixing folds by none, and a real dance (no database
    material) by both. A judge that saw its window's material would be the in-sample judge again."""
    from types import SimpleNamespace

    from tools.eval.harness import Dance, Harness

    class Fixed:
        def __init__(self, letter):
            self.model = SimpleNamespace(predict=lambda x: np.array([letter] * len(x)))

    h = Harness.__new__(Harness)
    h.fold_of = {"DANCE_W_1": 0, "DANCE_W_2": 1}
    h.fold_judges = [Fixed("A"), Fixed("B")]
    db = SimpleNamespace(
        sources=[{"name": "DANCE_W_1"}, {"name": "DANCE_W_2 (mirrored)"}],
        source_index=np.array([0, 0, 0, 1, 1, 1]),
    )
    positions = _standing(360)  # three 4-s windows
    generated = Dance("song", positions, np.zeros(0, int), path=np.arange(6), unit_starts=np.arange(6) * 2.0)
    # Windows: units 0-1 (fold 0), units 2-3 (folds 0 and 1: left out), units 4-5 (fold 1).
    assert h.cross_fitted_styles(generated, db).tolist() == ["A", "B"]
    real = Dance("song", positions, np.zeros(0, int))
    assert sorted(h.cross_fitted_styles(real, db).tolist()) == ["A"] * 3 + ["B"] * 3
