# SPDX-License-Identifier: GPL-3.0-or-later
"""make check-beats' summary (tools/checks/check_beat_tracker.py) on made-up rows: what its figure and its
report count; the run itself needs ../shared and madmom."""

from tools.checks.check_beat_tracker import GOOD_F, report, summary


def _row(group, song, f, bpm_beatnet, bpm_madmom):
    return {
        "group": group,
        "song": song,
        "seconds": 60.0,
        "f": f,
        "f_at_its_tempo": f,
        "bpm_beatnet": bpm_beatnet,
        "bpm_madmom": bpm_madmom,
        "ratio": bpm_beatnet / bpm_madmom,
    }


ROWS = [
    _row("GPL", "steady", 0.99, 120.0, 121.0),
    _row("GPL", "doubled", 0.64, 200.0, 100.0),  # an octave apart
    _row("GPL", "offbeat", 0.0, 125.0, 125.0),  # the same octave, the other phase
    _row("DwM test", "waltz", GOOD_F, 88.0, 87.0),  # exactly at the bar: reaches it
]
CLICKS = [{"click track": "60 bpm", "f": 1.0}, {"click track": "120 bpm", "f": 0.98}]


def test_the_summary_counts_each_group_and_names_the_songs_short_of_the_bar():
    groups = {g["group"]: g for g in summary(ROWS, CLICKS)["groups"]}
    gpl, test = groups["GPL"], groups["DwM test"]
    assert (gpl["songs"], gpl["good"], gpl["octave_apart"]) == (3, 1, 1)
    assert [(s["song"], s["octave_apart"]) for s in gpl["short"]] == [("doubled", True), ("offbeat", False)]
    assert (test["good"], test["short"]) == (1, [])
    assert summary(ROWS, CLICKS)["clicks_f"] == [0.98, 1.0]


def test_the_report_prints_the_summary_it_records():
    text = report(ROWS, CLICKS)
    assert "| GPL | 3 | 0.543 | 1 | 1 | 0.543 |" in text and "| DwM test | 1 | 0.850 | 1 | 0 | 0.850 |" in text
