# SPDX-License-Identifier: GPL-3.0-or-later
import json
import subprocess
import sys

import pytest

from tests.conftest import REPO


def _run(*args):
    return subprocess.run([sys.executable, "-m", "pcdance_addon", *args], cwd=REPO, capture_output=True, text=True)


def test_db_summary_json_of_the_default_database():
    out = _run("db-summary", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["units"] > 300 and summary["minutes"] > 10
    assert sum(s["units"] for s in summary["sources"]) == summary["units"]


def test_build_db_and_bad_input(tmp_path, salsa_bvh):
    out_path = tmp_path / "mine.npz"
    out = _run("build-db", str(out_path), str(salsa_bvh))
    assert out.returncode == 0, out.stderr
    assert "units:   1 of 2 s" in out.stdout
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT x\n{\n")
    target = tmp_path / "never.npz"
    out = _run("build-db", str(target), str(salsa_bvh), str(bad))
    assert out.returncode == 2
    assert "bad.bvh" in out.stderr and "Traceback" not in out.stderr
    assert not target.exists() and not list(tmp_path.glob("*.partial"))
    out = _run("db-summary", str(bad))
    assert out.returncode == 2 and "not a PC-Dance motion database" in out.stderr


def test_build_db_with_an_explicit_mapping(tmp_path, salsa_bvh):
    from pcdance_addon.rig.joint_maps import RIG_TABLES

    renamed = tmp_path / "renamed.bvh"
    text = salsa_bvh.read_text()
    table = RIG_TABLES["cmu_bvh"]
    for canon, name in table.items():
        if not name.endswith("_end"):
            text = text.replace(f"JOINT {name}\n", f"JOINT bone_{canon}\n").replace(
                f"ROOT {name}\n", f"ROOT bone_{canon}\n"
            )
    renamed.write_text(text)
    out = _run("build-db", str(tmp_path / "x.npz"), str(renamed))
    assert out.returncode == 2 and "explicit joint mapping" in out.stderr
    mapping = {
        c: (f"bone_{c}" if not n.endswith("_end") else f"bone_{c.replace('foot', 'ankle')}_end")
        for c, n in table.items()
    }
    (tmp_path / "map.json").write_text(json.dumps(mapping))
    out = _run("build-db", str(tmp_path / "x.npz"), str(renamed), "--mapping", str(tmp_path / "map.json"))
    assert out.returncode == 0, out.stderr
    (tmp_path / "bad.json").write_text("[1, 2]")
    out = _run("build-db", str(tmp_path / "y.npz"), str(renamed), "--mapping", str(tmp_path / "bad.json"))
    assert out.returncode == 2 and "bad.json" in out.stderr


@pytest.mark.slow
def test_analyze_names_the_tracker_it_was_told_to_use():
    from tests.conftest import FIXTURES

    song = str(FIXTURES / "xmoto_madeirastew_trim.ogg")
    default = _run("analyze", song, "--json")
    assert default.returncode == 0, default.stderr
    beatnet = json.loads(default.stdout)
    assert beatnet["tracker"].startswith("BeatNet") and "CC BY 4.0" in beatnet["tracker"]
    madmom = json.loads(_run("analyze", song, "--json", "--beat-tracker", "madmom").stdout)
    assert madmom["tracker"].startswith("madmom") and "non-commercial" in madmom["tracker"]
    # The two hear the clip an octave apart (94 and 187 bpm): the choice changes the beats.
    assert abs(madmom["beats"] - 2 * beatnet["beats"]) <= 2
    # --beat-grid double: BeatNet's beats at madmom's tempo, and the summary says which grid.
    doubled = json.loads(_run("analyze", song, "--json", "--beat-grid", "double").stdout)
    assert beatnet["beat_grid"] == "as-tracked" and doubled["beat_grid"] == "double"
    assert doubled["beats"] in (2 * beatnet["beats"] - 1, 2 * beatnet["beats"])
    assert doubled["tempo_bpm"] == pytest.approx(madmom["tempo_bpm"], rel=0.03)
