# SPDX-License-Identifier: GPL-3.0-or-later
"""What an encoder training epoch draws: balanced styles, mirror images, gains that act as gains."""

import numpy as np

from pcdance_addon.music.features import DB_RANGE
from tools.train.training_batches import GAIN_DB, augmented_arrays, balanced_weights, draw_epoch


def _data(n=8):
    rng = np.random.default_rng(0)
    return {
        "music_logmel": rng.uniform(-1, 1, (n, 1, 96, 200)).astype(np.float32),
        "music_rhythm": rng.uniform(-1, 1, (n, 2, 200)).astype(np.float32),
        "dance_rot6d": rng.normal(size=(2 * n, 6, 22, 60)).astype(np.float32),
        "dance_rhythm": rng.normal(size=(2 * n, 5, 60)).astype(np.float32),
        "dance_of_music": np.stack([np.arange(n), n + np.arange(n)], axis=1),
    }


def test_the_sampler_balances_styles():
    styles = np.array([3] * 70 + [0] * 10 + [1] * 20)  # waltz-heavy, as the training dances are
    weights = balanced_weights(styles)
    assert np.isclose(weights.sum(), 1.0)
    for s in (0, 1, 3):
        assert np.isclose(weights[styles == s].sum(), 1 / 3)
    drawn, mirror, gain = draw_epoch(np.random.default_rng(1), np.arange(100), weights, 30000)
    share = np.bincount(styles[drawn], minlength=4) / len(drawn)
    assert np.allclose(share[[0, 1, 3]], 1 / 3, atol=0.02)
    assert 0.47 < mirror.mean() < 0.53 and GAIN_DB[0] <= gain.min() and gain.max() <= GAIN_DB[1]
    # The same generator state draws the same epoch: training is deterministic.
    again = draw_epoch(np.random.default_rng(1), np.arange(100), weights, 30000)
    assert (again[0] == drawn).all() and (again[1] == mirror).all() and (again[2] == gain).all()


def test_a_gain_shifts_levels_and_a_mirror_takes_the_mirror_row():
    data = _data()
    rows, mirror, gain = np.array([0, 3, 5]), np.array([False, True, False]), np.array([0.0, -6.0, -3.0])
    logmel, rhythm, rot6d, drhythm = augmented_arrays(data, rows, mirror, gain)
    want = np.maximum(data["music_logmel"][3] - 6.0 / (DB_RANGE / 2), -1.0)
    np.testing.assert_allclose(logmel[1], want, atol=1e-6)
    np.testing.assert_allclose(logmel[0], data["music_logmel"][0])
    # RMS level shifts like the log-mel; the onset curve (a difference of log powers) does not.
    np.testing.assert_allclose(rhythm[2, 1], np.maximum(data["music_rhythm"][5, 1] - 3.0 / 40.0, -1.0), atol=1e-6)
    np.testing.assert_allclose(rhythm[:, 0], data["music_rhythm"][rows, 0])
    assert logmel.min() >= -1.0
    np.testing.assert_array_equal(rot6d[1], data["dance_rot6d"][8 + 3])  # the mirror image of unit 3
    np.testing.assert_array_equal(drhythm[0], data["dance_rhythm"][0])
    assert (data["music_logmel"][3] != logmel[1]).any()  # the source arrays are untouched
