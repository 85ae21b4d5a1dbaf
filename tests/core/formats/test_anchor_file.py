# SPDX-License-Identifier: GPL-3.0-or-later
"""The one anchor file: round trip, both old forms converted, frames and times, every malformed entry named."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.anchor_file import PoseAnchor, load_anchor_file, save_anchor_file
from pcdance_addon.motion.skeleton import JOINT_INDEX, JOINT_NAMES
from pcdance_addon.synthesis.generate import canonical_anchors


def test_round_trip_frames_and_times(tmp_path):
    anchors = [
        PoseAnchor(121, {"l_knee": (0.819, 0.574, 0.0, 0.0)}),
        PoseAnchor(200, {}, enabled=False),
        PoseAnchor(None, {"pelvis": (1.0, 0.0, 0.0, 0.0)}, time=7.25),
    ]
    path = save_anchor_file(anchors, tmp_path / "a.json")
    assert json.loads(path.read_text())["version"] == 2
    back = load_anchor_file(path, ["l_knee", "pelvis"])
    assert [a.frame for a in back] == [121, 200, None] and back[1].enabled is False
    assert back[2].time == 7.25
    assert back[0].bones["l_knee"] == pytest.approx((0.819, 0.574, 0.0, 0.0), abs=1e-3)
    # Frame 121 at 30 fps is 4 s after the song's start (frame 1); a time goes to its nearest frame.
    assert back[0].seconds(30.0) == pytest.approx(4.0) and back[0].seconds(24.0) == pytest.approx(5.0)
    assert back[2].seconds(24.0) == 7.25 and back[2].scene_frame(24.0) == 1 + 174


def test_version_1_batch_form_reads_as_frames(tmp_path):
    path = tmp_path / "v1.json"
    path.write_text(json.dumps({"version": 1, "anchors": [{"frame": 31, "bones": {"l_knee": [1, 0, 0, 0]}}]}))
    (anchor,) = load_anchor_file(path)
    assert anchor.frame == 31 and anchor.bones["l_knee"] == (1.0, 0.0, 0.0, 0.0)


def test_version_1_canonical_form_is_converted(tmp_path):
    """The core's old form: time in seconds, canonical rotations as x, y, z, w: the same pose comes back."""
    rot = Rotation.random(22, random_state=4)
    items = [{"time": 3.25, "rotations": {n: rot[j].as_quat().tolist() for j, n in enumerate(JOINT_NAMES)}}]
    path = tmp_path / "old.json"
    path.write_text(json.dumps({"version": 1, "anchors": items}))
    (anchor,) = canonical_anchors(path)
    assert anchor.time == 3.25
    assert np.abs(anchor.local_rot - rot.as_matrix()).max() < 1e-7


def test_canonical_anchors_skip_disabled_and_count_frames_at_30_fps(tmp_path):
    path = save_anchor_file(
        [PoseAnchor(61, {"l_knee": (0.819, 0.574, 0.0, 0.0)}), PoseAnchor(91, {}, enabled=False)], tmp_path / "a.json"
    )
    (anchor,) = canonical_anchors(path)
    assert anchor.time == pytest.approx(2.0) and anchor.label == "frame 61"
    knee = Rotation.from_matrix(anchor.local_rot[JOINT_INDEX["l_knee"]]).as_quat()
    assert np.abs(np.abs(knee) - np.abs(np.array([0.574, 0.0, 0.0, 0.819]) / np.hypot(0.819, 0.574))).max() < 1e-6


@pytest.mark.parametrize(
    "anchors, message",
    [
        ([{"bones": {}}], "anchor 0: needs either a whole-number 'frame' or a 'time'"),
        ([{"frame": 3, "time": 1.0}], "not both"),
        ([{"frame": 2.5}], "'frame' must be a whole number"),
        ([{"frame": True}], "'frame' must be a whole number"),
        ([{"time": True}], "'time' must be a number of seconds"),
        ([{"time": -1}], "zero or more"),
        ([{"time": "1"}], "'time' must be a number"),
        ([{"frame": 3}, {"frame": 3}], "a second anchor at frame 3"),
        ([{"frame": 3, "bones": {"tail": [1, 0, 0, 0]}}], "no bone 'tail'"),
        ([{"frame": 3, "bones": {"l_knee": [0, 0, 0, 0]}}], "bone 'l_knee': needs a non-zero quaternion"),
        ([{"frame": 3, "bones": {"l_knee": [1, 0, 0]}}], "needs a non-zero quaternion"),
        ([{"frame": 3, "bones": {"l_knee": [True, 0, 0, 0]}}], "needs a non-zero quaternion"),
        ([{"frame": 3, "bones": ["l_knee"]}], "'bones' must map"),
        ([{"frame": 3, "enabled": 1}], "'enabled' must be true or false"),
        (["frame 3"], "anchor 0 must be an object"),
    ],
)
def test_bad_entries_are_named(tmp_path, anchors, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"version": 2, "anchors": anchors}))
    with pytest.raises(InputFileError, match=f"bad.json: .*{message}"):
        load_anchor_file(path, ["l_knee", "pelvis"])


@pytest.mark.parametrize(
    "content, message",
    [
        ("{nope", "not valid JSON"),
        (json.dumps({"poses": []}), "needs an 'anchors' list"),
        (json.dumps({"version": 9, "anchors": []}), "version 9"),
        (json.dumps({"version": True, "anchors": []}), "version True"),
    ],
)
def test_bad_files_are_named(tmp_path, content, message):
    path = tmp_path / "a.json"
    path.write_text(content)
    with pytest.raises(InputFileError, match=f"a.json: .*{message}"):
        load_anchor_file(path)


def test_missing_file_and_unknown_canonical_joint(tmp_path):
    with pytest.raises(InputFileError, match="not found"):
        load_anchor_file(tmp_path / "none.json")
    path = save_anchor_file([PoseAnchor(3, {"Hips": (1.0, 0.0, 0.0, 0.0)})], tmp_path / "rig.json")
    with pytest.raises(InputFileError, match="the canonical skeleton has no bone 'Hips'"):
        canonical_anchors(path)
