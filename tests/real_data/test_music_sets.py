# SPDX-License-Identifier: GPL-3.0-or-later
"""Music analysis on the real songs (skipped where ../shared is not beside the repo)."""

import numpy as np
import pytest

from pcdance_addon.music.analysis import analyze
from pcdance_addon.music.trackers import BEATNET
from tests.conftest import shared_data_set


@pytest.fixture(scope="module")
def xmoto():
    shared_data_set("cmu-salsa")  # skips without ../shared
    from tools.checks.check_music import xmoto_tracks

    tracks = xmoto_tracks()
    assert len(tracks) == 7
    return tracks


def test_xmoto_tracks_have_plausible_steady_beats(xmoto):
    for path in xmoto:
        a = analyze(path)
        assert a.tracker == BEATNET
        assert 70 <= a.tempo_bpm <= 200, path.name
        ibi = np.diff(a.beats)
        # Beats cover the track: no gap of more than two beats (the pulse is never dropped).
        assert a.beats[0] < 3.0 and a.beats[-1] > a.duration - 3.0, path.name
        assert ibi.max() < 2.5 * np.median(ibi), path.name
        # The DBN keeps a steady pulse: neighbouring intervals differ by more than 15 % at under 2 %
        # of the beats (speeditup is heard at 100 bpm and then at 200: one such change).
        jumps = np.abs(np.diff(ibi)) / ibi[1:] > 0.15
        assert jumps.mean() < 0.02, (path.name, jumps.mean())
        assert a.n_units == int(np.ceil(a.duration / 2.0))


def test_dance_with_melody_alignment_check_runs():
    shared_data_set("dance-with-melody")
    from tools.checks.check_dance_alignment import SCALES, check, load_dances

    dances = load_dances()[:4]
    result = check(dances)
    assert SCALES[0] <= result["scale"] <= SCALES[-1] and len(result["rows"]) == 4
    for d, r in zip(dances, result["rows"], strict=True):
        for key in ("R_speed", "R_fall", "R_fall_scaled", "R_fall_scaled_shuffled", "BAS_best", "BAS_at_start"):
            assert 0.0 <= r[key] <= 1.0, key
        assert abs(r["offset"]) <= 30.0 / d.tempo + 1e-9
        assert r["BAS_best"] >= r["BAS_at_start"] - 1e-12  # the scan includes offset 0


def test_phase_locking_is_one_on_the_beat_and_lost_with_a_wrong_clock():
    from tools.checks.check_dance_alignment import phase_locking

    music = np.arange(0.0, 60.0, 0.5)
    on_beat = music[music > 3.0][::2] - 2.0 + 0.1  # every other beat, 0.1 s late, start 2 s
    assert phase_locking(music, 2.0, on_beat) > 0.999
    # The same dance read with a clock 2 % off drifts through every phase of the beat.
    assert phase_locking(music, 2.0, on_beat / 1.02) < 0.3
    assert phase_locking(music, 2.0, on_beat / 1.02, scale=1.02) > 0.999
