# SPDX-License-Identifier: GPL-3.0-or-later
"""Music analysis on the real songs (skipped where ../shared is not beside the repo)."""

import numpy as np
import pytest

from pcdance_addon.beats import MADMOM
from pcdance_addon.music import analyze
from tests.conftest import shared_data_set


@pytest.fixture(scope="module")
def xmoto():
    shared_data_set("cmu-salsa")  # skips without ../shared
    from tools.check_music import xmoto_tracks

    tracks = xmoto_tracks()
    assert len(tracks) == 7
    return tracks


def test_xmoto_tracks_have_plausible_steady_beats(xmoto):
    for path in xmoto:
        a = analyze(path)
        assert a.tracker == MADMOM
        assert 70 <= a.tempo_bpm <= 200, path.name
        # The beat count is what the tempo says over the track's length (within 10 %).
        expected = a.tempo_bpm / 60 * a.duration
        assert abs(len(a.beats) - expected) < 0.1 * expected, path.name
        # The DBN tracker keeps a steady pulse: inter-beat intervals vary little.
        ibi = np.diff(a.beats)
        assert np.std(ibi) / np.mean(ibi) < 0.15, path.name
        assert a.n_units == int(np.ceil(a.duration / 2.0))


def test_dance_with_melody_alignment_check_runs():
    shared_data_set("dance-with-melody")
    from tools.check_dance_alignment import check_all

    checks = check_all(limit=4)
    assert len(checks) == 4
    for c in checks:
        assert 0.0 <= c.bas_real <= 1.0 and 0.0 <= c.bas_shuffled <= 1.0
        assert 0.0 <= c.locking <= 1.0
        assert abs(c.best_offset) <= 30.0 / c.tempo + 1e-9
        assert c.bas_best >= c.bas_real - 1e-12  # the scan includes offset 0
