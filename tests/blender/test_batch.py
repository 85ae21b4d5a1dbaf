# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch mode end to end: the installed extension's batch.py under the bpy module, in a fresh process."""

import importlib
import json
import math
import os
import stat
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.blender.keys import fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
AUDIO = bpy.app.build_options.audaspace  # the bpy module of 4.2 is built without audio


def _batch(installed, *args, timeout=600):
    """``python -m batch ...`` run from the installed extension's folder, as a pipeline would."""
    folder = Path(sys.modules[installed].__file__).parent
    env = dict(os.environ)  # BLENDER_USER_RESOURCES: the temporary one the extension is installed in
    return subprocess.run(
        [sys.executable, "-m", "batch", *map(str, args)],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_batch_writes_a_blend_that_reopens_with_the_dance_and_hits_the_anchor(installed, tmp_path):
    knee = (math.cos(math.radians(35)), math.sin(math.radians(35)), 0.0, 0.0)  # 70 degrees about x
    anchors = tmp_path / "anchors.json"
    anchors.write_text(json.dumps({"version": 1, "anchors": [{"frame": 121, "bones": {"l_knee": list(knee)}}]}))
    out, bvh, sheet = tmp_path / "dance.blend", tmp_path / "dance.bvh", tmp_path / "sheet.png"
    run = _batch(
        installed, "--audio", SONG, "--anchors", anchors, "--out", out, "--bvh", bvh, "--preview", sheet,
        "--resolution", "160x90",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert "search   [####################] 100.0%" in run.stderr and "anchors hit" in run.stderr
    assert out.stat().st_size > 0 and bvh.stat().st_size > 0 and sheet.stat().st_size > 0
    umask = os.umask(0o022)
    os.umask(umask)
    for path in (out, bvh, sheet, bvh.with_suffix(".txt")):  # what ls -l shows: the umask's mode
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path
    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects["PC-Dance Dancer"]
    action = obj.animation_data.action
    assert len(fcurves(action)) == 22 * 4 + 3 and len(fcurves(action)[0].keyframe_points) == 288  # 12 s at 24 fps
    editor = bpy.context.scene.sequence_editor
    if AUDIO:
        strips = editor.strips if hasattr(editor, "strips") else editor.sequences
        assert [s.type for s in strips] == ["SOUND"]
    else:  # the bpy module of 4.2 has no audio: the dance is written, the song named as missing
        assert "warning: this Blender is built without audio" in run.stderr
        assert editor is None or len(editor.sequences) == 0
    bpy.context.scene.frame_set(121)
    got = np.array(obj.pose.bones["l_knee"].rotation_quaternion)
    assert min(np.abs(got - knee).max(), np.abs(got + knee).max()) < 1e-4
    image = bpy.data.images.load(str(sheet))
    assert tuple(image.size) == (4 * 160, 2 * 90)
    bpy.ops.wm.read_homefile(use_empty=True)


def test_batch_renders_a_video_with_the_song(installed, tmp_path):
    video = tmp_path / "dance.mp4"
    run = _batch(installed, "--audio", SONG, "--render", video, "--resolution", "64x36")
    assert run.returncode == 0, run.stderr[-2000:]
    data = video.read_bytes()
    assert b"avc1" in data  # an H.264 video track
    assert (b"mp4a" in data) == AUDIO  # and an AAC audio track where this Blender has audio


@pytest.mark.parametrize(
    "args, message",
    [
        (["--audio", "missing.ogg"], "--audio missing.ogg: file not found"),
        (["--audio", SONG, "--armature", "Nobody"], "--armature Nobody: the scene has no armature"),
        (["--audio", SONG, "--db", "nowhere.npz"], "nowhere.npz"),
        (["--audio", SONG, "--out", "/no/such/folder/x.blend"], "x.blend: --out: folder /no/such/folder does not"),
        (["--audio", SONG, "--beat-tracker", "aubio"], "--beat-tracker: invalid choice: 'aubio'"),
        # The scene's property would clamp -1 to 0 without a word; the core's rule names it first.
        (["--audio", SONG, "--key-reduction=-1,1"], "setting 'key reduction angle': -1.0"),
        (["--audio", SONG, "--key-reduction", "1"], "'1' is not DEG,CM"),
        # The batch's own dancer is no Rigify rig: IK keys have no controls to go on.
        (["--audio", SONG, "--rig-controls", "ik"], "has no Rigify IK controls"),
        (["--audio", SONG, "--song-start", "-5"], "--song-start -5: must be a frame, 0 or later"),
    ],
)
def test_batch_failures_exit_non_zero_with_the_error_on_stderr(installed, tmp_path, args, message):
    run = _batch(installed, *args, "--bvh", tmp_path / "never.bvh")
    assert run.returncode == 2
    assert "error: " in run.stderr and message in run.stderr, run.stderr[-2000:]
    assert not (tmp_path / "never.bvh").exists()


def test_batch_names_the_beat_tracker_and_takes_another(installed, tmp_path):
    """The log names the tracker and its licence; --beat-tracker changes which tracker times the dance
    (and so the dance), for this process only."""
    default = _batch(installed, "--audio", SONG, "--bvh", tmp_path / "beatnet.bvh")
    assert default.returncode == 0, default.stderr[-2000:]
    assert "beats by BeatNet" in default.stderr and "CC BY 4.0" in default.stderr
    assert "PC-Dance: Style: " in default.stderr and "of the training data's 4 ballroom styles" in default.stderr
    other = _batch(installed, "--audio", SONG, "--beat-tracker", "librosa", "--bvh", tmp_path / "librosa.bvh")
    assert other.returncode == 0, other.stderr[-2000:]
    assert "beats by librosa" in other.stderr
    assert (tmp_path / "beatnet.bvh").read_bytes() != (tmp_path / "librosa.bvh").read_bytes()
    # --style: the dance searched for a chosen style, not the music's, and the log says so.
    waltz = _batch(installed, "--audio", SONG, "--style", "waltz", "--bvh", tmp_path / "waltz.bvh")
    assert waltz.returncode == 0, waltz.stderr[-2000:]
    assert "danced as waltz (chosen" in waltz.stderr
    assert (tmp_path / "beatnet.bvh").read_bytes() != (tmp_path / "waltz.bvh").read_bytes()
    # --beat-grid: the dance steps on the moved beats, and the log says which.
    doubled = _batch(installed, "--audio", SONG, "--beat-grid", "double", "--bvh", tmp_path / "double.bvh")
    assert doubled.returncode == 0, doubled.stderr[-2000:]
    assert "Beat Grid Double Time" in doubled.stderr
    assert (tmp_path / "beatnet.bvh").read_bytes() != (tmp_path / "double.bvh").read_bytes()


def test_batch_speed_range_bounds_the_warps_clock_and_the_log_says_so(installed, tmp_path):
    """--speed-range 1.1: the log's slowest and fastest rates stay within 1/1.1 to 1.1, where the
    default goes beyond on this song, and the dance written differs."""
    import re

    def rates(run):
        assert run.returncode == 0, run.stderr[-2000:]
        found = re.search(r"played at ([\d.]+) to ([\d.]+) times its speed", run.stderr)
        assert found, run.stderr[-2000:]
        return float(found[1]), float(found[2])

    wide = rates(_batch(installed, "--audio", SONG, "--bvh", tmp_path / "wide.bvh"))
    slowest, fastest = rates(_batch(installed, "--audio", SONG, "--speed-range", 1.1, "--bvh", tmp_path / "narrow.bvh"))
    assert 1 / 1.1 - 0.005 <= slowest <= fastest <= 1.1 + 0.005
    assert wide[1] > 1.2 or wide[0] < 1 / 1.2
    assert (tmp_path / "wide.bvh").read_bytes() != (tmp_path / "narrow.bvh").read_bytes()


def test_batch_dances_a_named_armature_with_a_bone_map_file(installed, tmp_path):
    """A rig whose names no table knows: refused without a map, danced with --bone-map."""
    from tests.blender import rigs

    sk = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton")
    bpy.ops.wm.read_homefile(use_empty=True)
    rig = rigs.smpl_like(bpy.context, sk)
    mapping = {}
    for k, bone in enumerate(rig.data.bones):
        mapping[next(j for j in sk.JOINT_NAMES if rigs_name(j) == bone.name)] = f"Bone.{k:03d}"
    for k, bone in enumerate(list(rig.data.bones)):
        bone.name = f"Bone.{k:03d}"
    scene_file = tmp_path / "rig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_file))
    bpy.ops.wm.read_homefile(use_empty=True)
    base = ["--blend", scene_file, "--audio", SONG, "--armature", "SMPL Body"]
    refused = _batch(installed, *base, "--out", tmp_path / "never.blend")
    assert refused.returncode != 0 and "no joint names this add-on knows" in refused.stderr
    bone_map = tmp_path / "map.json"
    bone_map.write_text(json.dumps(mapping))
    out = tmp_path / "danced.blend"
    run = _batch(installed, *base, "--bone-map", bone_map, "--out", out)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "retargeted (custom)" in run.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    action = bpy.data.objects["SMPL Body"].animation_data.action
    assert action is not None and action.name.startswith("Dance xmoto")
    bpy.ops.wm.read_homefile(use_empty=True)


def rigs_name(joint: str) -> str:
    """The SMPL-like rig's name for a canonical joint (tests/blender/rigs.py: smpl_like)."""
    short = {"pelvis": "Pelvis", "spine1": "Spine1", "spine2": "Spine2", "spine3": "Spine3", "neck": "Neck"}
    short["head"] = "Head"
    if joint in short:
        return short[joint]
    side, part = joint.split("_")
    return f"{side.upper()}_{part.capitalize()}"


def test_batch_py_run_as_blenders_python_script_reads_its_arguments_after_the_double_dash(installed, tmp_path):
    """As `blender -b -P batch.py -- ...` runs it: the file as __main__, Blender's own arguments first."""
    folder = Path(sys.modules[installed].__file__).parent
    code = (
        "import runpy, sys; "
        f"sys.argv = ['blender', '-b', '-P', {str(folder / 'batch.py')!r}, '--', '--audio', 'missing.ogg']; "
        f"runpy.run_path({str(folder / 'batch.py')!r}, run_name='__main__')"
    )
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 2 and "error: --audio missing.ogg: file not found" in run.stderr, run.stderr[-2000:]


def test_blenders_command_line_runs_batch_mode_as_pc_dance(fresh_scene, installed, tmp_path, capfd):
    """``blender -b -c pc_dance ARGS`` (Blender 4.2+'s registered command-line commands) runs what
    batch.py runs. The bpy module has no ``-c``, so the registered function is called as Blender would
    call it: with the arguments, returning the exit code."""
    package = importlib.import_module(installed)
    assert hasattr(bpy.utils, "register_cli_command") and package._cli["handle"] is not None
    out = tmp_path / "cli.bvh"
    assert package.cli_command(["--audio", str(SONG), "--bvh", str(out)]) == 0
    assert out.read_text().startswith("HIERARCHY")
    assert package.cli_command(["--audio", str(SONG), "--beat-tracker", "aubio"]) == 2
    assert "invalid choice: 'aubio'" in capfd.readouterr().err


def _options(parser) -> dict:
    """Each long option of an argparse parser: its default, choices and help."""
    return {
        a.option_strings[-1]: (a.default, a.choices, a.help)
        for a in parser._actions
        if a.option_strings and a.option_strings[-1].startswith("--") and a.dest != "help"
    }


def test_batch_and_the_core_command_line_list_the_same_dance_options_from_one_definition(installed):
    """``batch.py --help`` and ``python -m pcdance_addon generate --help`` offer every dance option with
    the same default, choices and words (the beat tracker's default aside: batch mode's is the add-on
    preferences'). An option declared again by hand in either, or left out of one, fails here."""
    batch_mode = importlib.import_module(f"{installed}.operators.batch_mode")
    cli = importlib.import_module(f"{installed}.pcdance_addon.__main__")
    generate = next(
        choice
        for action in cli._parser()._actions
        if action.choices and "generate" in action.choices
        for name, choice in action.choices.items()
        if name == "generate"
    )
    core, batch = _options(generate), _options(batch_mode.parser())
    core.pop("--out")  # the CLI's BVH; batch mode has --bvh and the other outputs
    assert set(core) <= set(batch), set(core) - set(batch)
    for flag, (default, choices, words) in core.items():
        other = batch[flag]
        if flag == "--beat-tracker":
            assert default == "beatnet" and other[0] is None and choices == other[1]
        elif flag == "--audio":  # required in the CLI; batch mode's --build-db needs none
            assert words == other[2]
        else:
            assert (default, choices, words) == other, flag
    help_text = _batch(installed, "--help")
    assert help_text.returncode == 0, help_text.stderr
    for flag in core:
        assert flag in help_text.stdout
