# SPDX-License-Identifier: GPL-3.0-or-later
"""tools.checks.check_variety: its settings reach the dance it measures, its limits, its bad inputs."""

from dataclasses import replace

import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--seeds", "0"], "--seeds 0: give a number of seeds, 1 or more"),
        (["--window", "-1"], "--window -1: give"),
        (["--alpha", "-2"], "--alpha -2.0: give a finite weight of 0 or more"),
        (["--energy", "nan"], "--energy nan: give a finite weight of 0 or more"),
    ],
)
def test_bad_counts_are_refused_with_a_message(capsys, args, message):
    from tools.checks.check_variety import main

    with pytest.raises(SystemExit) as stop:
        main(["--songs", str(SONG), *args])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_the_limits_are_the_issues():
    from tools.checks.check_variety import passes

    good = {"pose_recurrence": 0.25, "energy_ratio": 0.75, "largest_source": 0.2, "distinct": 0.5}
    assert all(passes(good, name) for name in good)
    assert not passes(good | {"pose_recurrence": 0.26}, "pose_recurrence")
    assert not passes(good | {"largest_source": 0.21}, "largest_source")
    beat = {"judged": True, "bas_medoid": 0.30, "bas_medoid_shifted": 0.15}
    assert passes(beat, "beat") and not passes(beat | {"bas_medoid_shifted": 0.16}, "beat")
    assert not passes(beat | {"judged": False}, "beat")  # an ambiguous song is not judged, so never passes


def test_the_repetition_window_reaches_the_dance_measured(default_db):
    """A window of 1 unit and no song-wide count lets the search repeat at will; the default does not
    (the fixture clip)."""
    from pcdance_addon.synthesis.settings import SynthesisSettings
    from tools.checks.check_variety import measure

    db = default_db
    settings = SynthesisSettings()
    shipped, reference = measure(SONG, settings, db, None, None)
    free = replace(settings.search, window=1, song_repeat=0.0, mirror_repeat=0.0)
    loose, _ = measure(SONG, replace(settings, search=free), db, None, reference)
    assert (
        shipped["distinct_units"] != loose["distinct_units"] or shipped["pose_recurrence"] != loose["pose_recurrence"]
    )
    rule = reference["beats"]  # essentia is installed by make check-musicality, not make test
    assert rule["tracker"] in ("librosa", "essentia", "madmom") or rule["reason"] == "essentia missing"
