# SPDX-License-Identifier: GPL-3.0-or-later
"""tools.eval.variety_metrics and the checks' medoid beat rule, on motions and beats whose answer is known."""

import numpy as np
import pytest

from pcdance_addon.motion.canonical import CanonicalMotion
from tools.eval import variety_metrics as vm
from tools.eval.reference_beats import medoid_beats

FPS = 30.0


def rest_positions(frames: int) -> np.ndarray:
    """The canonical T-pose, ``frames`` times."""
    motion = CanonicalMotion(np.tile(np.eye(3), (frames, 22, 1, 1)), np.zeros((frames, 3)), FPS, {})
    return motion.positions()


def waving(frames: int, period_s: float | None) -> np.ndarray:
    """The T-pose with every joint but the pelvis moved up and down: periodic with ``period_s``, or
    rising for ever (2 cm/s: 16 cm in the 8 s the recurrence looks back, far past its 3 cm)."""
    positions = rest_positions(frames).copy()
    t = np.arange(frames) / FPS
    lift = 0.3 * np.sin(2 * np.pi * t / period_s) if period_s else 0.02 * t
    positions[:, 1:, 1] += lift[:, None]
    return positions


def test_phrase_and_unit_counts():
    path = [1, 2, 3, 1, 2, 3, 4]
    assert vm.distinct_share(path) == pytest.approx(4 / 7)
    # (1,2,3) twice among the 5 phrases (1,2,3) (2,3,1) (3,1,2) (1,2,3) (2,3,4)
    assert vm.phrase_recurrence(path) == pytest.approx(2 / 5)
    assert vm.phrase_recurrence([1, 2, 3, 4, 5]) == 0.0


def test_a_motion_that_loops_recurs_and_one_that_never_comes_back_does_not():
    assert vm.pose_recurrence(waving(30 * 30, period_s=4.0), FPS) > 0.9
    assert vm.pose_recurrence(waving(30 * 30, period_s=None), FPS) == 0.0


def test_poses_are_compared_whatever_way_the_dancer_faces_or_wherever_it_stands():
    positions = waving(120, period_s=3.0)
    angle = 1.1
    turn = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    moved = positions @ turn.T + np.array([2.0, 0.0, -5.0])
    assert np.allclose(vm.forward_poses(moved), vm.forward_poses(positions), atol=1e-9)


def test_energy_counts_the_body_moving_not_the_body_travelling():
    still = rest_positions(60)
    assert vm.joint_speed(still, FPS) == 0.0
    travelling = still + np.linspace(0, 3, 60)[:, None, None] * np.array([1.0, 0.0, 0.0])
    assert vm.joint_speed(travelling, FPS) == pytest.approx(0.0, abs=1e-9)
    assert vm.joint_speed(waving(60, 1.0), FPS) > vm.joint_speed(waving(60, 4.0), FPS) > 0


def test_a_clip_and_its_mirror_image_are_one_source():
    sources = [{"name": "salsa"}, {"name": "salsa (mirrored)"}, {"name": "macarena"}]
    shares = vm.source_shares([0, 1, 1, 2], np.array([0, 1, 2]), sources)
    assert shares == {"salsa": 0.75, "macarena": 0.25}


def test_structure_agreement_is_high_when_the_dance_repeats_where_the_music_does():
    rng = np.random.default_rng(0)
    sections = rng.normal(size=(3, 8))
    music = np.concatenate([sections[[0, 1, 0, 2, 0]].repeat(4, axis=0)]) + 0.05 * rng.normal(size=(20, 8))
    dance_same = music @ rng.normal(size=(8, 12))  # a different description of the same structure
    dance_other = rng.normal(size=(20, 12))
    assert vm.structure_agreement(music, dance_same) > 0.8
    assert abs(vm.structure_agreement(music, dance_other)) < 0.3


def test_the_medoid_is_the_tracker_that_agrees_most_and_an_ambiguous_song_is_not_judged():
    beats = np.arange(1.0, 60.0, 0.5)
    found = {"librosa": beats + 0.01, "essentia": beats[::2], "madmom": beats - 0.01}
    rule = medoid_beats(None, found)
    assert rule["tracker"] in ("librosa", "madmom") and rule["judged"]
    assert rule["f"]["librosa/madmom"] == pytest.approx(1.0)
    off = 0.25  # three trackers each on a beat of its own: no two agree
    scattered = {"librosa": beats, "essentia": beats + off / 2, "madmom": beats + off}
    rule = medoid_beats(None, scattered)
    assert not rule["judged"] and "agrees with neither" in rule["reason"]
    missing = medoid_beats(None, {"librosa": beats, "essentia": None, "madmom": beats})
    assert not missing["judged"] and missing["reason"] == "essentia missing"
