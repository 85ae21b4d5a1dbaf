# SPDX-License-Identifier: GPL-3.0-or-later
"""tools.farm on a real Dask LocalCluster: 2 worker processes, 4 rows, one broken; a rerun does nothing new."""

import io
import shutil

import pytest

from tests.conftest import FIXTURES
from tools import farm

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _manifest(folder):
    shutil.copy(SONG, folder / "song.ogg")
    (folder / "out").mkdir()
    text = "song,scene,seed,outputs\n"
    text += "song.ogg,,0,out/best.bvh\n"
    text += "song.ogg,,3,out/seed3.bvh;out/seed3.blend\n"
    text += "missing.ogg,,0,out/never.bvh\n"
    text += "song.ogg,,7,out/seed7.bvh\n"
    path = folder / "manifest.csv"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_a_farm_makes_the_good_rows_reports_the_broken_one_and_resumes(tmp_path):
    rows = farm.read_manifest(_manifest(tmp_path))
    logs = tmp_path / "logs"
    printed = io.StringIO()
    results = farm.run_farm(rows, logs, workers=2, out=printed)
    status = {r["line"]: r["status"] for r in results}
    assert status == {2: "done", 3: "done", 4: "failed", 5: "done"}, results
    broken = results[2]
    assert "missing.ogg: file not found" in broken["error"] and (logs / "line-4.log").exists()
    made = ["best.bvh", "seed3.bvh", "seed3.blend", "seed7.bvh"]
    assert sorted(p.name for p in (tmp_path / "out").glob("*.b*") if not p.name.startswith(".")) == sorted(made)
    assert (tmp_path / "out" / "best.bvh").read_bytes() != (tmp_path / "out" / "seed7.bvh").read_bytes()
    assert "0 left" in printed.getvalue()
    times = {name: (tmp_path / "out" / name).stat().st_mtime_ns for name in made}
    again = farm.run_farm(rows, logs, workers=2, out=io.StringIO())
    assert [r["status"] for r in again] == ["skipped", "skipped", "failed", "skipped"]
    assert {name: (tmp_path / "out" / name).stat().st_mtime_ns for name in made} == times  # nothing rewritten
    # Rows are keyed by what makes them: a song touched but unchanged is skipped; a changed song, or
    # a changed seed, is made again. (Planted defect each catches: the old modification-time rule
    # made the touched row again; a key without the seed skipped the row whose seed changed.)
    (tmp_path / "song.ogg").touch()
    assert farm.run_farm(rows[:1], logs, workers=1, out=io.StringIO())[0]["status"] == "skipped"
    reseeded = [dict(rows[3], seed=8)]
    assert farm.run_farm(reseeded, logs, workers=1, out=io.StringIO())[0]["status"] == "done"
    assert (tmp_path / "out" / "seed7.bvh").read_bytes() != (tmp_path / "out" / "best.bvh").read_bytes()
    with open(tmp_path / "song.ogg", "ab") as handle:
        handle.write(b"\0")  # other bytes (Ogg readers skip trailing junk)
    assert farm.run_farm(rows[:1], logs, workers=1, out=io.StringIO())[0]["status"] == "done"


@pytest.mark.parametrize(
    "text, message",
    [
        ("song,seed,outputs\nsong.ogg,0,a.bvh\n", "lacks the column(s) scene"),
        ("song,scene,seed,outputs\n,,0,a.bvh\n", "line 2: 'song' is empty"),
        ("song,scene,seed,outputs\nsong.ogg,,0,\n", "'outputs' is empty"),
        ("song,scene,seed,outputs\nsong.ogg,,0,a.fbx\n", "output a.fbx is not one of"),
        ("song,scene,seed,outputs\nsong.ogg,,-2,a.bvh\n", "'seed' '-2' is not a whole number"),
        ("song,scene,seed,outputs,crowd\nsong.ogg,,0,a.bvh,1\n", "'crowd' '1' is not a number of dancers"),
        ("song,scene,seed,outputs,crowd,unison\nsong.ogg,,0,a.bvh,,4-8\n", "'unison' needs a crowd"),
        ("song,scene,seed,outputs,crowd,unison\nsong.ogg,,0,a.bvh,3,4-x\n", "'4-x' is not START-END"),
        ("song,scene,seed,outputs,crowd,unison\nsong.ogg,,0,a.bvh,3,8-4\n", "ends before it starts"),
        ("song,scene,seed,outputs,style\nsong.ogg,,0,a.bvh,foxtrot\n", "'style' 'foxtrot' is not one of music"),
        ("song,scene,seed,outputs,beat_grid\nsong.ogg,,0,a.bvh,triple\n", "'beat_grid' 'triple' is not one of as-"),
    ],
)
def test_a_bad_manifest_is_named_with_its_line(tmp_path, text, message, capsys):
    path = tmp_path / "m.csv"
    path.write_text(text)
    assert farm.main([str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err and "Traceback" not in err
    assert farm.main([str(tmp_path / "none.csv")]) == 2


@pytest.mark.slow
def test_a_crowd_row_makes_a_file_per_dancer_in_unison_and_resumes(tmp_path):
    """The optional columns: a crowd of 2 with a unison range, run on a real LocalCluster. Its BVH is
    one file per dancer; a rerun skips the row because those files, not the one named, are checked."""
    shutil.copy(SONG, tmp_path / "song.ogg")
    path = tmp_path / "manifest.csv"
    path.write_text("song,scene,seed,outputs,crowd,unison\nsong.ogg,,0,out/pair.bvh,2,4-8\n")
    rows = farm.read_manifest(path)
    assert rows[0]["crowd"] == 2 and rows[0]["unison"] == ["4-8"]
    command = farm.batch_command(rows[0])
    assert command[command.index("--crowd") + 1] == "2" and command[command.index("--unison") + 1] == "4-8"
    assert [p.rsplit("/", 1)[-1] for p in farm.output_files(rows[0])] == ["pair_1.bvh", "pair_2.bvh"]
    (tmp_path / "out").mkdir()
    results = farm.run_farm(rows, tmp_path / "logs", workers=1, out=io.StringIO())
    assert results[0]["status"] == "done", results
    assert sorted(p.name for p in (tmp_path / "out").glob("*.bvh")) == ["pair_1.bvh", "pair_2.bvh"]
    assert "in unison over 4.0 to 8.0 s" in (tmp_path / "logs" / "line-2.log").read_text()
    again = farm.run_farm(rows, tmp_path / "logs", workers=1, out=io.StringIO())
    assert again[0]["status"] == "skipped"


@pytest.mark.parametrize(
    "column, value, flag, default",
    [("style", "waltz", "--style", "music"), ("beat_grid", "half", "--beat-grid", "as-tracked")],
)
def test_an_optional_dance_column_reaches_batch_mode_and_the_rows_key(tmp_path, column, value, flag, default):
    """A row's style or beat grid goes to batch mode's flag and into its key, so a row whose value
    changed is made again (planted defect this catches: a key without it would skip the row)."""
    shutil.copy(SONG, tmp_path / "song.ogg")
    path = tmp_path / "manifest.csv"
    path.write_text(f"song,scene,seed,outputs,{column}\nsong.ogg,,0,a.bvh,{value}\nsong.ogg,,0,a.bvh,\n")
    chosen, plain = farm.read_manifest(path)
    assert chosen[column] == value and plain[column] == default
    command = farm.batch_command(chosen)
    assert command[command.index(flag) + 1] == value and flag not in farm.batch_command(plain)
    assert farm.row_key(chosen) != farm.row_key(plain)
