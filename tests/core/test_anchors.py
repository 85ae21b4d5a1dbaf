# SPDX-License-Identifier: GPL-3.0-or-later
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.anchors import load_anchors, save_anchors
from pcdance_addon.synthesis.synthesize import Anchor


def test_round_trip(tmp_path):
    rot = Rotation.random(22, random_state=4).as_matrix()
    path = save_anchors([Anchor(3.25, rot), Anchor(8.0, np.tile(np.eye(3), (22, 1, 1)))], tmp_path / "a.json")
    back = load_anchors(path)
    assert [a.time for a in back] == [3.25, 8.0]
    assert np.abs(back[0].local_rot - rot).max() < 1e-7


@pytest.mark.parametrize(
    "content, message",
    [
        ("{oops", "not valid JSON"),
        (json.dumps({"poses": []}), "needs an 'anchors' list"),
        (json.dumps({"anchors": [{"rotations": {}}]}), "anchor 0 needs a numeric 'time'"),
        (json.dumps({"anchors": [{"time": 1, "rotations": {"tail": [0, 0, 0, 1]}}]}), "'tail' is not a canonical"),
        (json.dumps({"anchors": [{"time": 1, "rotations": {"head": [0, 0, 0]}}]}), "joint 'head': needs a non-zero"),
        (json.dumps({"anchors": [{"time": 1, "rotations": {"head": [0, 0, 0, 0]}}]}), "non-zero quaternion"),
        (json.dumps({"version": 7, "anchors": []}), "version 7"),
    ],
)
def test_bad_anchor_files(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(InputFileError, match=message) as info:
        load_anchors(path)
    assert "bad.json" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="not found"):
        load_anchors(tmp_path / "none.json")
