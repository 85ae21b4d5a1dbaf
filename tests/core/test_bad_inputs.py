# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad inputs to the command line, one table: each is refused with exit code 2 and a message naming
the file or setting, never a traceback, and nothing is left behind.

The same code and message rules hold in batch mode and in the operators
(tests/blender/test_bad_inputs.py); the README's "Errors" section documents them.
"""

import io
import json
import math
import wave
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
SALSA = FIXTURES / "cmu_60_01_trim.bvh"


def _wav(path, seconds: float, amplitude: float = 0.3, rate: int = 22050):
    """A mono 16-bit WAV of noise (or silence with amplitude 0)."""
    samples = np.random.default_rng(0).uniform(-amplitude, amplitude, int(seconds * rate))
    with wave.open(str(path), "wb") as handle:
        handle.setnchannels(1)
        handle.setsampwidth(2)
        handle.setframerate(rate)
        handle.writeframes((samples * 32767).astype("<i2").tobytes())
    return path


def _anchor_file(path, item):
    path.write_text(json.dumps({"version": 2, "anchors": [item]}))
    return path


KNEE = [math.cos(0.3), math.sin(0.3), 0.0, 0.0]


def _inputs(d):
    """The files the rows use, made in the test's folder ``d``; returns name -> path."""
    (d / "afile").write_text("not a folder")
    (d / "folder").mkdir()
    (d / "empty.ogg").write_bytes(b"")
    (d / "text.ogg").write_text("this is not audio\n" * 100)
    (d / "half.ogg").write_bytes(SONG.read_bytes()[:3000])
    (d / "notjson.json").write_text("{ not json")
    (d / "notnpz.npz").write_text("not a database")
    np.savez(d / "noschema.npz", x=np.zeros(3))
    (d / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    (d / "numbermap.json").write_text(json.dumps({"pelvis": 5}))
    return {
        "short": _wav(d / "short.wav", 1.0),
        "silent": _wav(d / "silent.wav", 6.0, amplitude=0.0),
        "bool_time": _anchor_file(d / "bool_time.json", {"time": True, "bones": {"l_knee": KNEE}}),
        "float_frame": _anchor_file(d / "float_frame.json", {"frame": 1.5, "bones": {"l_knee": KNEE}}),
        "bad_bone": _anchor_file(d / "bad_bone.json", {"frame": 30, "bones": {"l_kne": KNEE}}),
        "zero_quat": _anchor_file(d / "zero_quat.json", {"frame": 30, "bones": {"l_knee": [0, 0, 0, 0]}}),
        "late": _anchor_file(d / "late.json", {"time": 500.0, "bones": {"l_knee": KNEE}}),
        "string_quat": _anchor_file(d / "string_quat.json", {"frame": 30, "bones": {"l_knee": ["1", 0, 0, 0]}}),
    }


GEN = ["generate", "--audio", str(SONG)]

# (arguments, with {name} for the test's files, the text the message must hold)
ROWS = [
    (["analyze", "{d}/missing.ogg"], "missing.ogg: audio file not found"),
    (["analyze", "{d}/empty.ogg"], "empty.ogg"),
    (["analyze", "{d}/text.ogg"], "text.ogg"),
    (["analyze", "{d}/half.ogg"], "half.ogg"),
    (["analyze", "{d}/folder"], "folder"),
    (["analyze", "{short}"], "shorter than one 2-s unit"),
    (["analyze", "{silent}"], "silent.wav"),
    (["analyze", str(SONG), "--beat-tracker", "aubio"], "invalid choice: 'aubio'"),
    ([*GEN, "--out", "{d}/o.bvh", "--beat-tracker", "clap"], "invalid choice: 'clap'"),
    (["generate", "--audio", "{d}/missing.ogg", "--out", "{d}/o.bvh"], "missing.ogg"),
    ([*GEN, "--out", "{d}/afile/o.bvh"], "afile"),
    ([*GEN, "--out", "{d}/folder"], "folder"),
    ([*GEN, "--out", "{d}/nowhere/o.bvh"], "nowhere"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{d}/folder"], "folder"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{d}/missing.json"], "missing.json"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{d}/notjson.json"], "notjson.json"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{bool_time}"], "'time' must be a number"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{float_frame}"], "'frame' must be a whole number"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{bad_bone}"], "l_kne"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{zero_quat}"], "non-zero quaternion"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{string_quat}"], "non-zero quaternion"),
    ([*GEN, "--out", "{d}/o.bvh", "--anchors", "{late}"], "outside the song"),
    ([*GEN, "--out", "{d}/o.bvh", "--db", "{d}/missing.npz"], "missing.npz"),
    ([*GEN, "--out", "{d}/o.bvh", "--db", "{d}/notnpz.npz"], "notnpz.npz"),
    ([*GEN, "--out", "{d}/o.bvh", "--db", "{d}/noschema.npz"], "no schema_version"),
    ([*GEN, "--out", "{d}/o.bvh", "--db", "{d}/folder"], "folder"),
    ([*GEN, "--out", "{d}/o.bvh", "--variation", "5"], "variation"),
    ([*GEN, "--out", "{d}/o.bvh", "--variation", "nan"], "variation"),
    ([*GEN, "--out", "{d}/o.bvh", "--speed-range", "3"], "speed range"),
    ([*GEN, "--out", "{d}/o.bvh", "--speed-range", "1"], "speed range"),
    ([*GEN, "--out", "{d}/o.bvh", "--speed-range", "nan"], "speed range"),
    ([*GEN, "--out", "{d}/o.bvh", "--speed-range", "fast"], "--speed-range"),
    ([*GEN, "--out", "{d}/o.bvh", "--preset", "louder"], "louder"),
    ([*GEN, "--out", "{d}/o.bvh", "--style", "foxtrot"], "setting 'style': 'foxtrot' is not one of music, cha-cha"),
    ([*GEN, "--out", "{d}/o.bvh", "--beat-grid", "triple"], "setting 'beat_grid': 'triple' is not one of as-tracked"),
    (["analyze", str(SONG), "--beat-grid", "triple"], "setting 'beat_grid': 'triple' is not one of as-tracked"),
    ([*GEN, "--out", "{d}/o.bvh", "--leave-out", "hiphop"], "'hiphop' matches no source"),
    ([*GEN, "--out", "{d}/o.bvh", "--seed", "-1"], "seed"),
    ([*GEN, "--out", "{d}/o.bvh", "--seed", "two"], "--seed"),
    (["build-db", "{d}/db.npz", str(SALSA), "--hop", "0"], "--hop"),
    (["build-db", "{d}/db.npz", str(SALSA), "--hop", "-5"], "--hop"),
    (["build-db", "{d}/afile/db.npz", str(SALSA)], "afile"),
    (["build-db", "{d}/folder", str(SALSA)], "folder"),
    (["build-db", "{d}/db.npz", "{d}/missing.bvh"], "missing.bvh"),
    (["build-db", "{d}/db.npz", "{d}/broken.bvh"], "broken.bvh"),
    (["build-db", "{d}/db.npz", str(SALSA), "--mapping", "{d}/missing.json"], "missing.json"),
    (["build-db", "{d}/db.npz", str(SALSA), "--mapping", "{d}/notjson.json"], "notjson.json"),
    (["build-db", "{d}/db.npz", str(SALSA), "--mapping", "{d}/numbermap.json"], "numbermap.json"),
    (["db-summary", "{d}/missing.npz"], "missing.npz"),
    (["db-summary", "{d}/notnpz.npz"], "notnpz.npz"),
    (["nonsense"], "invalid choice"),
]


@pytest.mark.parametrize("args, message", ROWS, ids=[" ".join(a[:1] + a[-2:]) for a, _ in ROWS])
def test_a_bad_input_is_named_with_exit_code_2_and_no_traceback(tmp_path, args, message):
    from pcdance_addon.__main__ import main

    names = {"d": tmp_path, **{k: str(v) for k, v in _inputs(tmp_path).items()}}
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    argv = [a.format(**names) for a in args]
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own usage errors
            code = exc.code
    assert code == 2, f"exit {code}: {err.getvalue()[-800:]}"
    text = err.getvalue()
    assert message in text and "Traceback" not in text, text[-800:]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing written
