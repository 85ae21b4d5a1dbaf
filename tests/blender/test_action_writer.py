# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing a canonical motion into a new action on the dancer armature, in the installed add-on."""

import importlib

import bpy
import numpy as np

from tests.blender.keys import fcurves


def _modules(installed):
    aw = importlib.import_module(f"{installed}.scene.action_writer")
    core = importlib.import_module(f"{installed}.pcdance_addon")
    database = importlib.import_module(f"{installed}.pcdance_addon.formats.database")
    compose = importlib.import_module(f"{installed}.pcdance_addon.synthesis.compose")
    skeleton = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton")
    return aw, core, database, compose, skeleton


def _dancer_and_motion(installed):
    aw, core, database, compose, sk = _modules(installed)
    db = database.load_database(core.DEFAULT_DATABASE)
    motion = compose.compose(db, [0, 100, 200]).motion
    obj = aw.create_dancer(bpy.context, sk.JOINT_NAMES, sk.PARENTS, sk.OFFSETS, sk.REST_PELVIS_HEIGHT)
    return aw, sk, obj, motion


def _binding(installed, obj):
    return importlib.import_module(f"{installed}.scene.rig_binding").binding_for(obj)


def _bone_heads(obj, names, frame):
    bpy.context.scene.frame_set(frame)
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    return np.array([np.array(ev.matrix_world @ ev.pose.bones[n].head) for n in names])


def test_written_action_reproduces_the_motion(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    action = aw.write_action(obj, motion, 30.0, "dance", _binding(installed, obj))[0]
    assert obj.animation_data.action == action
    assert all(pb.rotation_mode == "QUATERNION" for pb in obj.pose.bones)
    positions = sk.forward_kinematics(motion.local_rot, motion.root_pos) @ aw.BLENDER_AXES.T
    for frame in (0, 59, 60, 131):
        assert np.abs(_bone_heads(obj, sk.JOINT_NAMES, 1 + frame) - positions[frame]).max() < 1e-4


def test_other_scene_rates_get_the_motion_resampled_not_sped_up(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    action = aw.write_action(obj, motion, 24.0, "dance24", _binding(installed, obj))[0]
    keys = fcurves(action)[0].keyframe_points
    # 6 s of motion: 144 keys on whole frames 1..144 at 24 fps.
    assert len(keys) == 144 and keys[0].co[0] == 1.0 and keys[-1].co[0] == 144.0
    resampled = motion.resampled(24.0)
    positions = sk.forward_kinematics(resampled.local_rot, resampled.root_pos) @ aw.BLENDER_AXES.T
    for frame in (0, 47, 48, 100):
        assert np.abs(_bone_heads(obj, sk.JOINT_NAMES, 1 + frame) - positions[frame]).max() < 1e-4
    # Second 4 of the motion (frame 120 at 30 fps) is scene frame 97 at 24 fps.
    original = sk.forward_kinematics(motion.local_rot, motion.root_pos) @ aw.BLENDER_AXES.T
    assert np.abs(_bone_heads(obj, sk.JOINT_NAMES, 97) - original[120]).max() < 1e-3


def test_previous_action_is_kept(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    first = aw.write_action(obj, motion, 30.0, "first", _binding(installed, obj))[0]
    second = aw.write_action(obj, motion, 30.0, "second", _binding(installed, obj))[0]
    assert first.name in bpy.data.actions and first.use_fake_user
    assert obj.animation_data.action == second


def test_an_armature_without_the_bones_is_refused(fresh_scene, installed):
    aw, sk, obj, motion = _dancer_and_motion(installed)
    data = bpy.data.armatures.new("other")
    other = bpy.data.objects.new("other", data)
    bpy.context.collection.objects.link(other)
    import pytest

    rb = importlib.import_module(f"{installed}.scene.rig_binding")
    with pytest.raises(rb.RigError, match="armature 'other': no joint names this add-on knows"):
        aw.write_action(other, motion, 30.0, "x", rb.binding_for(other))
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
    # A body skinned to every bone, so a render shows the dancer.
    body = next(o for o in bpy.data.objects if o.type == "MESH")
    assert body.parent == obj and body.modifiers["Armature"].object == obj
    assert {g.name for g in body.vertex_groups} == {b.name for b in obj.data.bones}
    assert len(body.data.vertices) > 22 * 16


def test_each_bone_keeps_its_rotation_mode_and_euler_curves_never_jump_a_turn(fresh_scene, installed):
    """Bones in Euler orders get rotation_euler curves in their order and stay in it, and play the
    same pose as the quaternion keys; an axis-angle bone is switched to quaternions and named; no
    Euler curve steps by more than a quarter turn between frames (the discontinuity filter).
    With Key Reduction an Euler bone stays within the angle too."""
    aw, sk, obj, motion = _dancer_and_motion(installed)
    key_reduction = importlib.import_module(f"{installed}.pcdance_addon.rig.key_reduction")
    positions = sk.forward_kinematics(motion.local_rot, motion.root_pos) @ aw.BLENDER_AXES.T
    orders = {"l_shoulder": "XYZ", "r_elbow": "ZXY", "spine2": "YZX", "l_knee": "ZYX"}
    for bone, order in orders.items():
        obj.pose.bones[bone].rotation_mode = order
    obj.pose.bones["head"].rotation_mode = "AXIS_ANGLE"
    action, _, _, switched = aw.write_action(obj, motion, 30.0, "euler", _binding(installed, obj))
    assert switched == ["head"] and obj.pose.bones["head"].rotation_mode == "QUATERNION"
    curves = {(fc.data_path, fc.array_index): fc for fc in fcurves(action)}
    for bone, order in orders.items():
        assert obj.pose.bones[bone].rotation_mode == order
        assert (f'pose.bones["{bone}"].rotation_quaternion', 0) not in curves
        for axis in range(3):
            values = np.array([k.co[1] for k in curves[(f'pose.bones["{bone}"].rotation_euler', axis)].keyframe_points])
            assert np.abs(np.diff(values)).max() < np.pi / 2, (bone, axis)
    for frame in (0, 59, 60, 131):
        assert np.abs(_bone_heads(obj, sk.JOINT_NAMES, 1 + frame) - positions[frame]).max() < 1e-4
    tolerance = key_reduction.KeyTolerance(angle_degrees=2.0)
    thin = aw.write_action(obj, motion, 30.0, "thin", _binding(installed, obj), tolerance=tolerance)[0]
    thin_curves = {(fc.data_path, fc.array_index): fc for fc in fcurves(thin)}
    mathutils = importlib.import_module("mathutils")
    for bone, order in orders.items():
        keyed = [thin_curves[(f'pose.bones["{bone}"].rotation_euler', axis)] for axis in range(3)]
        dense = [curves[(f'pose.bones["{bone}"].rotation_euler', axis)] for axis in range(3)]
        assert len(keyed[0].keyframe_points) < len(dense[0].keyframe_points) / 2
        for f in range(1, 181):
            want = mathutils.Euler([fc.evaluate(f) for fc in dense], order).to_quaternion()
            got = mathutils.Euler([fc.evaluate(f) for fc in keyed], order).to_quaternion()
            assert np.degrees(want.rotation_difference(got).angle) <= 2.0 + 1e-3, (bone, f)
