# SPDX-License-Identifier: GPL-3.0-or-later
"""Unison sections: inside a range every dancer dances the first dancer's dance from its own place;
outside it each dances its own, with no jump where the unison begins or ends."""

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.motion.rotation import yaw_matrix, yaw_of
from pcdance_addon.synthesis.anchors import Anchor
from pcdance_addon.synthesis.crowd.dances import MIN_DISTANCE_CM, generate_crowd, mean_joint_distance_cm
from pcdance_addon.synthesis.crowd.unison import BLEND_SECONDS, dance_in_unison, unison_mask, unison_ranges
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
RANGE = (4.0, 8.0)


@pytest.fixture(scope="module")
def crowd():
    return generate_crowd(SONG, 3, unison=[RANGE])


def floor_aligned(pos, frame):
    """Positions moved so that the root stands at the floor's origin at ``frame``."""
    return pos - pos[frame, 0] * np.array([1.0, 0.0, 1.0])


def test_inside_the_range_every_dancer_dances_the_first_dancers_dance_from_its_own_place(crowd):
    fps = crowd.dances[0].result.motion.fps
    f0, f1 = int(RANGE[0] * fps), int(RANGE[1] * fps)
    leader = crowd.dances[0].result.motion
    for dance in crowd.dances[1:]:
        motion = dance.result.motion
        assert np.allclose(motion.local_rot[f0:f1], leader.local_rot[f0:f1])
        # The same moves, moved over the floor: the root's path differs by one constant offset.
        step = motion.root_pos[f0:f1] - leader.root_pos[f0:f1]
        assert np.allclose(step, step[0]) and np.allclose(step[:, 1], 0.0)
        assert motion.source["unison"] == [list(RANGE)]
    assert crowd.unison == [RANGE]


def test_outside_the_range_the_dances_differ_and_nothing_jumps_at_its_edges(crowd):
    positions = [d.result.motion.positions() for d in crowd.dances]
    fps = crowd.dances[0].result.motion.fps
    outside = ~unison_mask(crowd.unison, len(positions[0]), fps, blends=True)
    distances = [mean_joint_distance_cm(positions[i], positions[j], outside) for i in range(3) for j in range(i)]
    assert min(distances) > MIN_DISTANCE_CM and crowd.closest_cm == pytest.approx(min(distances))
    # Inside the range the dances are the same dance (0 cm apart once each stands at the origin).
    f0 = int(RANGE[0] * fps)
    a, b = floor_aligned(positions[0], f0), floor_aligned(positions[1], f0)
    assert np.abs(a[f0 : int(RANGE[1] * fps)] - b[f0 : int(RANGE[1] * fps)]).max() < 1e-6
    # No frame-to-frame jump at the edges bigger than the dancer's own largest step elsewhere.
    for pos in positions[1:]:
        step = np.linalg.norm(np.diff(pos, axis=0), axis=-1).max(axis=1)
        edges = np.zeros(len(step), dtype=bool)
        for t in RANGE:
            f = int(t * fps)
            edges[max(f - 20, 0) : f + 20] = True
        assert step[edges].max() <= 1.5 * max(step[~edges].max(), 0.01)


def two_motions(n=120, fps=30.0):
    rng = np.random.default_rng(0)
    from scipy.spatial.transform import Rotation

    def motion(seed_turn):
        local = Rotation.from_rotvec(0.3 * rng.standard_normal((n, 22, 3))).as_matrix()
        local[:, 0] = yaw_matrix(np.full(n, seed_turn))
        root = np.cumsum(np.tile([0.01, 0.0, 0.02], (n, 1)), axis=0) + [0.0, 0.9, 0.0]
        return CanonicalMotion(local, root, fps)

    return motion(0.0), motion(1.2)


def test_after_the_range_the_dancer_goes_on_from_where_and_how_the_unison_left_it():
    dancer, leader = two_motions()
    out = dance_in_unison(dancer, leader, [(1.0, 2.0)])
    f1 = 60
    # At the range's end the dancer faces the leader's way and its own dance is turned to follow.
    assert yaw_of(out.local_rot[f1, 0]) == pytest.approx(yaw_of(leader.local_rot[f1, 0]), abs=1e-9)
    blend = int(BLEND_SECONDS * 30)
    after = f1 + blend
    assert np.allclose(out.local_rot[after:, 1:], dancer.local_rot[after:, 1:])
    # Its own steps after the range, turned by the same angle: the same lengths over the floor.
    own = np.linalg.norm(np.diff(dancer.root_pos[after:, [0, 2]], axis=0), axis=1)
    got = np.linalg.norm(np.diff(out.root_pos[after:, [0, 2]], axis=0), axis=1)
    assert np.allclose(own, got)
    # Before the crossfade in, the dancer's own dance is untouched.
    assert np.array_equal(out.local_rot[: 30 - blend], dancer.local_rot[: 30 - blend])


@pytest.mark.parametrize(
    "ranges, words",
    [
        ([(5.0, 5.0)], "ends before it starts"),
        ([(6.0, 2.0)], "ends before it starts"),
        ([(-1.0, 2.0)], "starts before the song"),
        ([(20.0, 25.0)], "starts after the song ends"),
        ([(float("nan"), 2.0)], "must be numbers"),
    ],
)
def test_a_range_that_cannot_be_danced_is_named(ranges, words):
    with pytest.raises(SettingError) as err:
        unison_ranges(ranges, 12.0)
    assert "unison" in str(err.value) and words in str(err.value)


def test_the_mask_covers_the_ranges_and_with_blends_the_crossfades_around_them():
    mask = unison_mask([(1.0, 2.0)], 120, 30.0)
    assert mask.sum() == 30 and mask[30] and not mask[29] and not mask[60]
    wide = unison_mask([(1.0, 2.0)], 120, 30.0, blends=True)
    blend = int(BLEND_SECONDS * 30)
    assert wide.sum() == 30 + 2 * blend and wide[30 - blend] and not wide[30 - blend - 1]


def test_ranges_that_leave_no_dance_of_its_own_are_refused():
    with pytest.raises(SettingError) as err:
        generate_crowd(SONG, 2, unison=[(0.0, 6.0), (6.2, 12.0)])
    assert "cover the whole song" in str(err.value)


def test_ranges_are_merged_and_one_past_the_song_is_cut_with_a_warning():
    ranges, warnings = unison_ranges([(6.0, 9.0), (1.0, 2.0), (8.0, 15.0), (2.0, 3.0)], 12.0)
    assert ranges == [(1.0, 3.0), (6.0, 12.0)]
    assert len(warnings) == 1 and "cut to 12.0 s" in warnings[0]


@pytest.mark.parametrize("time", [5.0, 3.6, 8.4])
def test_a_followers_own_anchor_inside_a_unison_range_or_its_crossfades_is_refused(time):
    pose = np.tile(np.eye(3), (22, 1, 1))
    mine = Anchor(time, pose, "at frame 151")
    with pytest.raises(SettingError) as err:
        generate_crowd(SONG, 2, anchors=[[], [mine]], unison=[RANGE])
    assert "dancer 2's anchor at frame 151" in str(err.value) and "4 to 8 s" in str(err.value)


def test_shared_anchors_are_held_by_every_dancer_through_a_unison_range():
    """The anchor inside the range is the first dancer's, so every dancer holds it; the one in the
    blend after the range is pulled onto again once the blend is made."""
    from pcdance_addon.synthesis.anchors import anchor_error_cm
    from pcdance_addon.synthesis.generate import generate

    best, _ = generate(SONG)
    shared = [Anchor(t, best.result.motion.local_rot[int(t * 30) + 45].copy(), f"at {t} s") for t in (6.0, 8.3)]
    crowd = generate_crowd(SONG, 3, anchors=shared, unison=[RANGE])
    for dance in crowd.dances:
        motion = dance.result.motion
        for anchor in shared:
            assert anchor_error_cm(motion, int(round(anchor.time * motion.fps)), anchor) < 0.05
