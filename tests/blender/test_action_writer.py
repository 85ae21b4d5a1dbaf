# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing a canonical motion into a new action on the dancer armature, in the installed add-on."""

import importlib

import bpy
import numpy as np


def _modules(installed):
    aw = importlib.import_module(f"{installed}.operators.action_writer")
    core = importlib.import_module(f"{installed}.pcdance_addon")
    database = importlib.import_module(f"{installed}.pcdance_addon.database")
    compose = importlib.import_module(f"{installed}.pcdance_addon.compose")
    skeleton = importlib.import_module(f"{installed}.pcdance_addon.skeleton")
    return aw, core, database, compose, skeleton


def _dancer_and_motion(installed):
    aw, core, database, compose, sk = _modules(installed)
    db = database.load_database(core.DEFAULT_DATABASE)
    motion = compose.compose(db, [0, 100, 200]).motion
    obj = aw.create_dancer(bpy.context, sk.JOINT_NAMES, sk.PARENTS, sk.OFFSETS, sk.REST_PELVIS_HEIGHT)
    return aw, sk, obj, motion


def _bone_heads(obj, names, frame):
    bpy.context.scene.frame_set(frame)
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    return np.array([np.array(ev.matrix_world @ ev.pose.bones[n].head) for n in names])


def test_written_action_reproduces_the_motion(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    action = aw.write_action(obj, motion.local_rot, motion.root_pos, 30.0, 30.0, "dance", sk.JOINT_NAMES)
    assert obj.animation_data.action == action
    assert all(pb.rotation_mode == "QUATERNION" for pb in obj.pose.bones)
    positions = sk.forward_kinematics(motion.local_rot, motion.root_pos) @ aw.C.T
    for frame in (0, 59, 60, 131):
        assert np.abs(_bone_heads(obj, sk.JOINT_NAMES, 1 + frame) - positions[frame]).max() < 1e-4


def test_previous_action_is_kept_and_scene_rate_respected(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    first = aw.write_action(obj, motion.local_rot, motion.root_pos, 30.0, 30.0, "first", sk.JOINT_NAMES)
    second = aw.write_action(obj, motion.local_rot, motion.root_pos, 24.0, 30.0, "second", sk.JOINT_NAMES)
    assert first.name in bpy.data.actions and first.use_fake_user
    assert obj.animation_data.action == second
    # At 24 fps the 180 frames of a 6-s motion span 144 scene frames.
    bag = second.layers[0].strips[0].channelbag(second.slots[0])
    last = bag.fcurves[0].keyframe_points[-1].co[0]
    assert abs(last - (1 + 179 * 24 / 30)) < 1e-3


def test_an_armature_without_the_bones_is_refused(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    data = bpy.data.armatures.new("other")
    other = bpy.data.objects.new("other", data)
    bpy.context.collection.objects.link(other)
    import pytest

    with pytest.raises(ValueError, match="has no bones named pelvis"):
        aw.write_action(other, motion.local_rot, motion.root_pos, 30.0, 30.0, "x", sk.JOINT_NAMES)
    assert "x" not in bpy.data.actions


def test_create_dancer_operator(fresh_scene):
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.type == "ARMATURE" and len(obj.data.bones) == 22
    # Standing on the floor: the toes at height 0, the head above 1.4 m.
    toe = obj.data.bones["l_foot"].head_local
    head = obj.data.bones["head"].head_local
    assert abs(toe.z) < 1e-6 and head.z > 1.4
    # Facing -Y (Blender's front): the left hip is on +X.
    assert obj.data.bones["l_hip"].head_local.x > 0
