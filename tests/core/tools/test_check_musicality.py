# SPDX-License-Identifier: GPL-3.0-or-later
"""check_musicality's summary over seeds: paired differences are taken seed by seed, and the pass
counts follow the rule (BAS 0.30 and twice the shifted score)."""

import numpy as np
import pytest

from tools.checks.check_musicality import on_the_beat, seed_summary


def row(seed, beat_sync, bas, shifted, skating, jerk, essentia=None):
    return {
        "song": "song",
        "seed": seed,
        "beat_sync": beat_sync,
        "bas": bas,
        "bas_shifted": shifted,
        "skating_cm_s": skating,
        "jerk_at_cuts": jerk,
        "bas_essentia": essentia,
        "bas_essentia_shifted": 0.1 if essentia is not None else None,
    }


def test_differences_pair_each_seed_with_its_own_beat_sync_off_dance():
    rows = [
        row(1, False, 0.2, 0.2, 6.0, 300),
        row(0, True, 0.40, 0.10, 5.0, 200, essentia=0.35),
        row(1, True, 0.31, 0.20, 7.0, 500, essentia=0.15),
        row(0, False, 0.2, 0.2, 4.0, 400),
    ]
    s = seed_summary(rows)
    assert s["seeds"] == 2
    # seed 0: 5.0 - 4.0 = +1; seed 1: 7.0 - 6.0 = +1. Paired wrongly (sorted by value) it would differ.
    assert s["skating_diff"] == pytest.approx((1.0, 1.0, 1.0))
    assert s["jerk_diff"] == pytest.approx((0.0, -200.0, 200.0))
    assert s["bas"] == pytest.approx(0.355) and s["bas_range"] == pytest.approx((0.31, 0.40))
    # seed 0 passes (0.40 >= 0.30 and >= 0.20); seed 1 does not (0.31 < 2 x 0.20).
    assert s["passed"] == 1
    assert s["passed_essentia"] == 1


def test_a_negative_seed_count_is_refused_with_a_message(capsys):
    from tools.checks.check_musicality import main

    with pytest.raises(SystemExit) as stop:
        main(["--seeds", "-1"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "--seeds -1: give a number of seeds, 1 or more" in err and "Traceback" not in err


def test_the_rules_ceiling_names_the_songs_where_no_dance_on_the_addons_beats_can_pass(capsys):
    """A dance exactly on the add-on's beats passes where they agree with librosa's; on a song whose
    librosa beats are twice as fast (every other one matched) and late, the ceiling is below 0.30."""
    from tools.checks.check_musicality import bas, print_ceiling

    own = np.arange(0.5, 12.0, 0.64)  # 94 bpm, the add-on's tracker on the fixture clip
    double_late = np.sort(np.concatenate([own, own + 0.32])) + 0.06  # twice as fast, 60 ms later
    agreeing = own + 0.01
    rows = []
    for name, music in (("agreeing", agreeing), ("double and late", double_late)):
        half = 0.5 * float(np.median(np.diff(music)))
        on = row(0, True, 0.5, 0.1, 5.0, 200) | {"ceiling": bas(music, own), "ceiling_shifted": bas(music + half, own)}
        rows.append(on | {"song": name})
        assert seed_summary([on, row(0, False, 0.2, 0.2, 5.0, 200)])["ceiling_passes"] is (name == "agreeing")
    assert rows[1]["ceiling"] < 0.30 < rows[0]["ceiling"]
    print_ceiling([r["song"] for r in rows if not on_the_beat(r, "ceiling")], len(rows))
    out = capsys.readouterr().out
    assert "would pass on 1 of 2 songs (not on double and late: out of reach there for a dance on those beats)" in out


def test_a_preset_changes_the_dance_the_check_measures():
    """--preset: the check dances the song with the preset's weights (the fixture clip, beat sync on)."""
    from tests.conftest import FIXTURES
    from tools.checks.check_musicality import measure

    song = FIXTURES / "xmoto_madeirastew_trim.ogg"
    plain, tuned = measure(song, True), measure(song, True, preset="on-the-beat")
    assert (plain["bas"], plain["skating_cm_s"]) != (tuned["bas"], tuned["skating_cm_s"])
    assert plain["ceiling"] == tuned["ceiling"]  # the song's beats do not depend on the weights


def test_the_beat_rule_judges_against_the_medoid_and_skips_ambiguous_songs(capsys):
    from tools.checks.check_musicality import judged_pass, print_rule

    passing = {"song": "a", "judged": True, "bas_medoid": 0.40, "bas_medoid_shifted": 0.15, "rule_reason": ""}
    failing = {"song": "b", "judged": True, "bas_medoid": 0.40, "bas_medoid_shifted": 0.25, "rule_reason": ""}
    ambiguous = {"song": "c", "judged": False, "bas_medoid": 0.90, "bas_medoid_shifted": 0.1, "rule_reason": "why"}
    assert (judged_pass(passing), judged_pass(failing), judged_pass(ambiguous)) == (True, False, None)
    print_rule([passing, failing, ambiguous])
    out = capsys.readouterr().out
    assert "1 of 2 judged songs pass; not judged: c (why)" in out
