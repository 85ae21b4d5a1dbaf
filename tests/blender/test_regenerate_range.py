# SPDX-License-Identifier: GPL-3.0-or-later
"""Regenerate Range: frames 100 to 200 of a take danced anew, every key outside 90 to 210 the take's
own, the crossfade continuous, and a new take beside the old."""

import importlib

import bpy
import numpy as np
import pytest

from tests.blender.keys import fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _keys(action):
    """Every F-curve's keys, by (data path, index): [[frame, value], ...]."""
    out = {}
    for fc in fcurves(action):
        co = np.zeros(2 * len(fc.keyframe_points))
        fc.keyframe_points.foreach_get("co", co)
        out[(fc.data_path, fc.array_index)] = co.reshape(-1, 2)
    return out


@pytest.fixture
def take(fresh_scene):
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    return bpy.context.active_object


def test_regenerating_frames_100_to_200_keeps_every_key_outside_90_to_210(take):
    obj, settings = take, bpy.context.scene.pcdance
    old = obj.pcdance_takes[0].action
    before = _keys(old)
    settings.regenerate_start, settings.regenerate_end = 100, 200
    assert bpy.ops.pcdance.regenerate_range() == {"FINISHED"}
    assert len(obj.pcdance_takes) == 2 and obj.pcdance_takes[1].seed == 1  # the next seed, as a new take
    new = obj.animation_data.action
    assert new == obj.pcdance_takes[1].action and new != old and old.name in bpy.data.actions
    after = _keys(new)
    assert set(after) == set(before)
    changed = 0
    for channel, keys in before.items():
        outside = (keys[:, 0] < 90) | (keys[:, 0] > 210)
        got = after[channel]
        kept = (got[:, 0] < 90) | (got[:, 0] > 210)
        assert np.array_equal(keys[outside], got[kept]), channel  # key for key
        inside = (got[:, 0] >= 100) & (got[:, 0] <= 200)
        changed += not np.allclose(got[inside], keys[(keys[:, 0] >= 100) & (keys[:, 0] <= 200)])
    assert changed > 20  # the range is a new dance, not the old one
    assert all(np.array_equal(_keys(old)[c], before[c]) for c in before)  # the old take is untouched
    # Continuous: no frame-to-frame jump through the crossfades bigger than the dances' own.
    pelvis = [after[('pose.bones["pelvis"].location', i)] for i in range(3)]
    steps = np.abs(np.diff(np.stack([p[:, 1] for p in pelvis], axis=1), axis=0)).max(axis=1)
    frames = pelvis[0][1:, 0]
    edges = ((frames >= 88) & (frames <= 102)) | ((frames >= 198) & (frames <= 212))
    assert steps[edges].max() <= 1.5 * steps[~edges].max(), (steps[edges].max(), steps[~edges].max())
    # The same for every bone's turn from one frame to the next (a splice without the crossfade jumps
    # here: the two dances hold other poses at the edges).
    for bone in ("pelvis", "spine2", "l_hip", "r_knee", "l_elbow", "head"):
        q = np.stack([after[(f'pose.bones["{bone}"].rotation_quaternion', i)][:, 1] for i in range(4)], axis=1)
        turn = 2 * np.arccos(np.clip(np.abs((q[1:] * q[:-1]).sum(axis=1)), 0, 1))
        assert turn[edges].max() <= 1.5 * turn[~edges].max(), (bone, turn[edges].max(), turn[~edges].max())
    assert "frames 100-200 regenerated" in bpy.context.scene.pcdance.last_report


def test_a_range_outside_the_dance_or_shorter_than_a_unit_is_refused_and_nothing_changes(take, tmp_path):
    obj, settings = take, bpy.context.scene.pcdance
    actions = set(bpy.data.actions.keys())
    settings.regenerate_start, settings.regenerate_end = 250, 400
    with pytest.raises(RuntimeError, match="frames 250 to 400 are outside the dance"):
        bpy.ops.pcdance.regenerate_range()
    settings.regenerate_start, settings.regenerate_end = 100, 120
    with pytest.raises(RuntimeError, match="shorter than one 2-s unit \\(48 frames at 24 fps\\)"):
        bpy.ops.pcdance.regenerate_range()
    # The preview range, where asked for.
    scene = bpy.context.scene
    scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end = True, 5, 10
    settings.regenerate_use_preview = True
    with pytest.raises(RuntimeError, match="frames 5 to 10 are 6 frames"):
        bpy.ops.pcdance.regenerate_range()
    # Another song than the take's: the new range would dance to other music.
    import shutil

    other = tmp_path / "other.ogg"
    shutil.copy(SONG, other)
    settings.regenerate_use_preview, settings.regenerate_start, settings.regenerate_end = False, 100, 200
    settings.song = str(other)
    with pytest.raises(RuntimeError, match="was danced to xmoto_madeirastew_trim.ogg, not other.ogg"):
        bpy.ops.pcdance.regenerate_range()
    assert set(bpy.data.actions.keys()) == actions and len(obj.pcdance_takes) == 1


def test_regenerate_range_is_greyed_out_without_a_take(fresh_scene):
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    assert not bpy.ops.pcdance.regenerate_range.poll()


def test_an_anchor_inside_the_range_still_holds(fresh_scene, installed):
    """The new dance is searched with the take's anchors and used whole inside the range: an anchor at
    frame 150 is hit exactly after regenerating 100 to 200 (root-relative, facing +z, as the anchor
    tests read it)."""
    from mathutils import Quaternion

    costs = importlib.import_module(f"{installed}.pcdance_addon.synthesis.costs")
    names = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton").JOINT_NAMES
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    obj = bpy.context.active_object
    scene.pcdance.song = str(SONG)
    scene.frame_set(150)
    obj.pose.bones["l_shoulder"].rotation_quaternion = Quaternion((1.0, 0.0, 0.0), 1.1)
    obj.pose.bones["r_elbow"].rotation_quaternion = Quaternion((0.0, 0.0, 1.0), 0.8)

    def joints():
        scene.frame_set(150)
        bpy.context.view_layer.update()
        return np.array([np.array(obj.pose.bones[n].head) for n in names])

    want = joints()
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    scene.pcdance.regenerate_start, scene.pcdance.regenerate_end = 100, 200
    assert bpy.ops.pcdance.regenerate_range() == {"FINISHED"}
    assert obj.animation_data.action == obj.pcdance_takes[1].action
    to_y_up = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    a, b = costs.facing_poses(joints() @ to_y_up.T), costs.facing_poses(want @ to_y_up.T)
    error_cm = 100 * np.linalg.norm((a - b).reshape(-1, 3), axis=-1)
    assert error_cm.max() < 0.01, error_cm
