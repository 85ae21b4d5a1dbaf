# SPDX-License-Identifier: GPL-3.0-or-later
"""Regenerate Range's core: which ranges work, the crossfade weights and the channel mix."""

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.synthesis.regenerate import CROSSFADE_FRAMES, blend_channels, check_range, range_weights


def test_a_range_outside_the_dance_or_shorter_than_a_unit_is_refused_by_name():
    check_range(100, 200, 1, 288, 24.0)  # fine
    with pytest.raises(SettingError, match="frames 250 to 300 are outside the dance \\(frames 1 to 288\\)"):
        check_range(250, 300, 1, 288, 24.0)
    with pytest.raises(SettingError, match="outside the dance"):
        check_range(0, 100, 1, 288, 24.0)
    with pytest.raises(SettingError, match="21 frames, shorter than one 2-s unit \\(48 frames at 24 fps\\)"):
        check_range(100, 120, 1, 288, 24.0)
    with pytest.raises(SettingError, match="ends before it starts"):
        check_range(200, 100, 1, 288, 24.0)


def test_the_weights_are_one_inside_zero_beyond_the_crossfade_and_smooth_at_both_ends():
    frames = np.arange(0, 301)
    w = range_weights(frames, 100, 200, CROSSFADE_FRAMES)
    assert (w[100:201] == 1).all() and (w[:90] == 0).all() and (w[211:] == 0).all()
    assert (np.diff(w[85:101]) >= 0).all() and (np.diff(w[200:216]) <= 0).all()
    fine = range_weights(np.linspace(89, 101, 1201), 100, 200, CROSSFADE_FRAMES)
    slope = np.gradient(fine, 0.01)
    assert abs(slope[0]) < 1e-3 and abs(slope[-1]) < 1e-3  # no kink where the fade starts or ends
    assert slope.max() == pytest.approx(1.875 / CROSSFADE_FRAMES, rel=0.01)  # the quintic's steepest
    assert (range_weights(frames, 100, 200, 0) == ((frames >= 100) & (frames <= 200))).all()


def test_quaternions_mix_on_one_hemisphere_and_stay_unit():
    old = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    turned = np.array([np.cos(0.2), np.sin(0.2), 0.0, 0.0])
    new = np.stack([-turned] * 3)  # the same rotations, written with the other sign
    mixed = blend_channels(old, new, np.array([0.0, 0.5, 1.0]), quaternion=True)
    assert np.allclose(np.linalg.norm(mixed, axis=1), 1.0)
    assert np.allclose(mixed[0], old[0]) and np.allclose(mixed[2], turned)
    assert np.isclose(2 * np.arccos(mixed[1, 0]), 0.2, atol=1e-3)  # half way, the short way round
    # Half a turn apart: spherical, the turn keeps the weight's pace (a normalised mix would spin at the middle).
    half = blend_channels(
        np.tile([1.0, 0, 0, 0], (101, 1)),
        np.tile([np.cos(1.5), 0, 0, np.sin(1.5)], (101, 1)),
        np.linspace(0, 1, 101),
        True,
    )
    angles = 2 * np.arctan2(half[:, 3], half[:, 0])
    assert np.allclose(np.diff(angles), 3.0 / 100)
    plain = blend_channels(np.zeros((2, 3)), np.ones((2, 3)), np.array([0.25, 1.0]))
    assert np.allclose(plain, [[0.25] * 3, [1.0] * 3])
