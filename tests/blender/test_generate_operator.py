# SPDX-License-Identifier: GPL-3.0-or-later
"""The Generate Dance operator end to end inside Blender: song -> dance in a new action on the dancer."""

import bpy
import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _dancer():
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    return bpy.context.active_object


def test_generate_writes_the_dance_and_sets_the_frame_range(fresh_scene):
    obj = _dancer()
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    action = obj.animation_data.action
    assert action.name.startswith("Dance xmoto_madeirastew_trim")
    bag = action.layers[0].strips[0].channelbag(action.slots[0])
    assert len(bag.fcurves) == 22 * 4 + 3
    assert len(bag.fcurves[0].keyframe_points) == 288  # 12 s resampled to 24 fps: a key on every frame
    assert scene.frame_end == 1 + round(359 * 24 / 30)


def test_generate_refuses_bad_settings_and_adds_nothing(fresh_scene, tmp_path):
    obj = _dancer()
    before = set(bpy.data.actions.keys())
    bpy.context.scene.pcdance.song = ""
    with pytest.raises(RuntimeError, match="Choose a song"):
        bpy.ops.pcdance.generate()
    bpy.context.scene.pcdance.song = str(tmp_path / "missing.ogg")
    with pytest.raises(RuntimeError, match="missing.ogg: audio file not found"):
        bpy.ops.pcdance.generate()
    assert set(bpy.data.actions.keys()) == before and obj.animation_data is None
    other = bpy.data.objects.new("rig", bpy.data.armatures.new("rig"))
    bpy.context.collection.objects.link(other)
    bpy.context.view_layer.objects.active = other
    bpy.context.scene.pcdance.song = str(SONG)
    with pytest.raises(RuntimeError, match="lacks the canonical bones"):
        bpy.ops.pcdance.generate()
