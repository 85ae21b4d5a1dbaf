# SPDX-License-Identifier: GPL-3.0-or-later
"""A crowd from one analysis: different dances, each on the beat, in a formation where none collide."""

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.synthesis.anchors import Anchor
from pcdance_addon.synthesis.crowd.dances import (
    CLEARANCE_M,
    MIN_DISTANCE_CM,
    SEED_TRIES,
    closest_approach,
    formation,
    generate_crowd,
    mean_joint_distance_cm,
    root_track,
)
from pcdance_addon.synthesis.settings import SynthesisSettings
from tests.conftest import FIXTURES
from tools.checks.check_musicality import measure_dance

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


@pytest.fixture(scope="module")
def crowd():
    return generate_crowd(SONG, 5)


def test_five_dancers_differ_pairwise_by_more_than_the_stated_distance(crowd):
    positions = [d.result.motion.positions() for d in crowd.dances]
    distances = [mean_joint_distance_cm(positions[i], positions[j]) for i in range(5) for j in range(i)]
    assert min(distances) > MIN_DISTANCE_CM and crowd.closest_cm == pytest.approx(min(distances))
    assert len(set(crowd.seeds)) == 5 and crowd.seeds[0] == 0 and not crowd.warnings
    # Every dancer took at least its own seed's search; one that took only that keeps its own seed.
    assert len(crowd.tries) == 5 and all(1 <= t <= SEED_TRIES for t in crowd.tries)
    assert all(crowd.seeds[k] == k for k in range(5) if crowd.tries[k] == 1)
    costs = crowd.percent_above_best
    assert len(costs) == 5 and costs[0] == 0.0 and max(costs) > 0.0
    # Dancer 1 with seed 0 is the best dance, the one Generate makes.
    from pcdance_addon.synthesis.generate import generate

    best, _ = generate(SONG)
    assert np.array_equal(best.result.path, crowd.dances[0].result.path)


def test_every_dancer_follows_the_beat_by_the_independent_check(crowd):
    """check_musicality's beats (librosa), motion beats and BAS. A dance that ignores the beat scores
    the same against the song's beats and against them shifted by half a beat: every dancer scores at
    least the beat rule's twice its shifted score. (librosa's beats are the rule's own here: of the
    three trackers the rule takes the medoid of, librosa's agree best with the other two on this clip,
    madmom's at F 0.99.) Measured 2026-12-21: 2.1 to 6.8 times, BAS 0.25 to 0.39; four of the five
    also meet the rule's 0.30 floor, which this 12-s clip makes hard (see the README)."""
    rows = [measure_dance(SONG, d) for d in crowd.dances]
    ratios = [r["bas"] / r["bas_shifted"] for r in rows]
    assert min(ratios) >= 2.0, ratios
    assert sum(r["bas"] >= 0.30 for r in rows) >= 3, [r["bas"] for r in rows]


def test_no_variation_gives_the_same_dance_and_says_so():
    same = generate_crowd(SONG, 2, settings=SynthesisSettings(variation=0.0))
    assert same.closest_cm < 1.0 and "raise Variation" in same.warnings[0]


def test_a_crowd_dances_on_the_beat_grid_it_is_given():
    """Every dancer of a crowd hears the moved beats (planted defect this catches: the crowd's own
    song setup reading the tracker's beats while a single dance reads the grid's)."""
    from pcdance_addon.music.analysis import analyze_cached
    from pcdance_addon.music.beat_grid import regrid

    tracked = analyze_cached(str(SONG))
    half = generate_crowd(SONG, 2, settings=SynthesisSettings(beat_grid="half-other"))
    expected = regrid(tracked.beats, "half-other", tracked.duration)
    assert all(np.array_equal(d.analysis.beats, expected) for d in half.dances)
    assert all(d.analysis.beat_grid == "half-other" for d in half.dances)


def test_anchors_are_per_dancer_or_shared_and_counted():
    with pytest.raises(SettingError, match="2 anchor lists for 3 dancers"):
        generate_crowd(SONG, 3, anchors=[[], []])
    with pytest.raises(SettingError, match="at least one dancer"):
        generate_crowd(SONG, 0)


@pytest.mark.parametrize("shape", ["grid", "arc"])
def test_the_formation_keeps_every_two_roots_apart(crowd, shape):
    tracks = [root_track(d) for d in crowd.dances]
    slots = formation(tracks, shape)
    assert closest_approach(tracks, slots) >= CLEARANCE_M
    # The check itself catches dancers put on top of each other.
    assert closest_approach(tracks, np.zeros_like(slots)) < CLEARANCE_M
    with pytest.raises(SettingError, match="'circle'"):
        formation(tracks, "circle")


def test_a_dancer_avoids_the_units_the_earlier_dancers_play_scaled_by_variation():
    """The avoidance is what keeps a crowd's dancers apart with few searches: with Variation on, a
    dance told to avoid the best dance's path shares few of its units with it; with Variation 0 it
    is the best dance again (Variation 0 means no variation at all)."""
    from pcdance_addon.synthesis.generate import dance_for, prepare

    setup = prepare(SONG)
    best = dance_for(setup, SONG, SynthesisSettings()).result
    n = len(best.path)
    other = dance_for(setup, SONG, SynthesisSettings(seed=0, variation=0.25), avoid=[best.path]).result
    shared = np.mean(other.path[:n] == best.path[: len(other.path)][:n])
    assert shared < 0.5, shared
    assert other.variation["percent_above_best"] > 0
    same = dance_for(setup, SONG, SynthesisSettings(seed=0, variation=0.0), avoid=[best.path]).result
    assert np.array_equal(same.path, best.path)


def test_the_avoided_units_pay_the_penalty_and_units_outside_the_song_s_nodes_are_skipped():
    """An earlier dancer (with anchors of its own, say) may play units this dancer's search does not
    hold; those are skipped, and each (song unit, unit) pays once per dancer that played it."""
    from pcdance_addon.synthesis.variation import avoided

    nodes = np.array([2, 5, 7])  # database units 2, 5 and 7 of 9 are this song's nodes
    searched = np.zeros((3, 3))
    out = avoided(searched, 1.5, nodes, 9, [np.array([5, 8, 2, 7]), np.array([5, 0, 7])])
    assert out.tolist() == [[0.0, 3.0, 0.0], [0.0, 0.0, 0.0], [1.5, 0.0, 1.5]]
    assert searched.sum() == 0.0  # the search's costs are not changed in place


def test_the_best_dance_is_searched_once_for_a_crowd_and_costs_the_same():
    """A varied dance is measured against the best path's cost; a crowd keeps that cost in its shared
    setup, so it is searched once, and it is the cost a dance on its own is measured against."""
    from pcdance_addon.synthesis.generate import dance_for, generate, prepare

    setup = prepare(SONG)
    crowd = [dance_for(setup, SONG, SynthesisSettings(seed=seed)) for seed in (1, 2, 3)]
    assert len(setup.best_costs) == 1
    alone, _ = generate(SONG, settings=SynthesisSettings(seed=2))
    assert crowd[1].result.variation["best_cost"] == alone.result.variation["best_cost"]
    assert crowd[1].result.variation["percent_above_best"] == alone.result.variation["percent_above_best"]
    # Other costs (an anchor changes them) are another key: searched again, not taken from the first.
    pose = crowd[0].result.motion.local_rot[90]
    anchored = dance_for(setup, SONG, SynthesisSettings(seed=1), [Anchor(3.0, pose, "at 3 s")])
    assert len(setup.best_costs) == 2
    assert anchored.result.variation["best_cost"] != crowd[0].result.variation["best_cost"]
