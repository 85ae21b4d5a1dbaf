# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.rig.key_reduction import KeyTolerance, kept_frames


def _interpolated(values, frames):
    """Linear interpolation of ``values`` [T, C] between the kept ``frames``, at every frame."""
    t = np.arange(len(values))
    return np.stack([np.interp(t, frames, values[frames, c]) for c in range(values.shape[1])], axis=1)


def test_a_straight_line_keeps_its_two_ends():
    values = np.linspace(0.0, 3.0, 50)[:, None] * np.array([1.0, -2.0])
    assert kept_frames(values, 1e-9).tolist() == [0, 49]


@pytest.mark.parametrize("tolerance", [0.002, 0.01, 0.05])
def test_every_frame_is_within_the_tolerance_and_fewer_are_kept_the_looser_it_is(tolerance):
    """Sines of 3 s period or so, at 30 fps: 0.05 is about 8 frames a key, 0.002 under 2."""
    rng = np.random.default_rng(0)
    t = np.arange(600) / 30.0
    values = np.stack([np.sin(2.1 * t + p) * a for p, a in rng.uniform(0.2, 1.0, (4, 2))], axis=1)
    frames = kept_frames(values, tolerance)
    assert np.abs(_interpolated(values, frames) - values).max() <= tolerance + 1e-12
    tighter = kept_frames(values, tolerance / 2)
    assert len(frames) < len(tighter) < len(values)
    if tolerance >= 0.05:
        assert len(frames) * 3 <= len(values)  # a smooth curve needs far fewer keys than frames


def test_each_channel_has_its_own_tolerance():
    t = np.arange(300) / 30.0
    values = np.stack([np.sin(t), 100.0 * np.sin(t)], axis=1)  # the second channel in other units
    frames = kept_frames(values, [0.01, 1.0])
    error = np.abs(_interpolated(values, frames) - values).max(axis=0)
    assert error[0] <= 0.01 and error[1] <= 1.0
    assert len(kept_frames(values, [0.01, 0.01])) > len(frames)  # the same tolerance on both: more keys


def test_the_frames_to_keep_are_kept_even_on_a_straight_line():
    values = np.linspace(0.0, 1.0, 100)[:, None]
    assert kept_frames(values, 0.1, keep=[10, 57, 200, -3]).tolist() == [0, 10, 57, 99]


def test_a_negative_or_missing_tolerance_is_refused_by_name():
    for tolerance in (KeyTolerance(angle_degrees=-1.0), KeyTolerance(distance_cm=float("nan"))):
        with pytest.raises(SettingError, match="key reduction"):
            tolerance.check()
    KeyTolerance(0.0, 0.0).check()
    with pytest.raises(ValueError, match="tolerance"):
        kept_frames(np.zeros((5, 1)), -0.1)


def test_a_rotation_stays_within_the_angle_and_a_location_within_the_distance():
    """By kind: the angle between the interpolated (normalised) rotation and the frame's, and the
    distance between locations, each within its tolerance at every frame."""
    from scipy.spatial.transform import Rotation

    from pcdance_addon.rig.key_reduction import quaternion_angle

    t = np.arange(400)[:, None] / 30.0
    turning = np.array([0.9, -0.6, 0.4]) * np.sin(t * np.array([1.7, 2.3, 2.9]) + np.array([0.0, 1.0, 2.0]))
    quats = Rotation.from_rotvec(turning).as_quat()
    for k in range(1, len(quats)):  # one hemisphere, as the action writer keys them
        if np.dot(quats[k], quats[k - 1]) < 0:
            quats[k] = -quats[k]
    tolerance = KeyTolerance(angle_degrees=2.0, distance_cm=1.0)
    frames = kept_frames(quats, tolerance.angle_radians(), kind="rotation")
    angle = quaternion_angle(_interpolated(quats, frames), quats)
    assert np.degrees(angle.max()) <= 2.0 and len(frames) < len(quats) / 3
    # The same bound per component (a quarter of the angle each) keeps more keys for the same angle.
    assert len(kept_frames(quats, tolerance.angle_radians() / 4)) > len(frames)
    travel = np.concatenate([np.cos(t), 0.1 * np.sin(3 * t), np.sin(t)], axis=1)
    frames = kept_frames(travel, tolerance.location_metres(), kind="distance")
    assert np.linalg.norm(_interpolated(travel, frames) - travel, axis=1).max() <= 0.01
    with pytest.raises(ValueError, match="kind"):
        kept_frames(travel, 0.01, kind="euler")
