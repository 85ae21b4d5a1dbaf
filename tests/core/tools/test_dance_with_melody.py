# SPDX-License-Identifier: GPL-3.0-or-later
"""Dance with Melody may not be committed: these tests write a file of its format from a CMU clip."""

import json

import numpy as np
import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.bvh import load_bvh
from pcdance_addon.motion.skeleton import JOINT_INDEX, PARENTS
from pcdance_addon.rig.canonicalize import canonicalize
from tools.data.dance_with_melody import HAND_OF, POINT_OF, load_dance, read_points


def _points_from_canonical(pos_cm: np.ndarray) -> np.ndarray:
    """The 23 points of the format, made from canonical joint positions (cm)."""
    pts = np.zeros((len(pos_cm), 23, 3))
    for name, k in POINT_OF.items():
        pts[:, k] = pos_cm[:, JOINT_INDEX[name]]
    for wrist, hand in HAND_OF.items():
        elbow = JOINT_INDEX[wrist.replace("wrist", "elbow")]
        pts[:, hand] = pos_cm[:, JOINT_INDEX[wrist]] + 0.4 * (pos_cm[:, JOINT_INDEX[wrist]] - pos_cm[:, elbow])
    across = pos_cm[:, JOINT_INDEX["l_shoulder"]] - pos_cm[:, JOINT_INDEX["r_shoulder"]]
    across /= np.linalg.norm(across, axis=-1, keepdims=True)
    pts[:, 0] = pos_cm[:, JOINT_INDEX["head"]] - 7 * across  # right ear
    pts[:, 1] = pos_cm[:, JOINT_INDEX["head"]] + 7 * across
    for heel, ankle, toe in ((10, 9, 11), (19, 18, 20)):
        pts[:, heel] = pts[:, ankle] - 0.3 * (pts[:, toe] - pts[:, ankle])
    pts[:, 21], pts[:, 22] = pts[:, 14] + 4, pts[:, 6] + 4
    return pts


def _write_dance(folder, pts, start=12):
    folder.mkdir(parents=True)
    centre = pts[:, 2].copy()
    (folder / "skeletons.json").write_text(
        json.dumps({"length": len(pts), "center": centre.tolist(), "skeletons": (pts - centre[:, None]).tolist()})
    )
    (folder / "config.json").write_text(json.dumps({"start_position": start, "end_position": start + len(pts)}))


@pytest.fixture
def synthetic(tmp_path, salsa_bvh):
    clip = canonicalize(load_bvh(salsa_bvh))
    pos_cm = clip.motion.positions() * 100.0
    folder = tmp_path / "DANCE_C_99"
    _write_dance(folder, _points_from_canonical(pos_cm))
    return folder, pos_cm


def test_fit_reproduces_the_limbs(synthetic):
    folder, pos_cm = synthetic
    dance = load_dance(folder)
    assert dance.style == "cha-cha" and dance.start_position == 12
    assert dance.motion.fps == 25.0
    # The legs hang off the rigid pelvis triangle: FK of the fitted rotations lands on them exactly.
    legs = [JOINT_INDEX[n] for n in ("l_hip", "r_hip", "l_knee", "l_ankle", "l_foot", "r_foot")]
    assert dance.fit.error[:, legs].max() < 1e-6  # cm
    # The upper body hangs off the interpolated spine, whose segments stretch as the back bends.
    assert dance.fit.error.mean() < 1.0
    # Left stays left: the fitted motion's left knee is where the source's left knee was.
    fitted = dance.motion.positions()
    lr_src = pos_cm[:, JOINT_INDEX["l_knee"], 0] - pos_cm[:, JOINT_INDEX["r_knee"], 0]
    lr_fit = fitted[:, JOINT_INDEX["l_knee"], 0] - fitted[:, JOINT_INDEX["r_knee"], 0]
    assert np.corrcoef(lr_src, lr_fit)[0, 1] > 0.99


def test_fitted_limb_directions_match(synthetic):
    folder, pos_cm = synthetic
    dance = load_dance(folder)
    fitted = dance.motion.positions()
    for name in ("l_knee", "r_ankle", "l_elbow", "r_wrist", "l_foot"):
        j, p = JOINT_INDEX[name], PARENTS[JOINT_INDEX[name]]
        a, b = fitted[:, j] - fitted[:, p], pos_cm[:, j] - pos_cm[:, p]
        cos = np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 0.5, name


def test_bad_dance_files(tmp_path):
    with pytest.raises(InputFileError, match="file not found"):
        read_points(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputFileError, match="not valid JSON"):
        read_points(bad)
    bad.write_text(json.dumps({"center": [[0, 0, 0]], "skeletons": [[[0, 0, 0]] * 22]}))
    with pytest.raises(InputFileError, match=r"expected \[frames, 23, 3\]"):
        read_points(bad)
    bad.write_text(json.dumps({"center": [[0, 0, 0]], "skeletons": [[[0, 0, 0]] * 22 + [[0, "NaN", 0]]]}))
    with pytest.raises(InputFileError):
        read_points(bad)
    bad.write_text(json.dumps({"length": 1}))
    with pytest.raises(InputFileError, match="needs 'skeletons' and 'center'"):
        read_points(bad)
