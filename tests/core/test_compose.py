# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.formats.database import load_database
from pcdance_addon.motion.rotation import yaw_of
from pcdance_addon.motion.skeleton import forward_kinematics
from pcdance_addon.synthesis.compose import compose, unit_rotations


@pytest.fixture(scope="module")
def db():
    return load_database(DEFAULT_DATABASE)


def _natural_run(db, length=3):
    for start in range(db.n_units - length):
        units = list(range(start, start + length))
        if len(set(db.clip_index[units])) == 1:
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


def test_both_sides_of_a_cut_meet_at_the_slerp_midpoint_of_their_poses(db):
    """The frames either side of a cut are turned onto the midpoint of their two poses (scipy's
    Slerp at one half, joint by joint)."""
    from scipy.spatial.transform import Rotation, Slerp

    raw = compose(db, [0, 100], blend_frames=0).motion.local_rot
    smooth = compose(db, [0, 100], blend_frames=4).motion.local_rot
    for j in range(raw.shape[1]):
        ends = Rotation.from_matrix(raw[[59, 60], j])
        mid = Slerp([0.0, 1.0], ends)([0.5]).as_matrix()[0]
        assert np.abs(smooth[59, j] - mid).max() < 1e-9 and np.abs(smooth[60, j] - mid).max() < 1e-9


def test_empty_path_is_refused(db):
    with pytest.raises(ValueError, match="empty path"):
        compose(db, [])
