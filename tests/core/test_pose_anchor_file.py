# SPDX-License-Identifier: GPL-3.0-or-later
"""The rig anchor file of batch mode: round trip, and every malformed entry named."""

import json

import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.pose_anchor_file import PoseAnchor, load_pose_anchors, save_pose_anchors


def test_round_trip(tmp_path):
    anchors = [PoseAnchor(121, {"l_knee": (0.819, 0.574, 0.0, 0.0)}), PoseAnchor(200, {}, enabled=False)]
    back = load_pose_anchors(save_pose_anchors(anchors, tmp_path / "a.json"), ["l_knee", "pelvis"])
    assert [a.frame for a in back] == [121, 200] and back[1].enabled is False
    assert back[0].bones["l_knee"] == pytest.approx((0.819, 0.574, 0.0, 0.0), abs=1e-3)


@pytest.mark.parametrize(
    "anchors, message",
    [
        ([{"bones": {}}], "anchor 0 needs a whole-number 'frame'"),
        ([{"frame": 2.5}], "whole-number 'frame'"),
        ([{"frame": 3}, {"frame": 3}], "a second anchor at frame 3"),
        ([{"frame": 3, "bones": {"tail": [1, 0, 0, 0]}}], "no bone 'tail'"),
        ([{"frame": 3, "bones": {"l_knee": [0, 0, 0, 0]}}], "bone 'l_knee': needs a non-zero quaternion"),
        ([{"frame": 3, "bones": {"l_knee": [1, 0, 0]}}], "needs a non-zero quaternion"),
        ([{"frame": 3, "bones": ["l_knee"]}], "'bones' must map"),
    ],
)
def test_bad_entries_are_named(tmp_path, anchors, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"version": 1, "anchors": anchors}))
    with pytest.raises(InputFileError, match=f"bad.json: .*{message}"):
        load_pose_anchors(path, ["l_knee", "pelvis"])


def test_not_json_and_wrong_version(tmp_path):
    path = tmp_path / "a.json"
    path.write_text("{nope")
    with pytest.raises(InputFileError, match="a.json"):
        load_pose_anchors(path)
    path.write_text(json.dumps({"version": 9, "anchors": []}))
    with pytest.raises(InputFileError, match="version 9"):
        load_pose_anchors(path)
