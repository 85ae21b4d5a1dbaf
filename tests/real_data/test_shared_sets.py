# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks on the real data sets in ../shared/data (skipped where ../shared is not beside the repo)."""

import numpy as np

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.formats.database import load_database
from pcdance_addon.motion.skeleton import JOINT_INDEX, PARENTS, forward_kinematics
from pcdance_addon.rig.motion_files import load_clip
from tests.conftest import shared_data_set


def _round_trip_m(clip):
    pos = forward_kinematics(clip.local_rot, clip.root_pos_source, clip.clip_offsets, PARENTS)
    return np.linalg.norm(pos - clip.source_positions, axis=-1) * clip.unit_to_metres


def test_every_salsa_clip_round_trips_within_1e4():
    folder = shared_data_set("cmu-salsa")
    clips = sorted(folder.glob("*.bvh"))
    assert len(clips) == 28
    for path in clips:
        assert _round_trip_m(load_clip(path)).max() < 1e-4, path.name


def test_every_asf_clip_round_trips_off_the_head_exactly():
    folder = shared_data_set("cmu-dance")
    amcs = sorted(folder.glob("*/*.amc"))
    assert len(amcs) == 26
    for path in amcs:
        err = _round_trip_m(load_clip(path))
        assert np.delete(err, JOINT_INDEX["head"], axis=1).max() < 1e-6, path.name
        assert err.max() < 0.05, path.name  # the head, behind CMU's rotating 'upperneck'


def test_default_database_rebuilds_to_the_shipped_one():
    shared_data_set("cmu-salsa")
    from tools.build.build_default_db import build

    db, errors = build(progress=lambda msg: None)
    shipped = load_database(DEFAULT_DATABASE)
    assert db.n_units == shipped.n_units
    assert db.sources == shipped.sources
    assert np.abs(db.rot6d - shipped.rot6d).max() < 1e-6
    assert np.abs(db.positions - shipped.positions).max() < 1e-5


def test_dance_with_melody_layout_and_fit():
    shared_data_set("dance-with-melody")
    from tools.checks.check_dance_with_melody import check_all

    checks = check_all()
    assert len(checks) == 44 and sum(c.frames for c in checks) == 70817
    # 10 and 19 are heels in every dance (the ankle sits nearer them than the toes).
    assert all(c.ankle_on_foot > 0.55 for c in checks)
    # The fit stays close to the markers: about 2 cm on average, no dance above 3 cm.
    assert all(c.fit_mean_cm < 3.0 for c in checks)
    # Most dancers turn right on balance, as ballroom repertoire does: the handedness reading holds.
    assert sum(c.net_turns > 0 for c in checks) > 0.7 * len(checks)
