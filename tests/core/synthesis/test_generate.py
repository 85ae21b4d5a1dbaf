# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole core pipeline from the command line, on the committed xmoto clip and the shipped models."""

import subprocess
import sys

import numpy as np
import pytest

from pcdance_addon.formats.anchor_file import PoseAnchor, save_anchor_file
from pcdance_addon.formats.bvh import load_bvh
from pcdance_addon.motion.skeleton import JOINT_NAMES
from pcdance_addon.rig.rig_pose import quat_wxyz
from tests.conftest import FIXTURES, REPO

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _run(*args):
    return subprocess.run([sys.executable, "-m", "pcdance_addon", *args], cwd=REPO, capture_output=True, text=True)


def test_generate_writes_a_dance_as_long_as_the_song(tmp_path):
    out = _run("generate", "--audio", str(SONG), "--out", str(tmp_path / "dance.bvh"))
    assert out.returncode == 0, out.stderr
    bvh = load_bvh(tmp_path / "dance.bvh")
    assert bvh.n_frames == 6 * 60 and bvh.fps == 30.0  # 12 s = 6 units
    summary = (tmp_path / "dance.txt").read_text().splitlines()
    # One line per unit heard, at the song second it starts: beat sync may play a little more or
    # less than the 6 units' worth of material in 12 s.
    starts = [float(line.split()[0]) for line in summary[1:]]
    assert 5 <= len(starts) <= 8 and starts[0] == 0.0 and starts[-1] < 12.0 and np.all(np.diff(starts) > 1.5)
    assert "units kept" in out.stdout


def test_generate_hits_an_anchor(default_db, tmp_path):
    from pcdance_addon.synthesis.compose import unit_rotations

    pose = quat_wxyz(unit_rotations(default_db, 42)[20])
    bones = {name: tuple(pose[j]) for j, name in enumerate(JOINT_NAMES)}
    save_anchor_file([PoseAnchor(None, bones, time=5.0)], tmp_path / "anchors.json")
    out = _run(
        "generate", "--audio", str(SONG), "--anchors", str(tmp_path / "anchors.json"), "--out", str(tmp_path / "a.bvh")
    )
    assert out.returncode == 0, out.stderr
    line = next(line for line in out.stdout.splitlines() if "anchor 0" in line)
    after = float(line.split("before the blend, ")[1].split(" cm")[0])
    assert after < 1e-3
    assert np.isfinite(load_bvh(tmp_path / "a.bvh").local_rot).all()


def test_generate_bad_inputs(tmp_path):
    out = _run("generate", "--audio", str(tmp_path / "none.ogg"), "--out", str(tmp_path / "x.bvh"))
    assert out.returncode == 2 and "none.ogg" in out.stderr and "Traceback" not in out.stderr
    (tmp_path / "far.json").write_text('{"anchors": [{"time": 60.0, "rotations": {}}]}')
    out = _run(
        "generate", "--audio", str(SONG), "--anchors", str(tmp_path / "far.json"), "--out", str(tmp_path / "y.bvh")
    )
    assert out.returncode == 2 and "outside the song" in out.stderr
    assert not (tmp_path / "x.bvh").exists() and not (tmp_path / "y.bvh").exists()


@pytest.mark.slow
def test_beat_sync_flag_changes_the_dance(tmp_path):
    """On by default; --no-beat-sync gives the plain units, and the two motions differ."""
    runs = {}
    for name, flags in (("on", []), ("off", ["--no-beat-sync"])):
        out = _run("generate", "--audio", str(SONG), *flags, "--out", str(tmp_path / f"{name}.bvh"))
        assert out.returncode == 0, out.stderr
        runs[name] = (load_bvh(tmp_path / f"{name}.bvh").local_rot, out.stdout)
    assert "beat sync:" in runs["on"][1] and "beat sync:" not in runs["off"][1]
    on, off = runs["on"][0], runs["off"][0]
    assert on.shape == off.shape
    assert np.abs(on - off).max() > 0.05


def test_an_out_file_named_txt_keeps_the_dance_and_writes_the_summary_beside_it(tmp_path):
    out = _run("generate", "--audio", str(SONG), "--out", str(tmp_path / "dance.txt"))
    assert out.returncode == 0, out.stderr
    assert load_bvh(tmp_path / "dance.txt").n_frames == 6 * 60  # the dance, not its summary
    assert (tmp_path / "dance.path.txt").read_text().startswith("time (s)")
