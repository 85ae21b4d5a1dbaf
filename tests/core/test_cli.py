# SPDX-License-Identifier: GPL-3.0-or-later
import json
import subprocess
import sys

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
