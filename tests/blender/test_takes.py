# SPDX-License-Identifier: GPL-3.0-or-later
"""Takes: every Generate lists its action on the armature; play, keep, delete and next seed, with no
orphan action left and the user's own action never lost."""

import bpy
import pytest

from tests.blender.keys import fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _orphans():
    """Actions nothing uses: they would vanish on save."""
    return [a.name for a in bpy.data.actions if a.users == 0]


@pytest.fixture
def three_takes(fresh_scene):
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    obj = bpy.context.active_object
    mine = bpy.data.actions.new("My Own Animation")  # the user's action before any dance
    obj.animation_data_create()
    obj.animation_data.action = mine
    settings = bpy.context.scene.pcdance
    settings.song = str(SONG)
    settings.seed = 2
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    obj.pcdance_take_index = 0
    assert bpy.ops.pcdance.take_next_seed() == {"FINISHED"}  # seed 3
    settings.dance_style = "waltz"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}  # seed 3 again, searched as a waltz
    return obj, mine


def test_each_generate_lists_a_take_with_what_made_it(three_takes):
    obj, mine = three_takes
    takes = obj.pcdance_takes
    assert [t.seed for t in takes] == [2, 3, 3]
    assert [t.style for t in takes] == ["music", "music", "waltz"]
    assert all(t.song == SONG.name and t.preset == "default" and t.made for t in takes)
    assert len({t.action.name for t in takes}) == 3 and obj.animation_data.action == takes[2].action
    # Three dances, not one repeated: the next seed and the chosen style each changed the keys.
    assert len({_pelvis_keys(t.action) for t in takes}) == 3
    # The user's own action is kept (a fake user), the takes by their takes: nothing is orphaned.
    assert mine.use_fake_user and not any(t.action.use_fake_user for t in takes)
    assert _orphans() == []
    assert "take 3" in bpy.context.scene.pcdance.last_report


def _pelvis_keys(action):
    curve = fcurves(action).find('pose.bones["pelvis"].location', index=0)
    return tuple(round(curve.keyframe_points[k].co[1], 6) for k in range(0, len(curve.keyframe_points), 7))


def test_play_delete_and_keep_leave_no_orphan_action(three_takes):
    obj, mine = three_takes
    takes = obj.pcdance_takes
    names = [t.action.name for t in takes]
    obj.pcdance_take_index = 0
    assert bpy.ops.pcdance.take_play() == {"FINISHED"}
    assert obj.animation_data.action.name == names[0]
    # Deleting the playing take removes its action; the take before it (none: the next) plays.
    assert bpy.ops.pcdance.take_delete() == {"FINISHED"}
    assert names[0] not in bpy.data.actions and [t.action.name for t in takes] == names[1:]
    assert obj.animation_data.action.name == names[1] and _orphans() == []
    # An action an NLA strip also uses stays when its take goes.
    track = obj.animation_data.nla_tracks.new()
    track.strips.new("held", 1, bpy.data.actions[names[2]])
    obj.pcdance_take_index = 1
    assert bpy.ops.pcdance.take_delete() == {"FINISHED"}
    assert names[2] in bpy.data.actions and [t.action.name for t in takes] == [names[1]]
    # Keep: the selected take plays and every other goes.
    bpy.ops.pcdance.generate()
    assert len(takes) == 2
    obj.pcdance_take_index = 0
    assert bpy.ops.pcdance.take_keep() == {"FINISHED"}
    assert [t.action.name for t in takes] == [names[1]] and obj.animation_data.action.name == names[1]
    assert _orphans() == [] and mine.name in bpy.data.actions


def test_take_buttons_are_greyed_out_without_takes(fresh_scene):
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    for op in (bpy.ops.pcdance.take_play, bpy.ops.pcdance.take_keep, bpy.ops.pcdance.take_delete):
        assert not op.poll()
