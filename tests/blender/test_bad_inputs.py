# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad inputs to batch mode and to the operators, one table each (the command line's is in
tests/core/test_bad_inputs.py): a message naming the file or setting, no traceback, exit code 2 in
batch, and nothing written or changed.
"""

import importlib
import io
import json
import math
from contextlib import redirect_stderr
from pathlib import Path

import bpy
import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
KNEE = [math.cos(0.3), math.sin(0.3), 0.0, 0.0]


def _files(d: Path) -> dict:
    """The files the rows use, in the test's folder; returns name -> path."""
    (d / "afile").write_text("not a folder")
    (d / "folder").mkdir()
    (d / "notjson.json").write_text("{ not json")
    (d / "text.blend").write_text("not a blend file")
    (d / "text.ogg").write_text("not audio\n" * 100)
    (d / "notnpz.npz").write_text("not a database")
    (d / "bool_time.json").write_text(
        json.dumps({"version": 2, "anchors": [{"time": True, "bones": {"l_knee": KNEE}}]})
    )
    (d / "unknown_bones.json").write_text(json.dumps({"pelvis": "NoSuchBone"}))
    (d / "number_map.json").write_text(json.dumps({"pelvis": 3}))
    return {"d": d, "song": SONG}


BATCH_ROWS = [
    (["--audio", "{d}/missing.ogg"], "--audio {d}/missing.ogg: file not found"),
    (["--audio", "{d}/text.ogg"], "text.ogg"),
    (["--audio", "{song}", "--armature", "Nobody"], "--armature Nobody: the scene has no armature"),
    (["--audio", "{song}", "--db", "{d}/nowhere.npz"], "nowhere.npz"),
    (["--audio", "{song}", "--db", "{d}/notnpz.npz"], "notnpz.npz"),
    (["--audio", "{song}", "--out", "{d}/no/such/x.blend"], "--out: folder"),
    (["--audio", "{song}", "--out", "{d}/folder"], "--out is a folder"),
    (["--audio", "{song}", "--bvh", "{d}/afile/x.bvh"], "is a file, not a folder"),
    (["--audio", "{song}", "--bone-map", "{d}/missing.json"], "missing.json"),
    (["--audio", "{song}", "--bone-map", "{d}/notjson.json"], "notjson.json"),
    (["--audio", "{song}", "--bone-map", "{d}/number_map.json"], "number_map.json"),
    (["--audio", "{song}", "--bone-map", "{d}/unknown_bones.json"], "NoSuchBone"),
    (["--audio", "{song}", "--anchors", "{d}/folder"], "folder"),
    (["--audio", "{song}", "--anchors", "{d}/bool_time.json"], "'time' must be a number"),
    (["--audio", "{song}", "--variation", "9"], "'variation': 9.0: must be between 0 and 2"),
    (["--audio", "{song}", "--speed-range", "2.5"], "speed range (rate_limit)': 2.5: beat sync's speed range"),
    (["--audio", "{song}", "--speed-range", "nan"], "speed range (rate_limit)': nan"),
    (["--audio", "{song}", "--preset", "louder"], "'louder' is not a preset"),
    (["--audio", "{song}", "--leave-out", "hiphop"], "'hiphop' matches no source"),
    (["--audio", "{song}", "--style", "foxtrot"], "'style': 'foxtrot' is not one of music, cha-cha"),
    (["--audio", "{song}", "--beat-grid", "triple"], "'beat_grid': 'triple' is not one of as-tracked"),
    (["--audio", "{song}", "--seed", "-1"], "seed"),
    (["--audio", "{song}", "--resolution", "5x5"], "--resolution"),
    (["--audio", "{song}", "--blend", "{d}/missing.blend"], "missing.blend: file not found"),
    (["--audio", "{song}", "--blend", "{d}/text.blend"], "text.blend"),
    (["--audio", "{song}", "--crowd", "1"], "--crowd 1: a crowd is 2 dancers or more"),
    (["--audio", "{song}", "--crowd", "3", "--armature", "Nobody*"], "--armature Nobody*: no armature"),
    (["--audio", "{song}", "--armature", "A", "--armature", "B"], "a crowd needs --crowd N"),
    (["--audio", "{song}", "--formation", "circle"], "--formation"),
    (["--audio", "{song}", "--unison", "4-8"], "--unison is for a crowd"),
    (["--audio", "{song}", "--crowd", "2", "--unison", "four-8"], "is not START-END"),
    (["--audio", "{song}", "--crowd", "2", "--unison", "8-4"], "ends before it starts"),
    (["--audio", "{song}", "--crowd", "2", "--unison", "30-40"], "starts after the song ends"),
    (["--seed", "3"], "--audio SONG is required"),
    (["--audio", "{song}", "{d}/stray.bvh"], "stray.bvh: files are only for --build-db"),
    (["--build-db", "{d}/db.txt", "{d}/a.bvh"], "must end in .npz"),
    (["--build-db", "{d}/db.npz"], "give the motion files"),
    (["--build-db", "{d}/folder", "{d}/a.bvh"], "--build-db is a folder"),
    (["--build-db", "{d}/db.npz", "{d}/missing.bvh"], "missing.bvh: file not found"),
]


@pytest.mark.parametrize("args, message", BATCH_ROWS, ids=[" ".join(a[-2:]) for a, _ in BATCH_ROWS])
def test_batch_names_a_bad_input_with_exit_code_2(fresh_scene, installed, tmp_path, args, message):
    """batch.run in this process (as ``python -m batch`` runs it), so that the table stays quick."""
    batch = importlib.import_module(f"{installed}.batch")
    names = _files(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    err = io.StringIO()
    argv = [a.format(**names) for a in args] + ["--bvh", str(tmp_path / "never.bvh")] * ("--bvh" not in args)
    with redirect_stderr(err):
        try:
            code = batch.run(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
    text = err.getvalue()
    assert code == 2, text[-1500:]
    assert message.format(**names) in text and "Traceback" not in text, text[-1500:]
    assert sorted(tmp_path.rglob("*")) == before  # nothing written


def _dancer():
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    return bpy.context.active_object


def _set(**values):
    def apply(d):
        for key, value in values.items():
            setattr(bpy.context.scene.pcdance, key, str(value).format(d=d, song=SONG))

    return apply


def _anchor(frame):
    def apply(d):
        obj = bpy.context.active_object
        bpy.context.scene.pcdance.song = str(SONG)
        bpy.context.scene.frame_set(max(frame, 1))
        assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
        obj.pcdance_anchors[0].frame = frame

    return apply


def _no_armature(d):
    bpy.context.view_layer.objects.active = None
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)


OPERATOR_ROWS = [
    ("generate", {}, _no_armature, "Select an armature"),
    ("generate", {}, _set(song=""), "Choose a song"),
    ("generate", {}, _set(song="{d}/missing.ogg"), "missing.ogg: audio file not found"),
    ("generate", {}, _set(song="{d}/text.ogg"), "text.ogg"),
    ("generate", {}, _set(song="{song}", database="{d}/missing.npz"), "missing.npz"),
    ("generate", {}, _set(song="{song}", database="{d}/notnpz.npz"), "notnpz.npz"),
    ("generate", {}, _set(song="{song}", database="{d}/folder"), "folder"),
    ("generate", {}, _anchor(0), "before the song starts"),
    ("generate", {}, _set(song="{song}", leave_out="salsa,ballet,modern,folk,animal,novelty"), "leaves no source"),
    ("generate", {}, _anchor(5000), "outside the song"),
    ("add_song_to_scene", {}, _set(song=""), "Choose a song"),
    ("add_song_to_scene", {}, _set(song="{d}/text.ogg"), "text.ogg"),
    ("analyse_song", {}, _set(song="{d}/missing.ogg"), "missing.ogg"),
    ("database_summary", {"filepath": "{d}/missing.npz"}, None, "missing.npz"),
    ("database_summary", {"filepath": "{d}/notnpz.npz"}, None, "notnpz.npz"),
    ("build_database_from_actions", {}, None, "Armature(s)"),
    ("build_database_from_bvh", {"directory": "{d}", "files": [{"name": "missing.bvh"}]}, None, "missing.bvh"),
    ("import_bone_map", {"filepath": "{d}/missing.json"}, None, "missing.json"),
    ("import_bone_map", {"filepath": "{d}/notjson.json"}, None, "notjson.json"),
    ("import_bone_map", {"filepath": "{d}/unknown_bones.json"}, None, "NoSuchBone"),
    ("export_bone_map", {"filepath": "{d}/folder"}, None, "folder"),
]


@pytest.mark.parametrize(
    "operator, props, setup, message", OPERATOR_ROWS, ids=[f"{r[0]}-{k}" for k, r in enumerate(OPERATOR_ROWS)]
)
def test_an_operator_names_a_bad_input_and_changes_nothing(fresh_scene, tmp_path, operator, props, setup, message):
    names = _files(tmp_path)
    obj = _dancer()
    name = obj.name
    if operator == "export_bone_map":
        assert bpy.ops.pcdance.detect_bone_map() == {"FINISHED"}
    if setup is not None:
        setup(tmp_path)
    actions = set(bpy.data.actions.keys())
    before = sorted(tmp_path.rglob("*"))
    kwargs = {k: [{"name": f["name"]} for f in v] if k == "files" else v.format(**names) for k, v in props.items()}
    with pytest.raises(RuntimeError) as refused:
        getattr(bpy.ops.pcdance, operator)(**kwargs)
    assert message.format(**names) in str(refused.value) and "Traceback" not in str(refused.value)
    assert set(bpy.data.actions.keys()) == actions and sorted(tmp_path.rglob("*")) == before
    if name in bpy.data.objects:
        anim = bpy.data.objects[name].animation_data
        assert anim is None or anim.action is None
