# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon.motion.rotation import yaw_of
from pcdance_addon.motion.skeleton import forward_kinematics
from pcdance_addon.synthesis.compose import compose, unit_rotations


@pytest.fixture(scope="module")
def db(default_db):
    return default_db


def _natural_run(db, length=3):
    for start in range(db.n_units - length):
        units = list(range(start, start + length))
        # Not from a clip's first unit, whose opening frame is held (see the calibration-pose test).
        if len(set(db.clip_index[units])) == 1 and db.frame_start[start] > 0:
            return units
    raise AssertionError("no run of consecutive units")


def test_consecutive_units_of_one_clip_come_back_unchanged(db):
    units = _natural_run(db)
    out = compose(db, units)
    assert len(out.cuts) == 0
    original = np.concatenate([unit_rotations(db, u) for u in units])
    # Same body pose everywhere (the pelvis is turned, all other joints untouched).
    assert np.abs(out.motion.local_rot[:, 1:] - original[:, 1:]).max() < 1e-6
    # And the same shape of root path, up to one turn about the vertical and a shift.
    roots = np.concatenate([db.root_pos[u] for u in units])
    steps_in = np.linalg.norm(np.diff(roots[:, [0, 2]], axis=0), axis=1)
    steps_out = np.linalg.norm(np.diff(out.motion.root_pos[:, [0, 2]], axis=0), axis=1)
    assert np.abs(steps_in - steps_out).max() < 1e-4


def test_cuts_continue_position_and_heading_and_are_smoothed(db):
    units = [0, 100, 200, 300]
    smooth = compose(db, units, blend_frames=4)
    raw = compose(db, units, blend_frames=0)
    assert smooth.cuts.tolist() == [60, 120, 180]
    pos_raw, pos_smooth = raw.motion.positions(), smooth.motion.positions()
    for cut in smooth.cuts:
        # The root steps on across the cut about as far as within the units, and keeps its heading.
        jump = np.linalg.norm(raw.motion.root_pos[cut, [0, 2]] - raw.motion.root_pos[cut - 1, [0, 2]])
        assert jump < 0.2
        yaw = yaw_of(raw.motion.local_rot[cut - 2 : cut + 1, 0])
        turn, spin_before = np.angle(np.exp(1j * np.diff(yaw)))[::-1]
        assert abs(turn - spin_before) < 1e-6  # the dancer turns on across the cut as fast as before it
        # Smoothing shrinks the body-pose jump at the cut.
        rel_raw = pos_raw[[cut - 1, cut]] - pos_raw[[cut - 1, cut], :1]
        rel_smooth = pos_smooth[[cut - 1, cut]] - pos_smooth[[cut - 1, cut], :1]
        assert np.linalg.norm(rel_smooth[1] - rel_smooth[0]) < 0.5 * np.linalg.norm(rel_raw[1] - rel_raw[0]) + 1e-6
    # Frames far from any cut are untouched.
    far = [30, 90, 150, 210]
    assert np.abs(smooth.motion.local_rot[far] - raw.motion.local_rot[far]).max() < 1e-12
    assert np.isfinite(forward_kinematics(smooth.motion.local_rot, smooth.motion.root_pos)).all()


def test_a_cut_keeps_the_speed_it_had_instead_of_stalling_on_one_pose(db):
    """Smoothing closes the jump in pose and in velocity: at each cut the joints' acceleration (the
    second difference of their positions about the pelvis) falls far below the raw cut's, and the
    two boundary frames do not share one pose (which would stop every joint for a frame)."""
    units = [0, 100, 200, 300]
    raw = compose(db, units, blend_frames=0).motion
    smooth = compose(db, units, blend_frames=10).motion

    def body(motion):
        pos = motion.positions()
        return pos - pos[:, :1]

    pos_raw, pos_smooth = body(raw), body(smooth)
    for cut in (60, 120, 180):
        frames = [cut - 2, cut - 1, cut, cut + 1]
        acc_raw = np.linalg.norm(np.diff(pos_raw[frames], n=2, axis=0), axis=-1).max()
        acc_smooth = np.linalg.norm(np.diff(pos_smooth[frames], n=2, axis=0), axis=-1).max()
        assert acc_smooth < 0.3 * acc_raw, (cut, acc_smooth, acc_raw)
        step_across = np.linalg.norm(pos_smooth[cut] - pos_smooth[cut - 1], axis=-1).mean()
        steps_beside = np.linalg.norm(np.diff(pos_smooth[[cut - 2, cut - 1]], axis=0), axis=-1).mean()
        assert step_across > 0.3 * steps_beside  # still moving through the cut


def test_wider_smoothing_touches_more_frames(db):
    """blend_frames is how many frames on each side a cut's correction reaches."""
    raw = compose(db, [0, 100], blend_frames=0).motion.local_rot
    for width in (4, 10):
        smooth = compose(db, [0, 100], blend_frames=width).motion.local_rot
        changed = np.flatnonzero(np.abs(smooth - raw).max(axis=(1, 2, 3)) > 1e-9)
        assert changed.min() == 60 - width and changed.max() == 60 + width - 1, (width, changed)


def test_empty_path_is_refused(db):
    with pytest.raises(ValueError, match="empty path"):
        compose(db, [])


def _peak_joint_speed(motion, frames) -> float:
    """The fastest joint's speed (m/s, about the pelvis) between consecutive ``frames``."""
    pos = motion.positions()
    rel = pos - pos[:, :1]
    return float(np.linalg.norm(np.diff(rel[frames], axis=0), axis=-1).max() * motion.fps)


def test_a_clip_opening_on_its_calibration_pose_does_not_flash_it(db):
    """Every CMU salsa take opens on a T-pose a frame away from the dance. A unit that opens its clip
    starts on its second frame's pose, so a cut into it moves no faster than the two units do."""
    opening = int(np.flatnonzero(db.frame_start == 0)[0])
    other = int(np.flatnonzero((db.frame_start > 0) & (db.clip_index != db.clip_index[opening]))[0])
    alone = compose(db, [opening], blend_frames=0).motion
    assert np.array_equal(alone.local_rot[0], alone.local_rot[1])
    own = max(_peak_joint_speed(compose(db, [u], blend_frames=0).motion, np.arange(1, 60)) for u in (opening, other))
    cut = compose(db, [other, opening], blend_frames=10).motion
    assert _peak_joint_speed(cut, np.arange(45, 76)) < 1.5 * own
