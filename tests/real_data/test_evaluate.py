# SPDX-License-Identifier: GPL-3.0-or-later
"""The evaluation harness end to end on a tiny subset of Dance with Melody, so it cannot rot."""

import numpy as np

from tests.conftest import shared_data_set


def test_the_harness_runs_every_row_and_writes_the_report(tmp_path):
    shared_data_set("dance-with-melody")
    from tools.eval.evaluate import run
    from tools.eval.harness import ROWS

    results = run(tmp_path, seeds=1, tiny=True, record=tmp_path / "record.json")
    assert list(results) == [row.name for row in ROWS]
    for name, per_seed in results.items():
        r = per_seed[0]
        assert np.isfinite([r["FID_k"], r["FID_g"], r["KID_k"], r["KID_g"], r["Div_k"], r["BAS"], r["PFC"]]).all(), name
        assert 0.0 <= r["BAS"] <= 1.0 and 0.0 <= r["Style (in-sample judge)"] <= 1.0
        # The cross-fitted judges judge only windows of one fold's material: on 12-s excerpts a cut
        # dance may have none (NaN); a real dance has every window judged, by each judge that could be fit.
        assert 0.0 <= r["Style acc"] <= 1.0 or (np.isnan(r["Style acc"]) and r["Judged windows"] == 0), name
        if name.startswith("Real dances"):
            assert r["Judged windows"] >= 1.0  # twice where both folds have two styles or more
        assert 0.0 <= r["Pose recurrence"] <= 1.0 and r["Energy (m/s)"] > 0.0, name
    # The real dances are the same whatever the seed; anchors are hit.
    before, after = results["PC-Dance with 3 anchors"][0]["Anchor cm (before / after)"]
    assert after < 1e-6 < before
    report = (tmp_path / "eval.md").read_text()
    assert "| PC-Dance (full) |" in report and "Command: `python -m tools.eval.evaluate --tiny`" in report
    # Every figure carries its interval over the songs, and claims are judged by them.
    full = next(line for line in report.splitlines() if line.startswith("| PC-Dance (full) |"))
    assert full.count(" [") >= 8
    # Claims are judged on the paired difference: each claim row carries the difference's interval.
    claims = report.split("## The paper's claims")[1].split("\n## ")[0]
    judged = [line for line in claims.splitlines() if line.startswith("| ") and "holds here" not in line]
    assert judged and all(line.count(" [") >= 1 or "not measurable" in line for line in judged[1:])
    assert any("| holds" in line or "| no |" in line for line in judged)
    for figure in ("beats.png", "cost_terms.png", "cut_smoothing.png", "fid.png", "contact_sheet.png"):
        assert (tmp_path / figure).stat().st_size > 1000 and f"]({figure})" in report
    # Both independent trackers' BAS beside their chance, the judge's ceiling, the songs without dances.
    for name, per_seed in results.items():
        r = per_seed[0]
        for column in ("BAS madmom", "madmom shifted", "BAS librosa", "librosa shifted"):
            assert 0.0 <= r[column] <= 1.0, (name, column)
    assert "the column's ceiling" in report and "always the database's most common style" in report
    # The beat rule's BAS beside its chance wherever the three trackers agree on the song.
    for per_seed in results.values():
        r = per_seed[0]
        if np.isfinite(r["BAS rule"]):
            assert 0.0 <= r["BAS rule"] <= 1.0 and 0.0 <= r["rule shifted"] <= 1.0 and 0.0 <= r["Beat F"] <= 1.0
    assert "## Songs without dances" in report
    unseen = report.split("## Songs without dances")[1]
    assert unseen.count("\n| ") >= 3  # header, rule and at least one song
    # The held-out reference is the test songs' own real dances: the real row, which is that set, sits
    # at its floor there (near 0), while against the training dances it does not; every generated row is
    # measured against both. Planted defect it catches: the held-out FIDs computed on the training
    # dances again (the real row would then score as against the training reference).
    real = results["Real dances (BAS-tuned offsets)"][0]
    assert abs(real["FID_k held-out"]) < 1e-3 and abs(real["FID_g held-out"]) < 1e-3 < real["FID_k"]
    for name, per_seed in results.items():
        if not name.startswith("Real dances"):
            assert per_seed[0]["FID_k held-out"] > 1e-3 and np.isfinite(per_seed[0]["FID_g held-out"]), name
    # The untuned real row is the same dance as the tuned one, placed differently.
    real = results["Real dances (BAS-tuned offsets)"][0]
    untuned = results["Real dances (start position and clock only)"][0]
    assert real["BAS madmom"] != untuned["BAS madmom"] or real["FID_k"] != untuned["FID_k"]

    # What make figures keeps of the run: the same rows and estimates as the report, each claim's
    # verdict as the report gives it, and a figure that renders from it.
    from tools.figures.measurements import read_measurement
    from tools.figures.render import evaluation

    data = read_measurement(tmp_path / "record.json")
    assert list(data["rows"]) == list(results) and data["songs"] and data["seeds"] == 1
    fid = data["rows"]["PC-Dance (full)"]["FID_k"]
    assert fid[0] == results["PC-Dance (full)"][0]["FID_k"] and fid[1] < fid[2]
    for claim in data["claims"]:
        assert f"| {claim['claim']} |" in report and f"| {claim['verdict']} |" in report
    figure = evaluation({"figure": "eval-untrained", "command": "c", "date": "d", "data": data})
    assert "| PC-Dance (full) |" in figure and "| claim |" in figure
