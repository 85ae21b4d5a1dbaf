# SPDX-License-Identifier: GPL-3.0-or-later
"""Retargeting in Blender: each rig family gets the dance with the canonical bone directions and its
feet on the floor; anchors set on a non-canonical rig are hit on that rig; bad rigs are refused."""

import importlib
import json
import math

import bpy
import numpy as np
import pytest
from mathutils import Quaternion

from tests.blender import rigs
from tests.blender.keys import fcurves as action_fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
BLENDER_AXES = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])


def _core(installed):
    sk = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton")
    generate = importlib.import_module(f"{installed}.pcdance_addon.synthesis.generate")
    rig_binding = importlib.import_module(f"{installed}.scene.rig_binding")
    return sk, generate, rig_binding


def _world_heads(obj, frames):
    """World-space head of every bone at each frame, [F, B, 3], from Blender's own evaluation."""
    scene = bpy.context.scene
    out = []
    for f in frames:
        scene.frame_set(int(f))
        bpy.context.view_layer.update()
        out.append([np.array(obj.matrix_world @ pb.head) for pb in obj.pose.bones])
    return np.array(out)


def _angles(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


@pytest.mark.parametrize("family", list(rigs.FAMILIES))
def test_each_rig_family_dances_the_canonical_directions_with_feet_on_the_floor(fresh_scene, installed, family):
    sk, generate, rig_binding = _core(installed)
    scene = bpy.context.scene
    scene.render.fps = 30
    obj = rigs.FAMILIES[family](bpy.context, sk)
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert f"retargeted ({family})" in scene.pcdance.last_report
    binding = rig_binding.binding_for(obj)
    motion = generate.generate(SONG, settings=scene.pcdance.synthesis_settings())[0].result.motion
    canonical = motion.positions()
    frames = np.arange(0, motion.n_frames, 7)
    heads = _world_heads(obj, frames + 1)
    index = {pb.name: k for k, pb in enumerate(obj.pose.bones)}
    bone = {j: index[binding.rig.bone_names[b]] for j, b in enumerate(binding.bone_of) if b >= 0}
    pairs = list(binding.chain_child.items())
    got = np.stack([heads[:, bone[k]] - heads[:, bone[j]] for j, k in pairs], axis=1)
    rot = np.array(obj.matrix_world.to_3x3().normalized())
    want = np.stack([canonical[frames, k] - canonical[frames, j] for j, k in pairs], axis=1) @ (rot @ BLENDER_AXES).T
    angle = _angles(got, want)
    # Feet: the lowest mapped foot joint over the floor, against the canonical one scaled to the rig.
    world_scale = obj.matrix_world.to_scale()[0]
    feet = [bone[j] for j in sk.FEET if j in bone]
    floor = world_scale * binding.floor + obj.matrix_world.translation.z
    have = heads[:, feet, 2].min(axis=1) - floor
    expect = world_scale * binding.scale * canonical[frames][:, [j for j in sk.FEET if j in bone], 1].min(axis=1)
    foot_cm = 100 * np.abs(have - expect).max()
    print(f"\n{family}: {len(binding.mapping)} joints mapped, {len(pairs)} bone directions, max angle "
          f"{angle.max():.2g} deg (mean {angle.mean():.2g}), foot height error {foot_cm:.2g} cm, "
          f"leg scale {binding.scale:.3g}")  # fmt: skip
    # The bound (limb directions within 1 degree on every family); all measure under 0.03.
    assert angle.max() < 1.0
    assert foot_cm < 1.0


def _pose_anchor(obj, names):
    pb = obj.pose.bones
    pb[names["l_knee"]].rotation_mode = "QUATERNION"
    pb[names["l_knee"]].rotation_quaternion = Quaternion((1, 0, 0), math.radians(60))
    pb[names["r_shoulder"]].rotation_mode = "QUATERNION"
    pb[names["r_shoulder"]].rotation_quaternion = Quaternion((0, 0, 1), math.radians(40))
    pb[names["spine3"]].rotation_mode = "QUATERNION"
    pb[names["spine3"]].rotation_quaternion = Quaternion((0, 1, 0), math.radians(20))


def test_anchors_set_on_a_mixamo_rig_are_hit_on_that_rig(fresh_scene, installed):
    sk, generate, rig_binding = _core(installed)
    costs = importlib.import_module(f"{installed}.pcdance_addon.synthesis.costs")
    scene = bpy.context.scene
    scene.render.fps = 30
    obj = rigs.mixamo(bpy.context, sk)
    assert bpy.ops.pcdance.detect_bone_map() == {"FINISHED"}
    names = {item.name: item.bone for item in obj.pcdance_bone_map}
    frame = 151
    scene.frame_set(frame)
    _pose_anchor(obj, names)
    order = [names[j] for j in sk.JOINT_NAMES]
    bpy.context.view_layer.update()
    want = np.array([np.array(obj.pose.bones[n].head) for n in order])
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    scene.frame_set(frame)
    bpy.context.view_layer.update()
    got = np.array([np.array(obj.pose.bones[n].head) for n in order])
    # Armature space (cm here, the rig is at 0.01 scale) -> canonical axes, root-relative, facing +z.
    a, b = costs.facing_poses(got @ BLENDER_AXES), costs.facing_poses(want @ BLENDER_AXES)
    error_cm = np.linalg.norm((a - b).reshape(-1, 3), axis=-1).mean() * obj.matrix_world.to_scale()[0] * 100
    print(f"\nanchor on the Mixamo rig: mean joint error {error_cm:.2g} cm")
    assert error_cm < 0.5


def test_bone_map_presets_round_trip_and_bad_maps_are_refused(fresh_scene, installed, tmp_path):
    sk, _generate, _rb = _core(installed)
    obj = rigs.smpl_like(bpy.context, sk)
    assert bpy.ops.pcdance.detect_bone_map() == {"FINISHED"}
    preset = tmp_path / "smpl.json"
    assert bpy.ops.pcdance.export_bone_map(filepath=str(preset)) == {"FINISHED"}
    with pytest.raises(RuntimeError, match="is a folder"):
        bpy.ops.pcdance.export_bone_map(filepath=str(tmp_path))
    saved = json.loads(preset.read_text())
    assert saved["l_knee"] == "L_Knee" and len(saved) == 22
    assert bpy.ops.pcdance.check_bone_map() == {"FINISHED"}
    obj.pcdance_bone_map.clear()
    with pytest.raises(RuntimeError, match="no bone map yet"):
        bpy.ops.pcdance.export_bone_map(filepath=str(tmp_path / "empty.json"))
    assert bpy.ops.pcdance.import_bone_map(filepath=str(preset)) == {"FINISHED"}
    assert {i.name: i.bone for i in obj.pcdance_bone_map}["l_knee"] == "L_Knee"
    bad = tmp_path / "bad.json"
    for mapping, message in (
        ({**saved, "l_knee": "Tail"}, "has no bone 'Tail'"),
        ({**saved, "r_knee": "L_Knee"}, "'L_Knee' is mapped to both"),
        ({k: v for k, v in saved.items() if k != "l_ankle"}, "essential joints not mapped: l_ankle"),
    ):
        bad.write_text(json.dumps(mapping))
        with pytest.raises(RuntimeError, match=message):
            bpy.ops.pcdance.import_bone_map(filepath=str(bad))
    # A duplicate made by editing the list in the panel is caught before anything is written.
    next(i for i in obj.pcdance_bone_map if i.name == "r_knee").bone = "L_Knee"
    bpy.context.scene.pcdance.song = str(SONG)
    with pytest.raises(RuntimeError, match="'L_Knee' is mapped to both"):
        bpy.ops.pcdance.generate()
    assert obj.animation_data is None or obj.animation_data.action is None


def test_unusable_rigs_are_refused_with_nothing_written(fresh_scene, installed):
    sk, _generate, _rb = _core(installed)
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    obj = rigs.smpl_like(bpy.context, sk)
    obj.scale = (1.0, 1.0, 2.0)
    with pytest.raises(RuntimeError, match="non-uniform or negative scale"):
        bpy.ops.pcdance.generate()
    obj.scale = (1.0, 1.0, 1.0)
    # A knee parented to the pelvis instead of the thigh.
    bpy.ops.object.mode_set(mode="EDIT")
    obj.data.edit_bones["L_Knee"].parent = obj.data.edit_bones["Pelvis"]
    bpy.ops.object.mode_set(mode="OBJECT")
    with pytest.raises(RuntimeError, match="'L_Knee' \\(l_knee\\) is not below 'L_Hip'.*parent chain differs"):
        bpy.ops.pcdance.generate()
    nameless = rigs._build(bpy.context, "Blob", [(f"Bone.{k:03d}", None, *_segment(k)) for k in range(4)])
    with pytest.raises(RuntimeError, match="'Blob': no joint names this add-on knows"):
        bpy.ops.pcdance.generate()
    assert len(bpy.data.actions) == 0 and nameless.animation_data is None


def _segment(k):
    from mathutils import Vector

    return Vector((k, 0, 0)), Vector((k, 0, 1))


@pytest.fixture
def rigify_rig(fresh_scene):
    """A rig that Rigify, the add-on that ships with Blender, generates from its human metarig."""
    import addon_utils

    addon_utils.enable("rigify", default_set=True)
    try:
        assert bpy.ops.object.armature_human_metarig_add() == {"FINISHED"}
        metarig = bpy.context.active_object
        assert bpy.ops.pose.rigify_generate() == {"FINISHED"}
        rig = next(o for o in bpy.data.objects if o.type == "ARMATURE" and o is not metarig)
        bpy.context.view_layer.objects.active = rig
        yield rig
    finally:
        # The generated rig's UI script registered panels and operators of its own; left registered,
        # they hang the bpy module of 4.5 at exit. The script's own unregister takes them out (it
        # registers again when run, so it is run, then unregistered).
        for obj in [o for o in bpy.data.objects if o.get("rig_ui") is not None]:
            namespace = {}
            exec(obj["rig_ui"].as_string(), namespace)
            namespace["unregister"]()
        addon_utils.disable("rigify", default_set=True)


def test_a_rig_that_rigify_generates_dances_on_its_fk_controls_its_ik_controls_or_both(rigify_rig, installed):
    """One generated rig for all three Rig Controls (Rigify's UI script, once registered, breaks a
    second enable of Rigify in the bpy module of 5.3): FK, then IK, then FK and IK, then IK refused on
    a rig without IK controls."""
    sk, generate, rig_binding = _core(installed)
    _rigify_dance(sk, generate, rig_binding, rigify_rig)
    _rigify_ik_controls_play_the_fk_dance_with_the_feet_where_the_lock_planted_them(rigify_rig)
    _rigify_fk_and_ik_leaves_the_switches_and_ik_is_refused_on_a_rig_without_ik_controls(rigify_rig, sk)


RIGIFY_SWITCHES = ("thigh_parent.L", "thigh_parent.R", "upper_arm_parent.L", "upper_arm_parent.R")
# Bones whose heads are the feet, toes, hands, knees and elbows Rigify deforms the mesh with.
RIGIFY_LIMB_ENDS = ("DEF-foot.L", "DEF-toe.R", "DEF-hand.L", "DEF-hand.R", "DEF-shin.L", "DEF-forearm.R")


def _played(rig, names, frames, fk: float):
    for name in RIGIFY_SWITCHES:
        rig.pose.bones[name]["IK_FK"] = fk
    rig.update_tag()
    heads = _world_heads(rig, frames)
    index = {pb.name: k for k, pb in enumerate(rig.pose.bones)}
    return heads[:, [index[n] for n in names]]


def _rigify_ik_controls_play_the_fk_dance_with_the_feet_where_the_lock_planted_them(rigify_rig):
    """Rig Controls IK: the IK feet, hands and poles are keyed from the FK dance, the limbs switched to
    IK; the IK limbs then land where the FK ones (which carry the foot lock's planted feet) do."""
    scene = bpy.context.scene
    scene.render.fps = 30
    rig = rigify_rig
    scene.pcdance.song = str(SONG)
    scene.pcdance.rig_controls = "IK"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    report = scene.pcdance.last_report
    assert "keyed on their IK controls (poles on) and switched to IK" in report, report
    assert all(rig.pose.bones[n]["IK_FK"] == 0.0 and rig.pose.bones[n]["pole_vector"] for n in RIGIFY_SWITCHES)
    paths = {fc.data_path for fc in action_fcurves(rig.animation_data.action)}
    for bone in ("foot_ik.L", "hand_ik.R", "thigh_ik_target.L", "upper_arm_ik_target.R", "toe_ik.L"):
        assert f'pose.bones["{bone}"].location' in paths
    assert 'pose.bones["foot_ik.L"].rotation_quaternion' in paths
    frames = np.arange(1, scene.frame_end, 11)
    ik = _played(rig, RIGIFY_LIMB_ENDS, frames, 0.0)
    fk = _played(rig, RIGIFY_LIMB_ENDS, frames, 1.0)
    gap_mm = 1000 * np.linalg.norm(ik - fk, axis=-1).max(axis=0)
    gaps = ", ".join(f"{n} {g:.2g}" for n, g in zip(RIGIFY_LIMB_ENDS, gap_mm, strict=True))
    print(f"\nrigify IK against FK, largest gap (mm): {gaps}")
    # The bound: the feet (the lock's planted feet), toes and hands within 1 mm (0.24 mm at
    # most measured on Blender 5.0). Rigify's IK solver shortens the leg by under 1 % rather than bend
    # it as FK does, so the knees sit up to 2.6 cm off the FK knees and the elbows 1 cm (measured).
    assert gap_mm[:4].max() < 1.0, gap_mm
    assert gap_mm[4:].max() < 40.0, gap_mm
    # With the IK keys taken out, the IK limbs stand at rest while the FK ones dance: the switch is seen.
    curves = action_fcurves(rig.animation_data.action)
    for fc in [fc for fc in curves if "_ik" in fc.data_path]:
        curves.remove(fc)
    unkeyed = _played(rig, RIGIFY_LIMB_ENDS, frames, 0.0)
    assert 1000 * np.linalg.norm(unkeyed - fk, axis=-1).max() > 10


def _rigify_fk_and_ik_leaves_the_switches_and_ik_is_refused_on_a_rig_without_ik_controls(rigify_rig, sk):
    scene = bpy.context.scene
    scene.render.fps = 30
    rig = rigify_rig
    for name in RIGIFY_SWITCHES:
        rig.pose.bones[name]["IK_FK"] = 1.0
    rig.pose.bones["thigh_parent.R"]["IK_FK"] = 0.0  # the user's own mix
    scene.pcdance.song = str(SONG)
    scene.pcdance.rig_controls = "BOTH"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert "keyed on FK and IK controls (poles on), switches left at FK and IK" in scene.pcdance.last_report
    assert [rig.pose.bones[n]["IK_FK"] for n in RIGIFY_SWITCHES] == [1.0, 0.0, 1.0, 1.0]
    paths = {fc.data_path for fc in action_fcurves(rig.animation_data.action)}
    assert 'pose.bones["thigh_fk.L"].rotation_quaternion' in paths and 'pose.bones["foot_ik.R"].location' in paths
    other = rigs.smpl_like(bpy.context, sk)
    scene.pcdance.rig_controls = "IK"
    with pytest.raises(RuntimeError, match="IK: armature 'SMPL Body' has no Rigify IK controls"):
        bpy.ops.pcdance.generate()
    assert other.animation_data is None


def _rigify_dance(sk, generate, rig_binding, rig):
    scene = bpy.context.scene
    scene.render.fps = 30
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    report = scene.pcdance.last_report
    assert "retargeted (rigify_fk)" in report and "switched to FK" in report, report
    assert rig.pose.bones["thigh_parent.L"]["IK_FK"] == 1.0
    binding = rig_binding.binding_for(rig)
    assert binding.mapping["l_elbow"] == "forearm_fk.L" and binding.mapping["pelvis"] == "torso"
    motion = generate.generate(SONG, settings=scene.pcdance.synthesis_settings())[0].result.motion
    canonical = motion.positions()
    frames = np.arange(0, motion.n_frames, 9)
    heads = _world_heads(rig, frames + 1)
    index = {pb.name: k for k, pb in enumerate(rig.pose.bones)}
    deform = {  # canonical bone (joint -> child joint) and the DEF- bones whose heads sit on those joints
        ("l_shoulder", "l_elbow"): ("DEF-upper_arm.L", "DEF-forearm.L"),
        ("l_elbow", "l_wrist"): ("DEF-forearm.L", "DEF-hand.L"),
        ("r_shoulder", "r_elbow"): ("DEF-upper_arm.R", "DEF-forearm.R"),
        ("r_elbow", "r_wrist"): ("DEF-forearm.R", "DEF-hand.R"),
        ("l_hip", "l_knee"): ("DEF-thigh.L", "DEF-shin.L"),
        ("l_knee", "l_ankle"): ("DEF-shin.L", "DEF-foot.L"),
        ("r_hip", "r_knee"): ("DEF-thigh.R", "DEF-shin.R"),
        ("r_knee", "r_ankle"): ("DEF-shin.R", "DEF-foot.R"),
    }
    rot = np.array(rig.matrix_world.to_3x3().normalized())
    j = sk.JOINT_INDEX
    got = np.stack([heads[:, index[b]] - heads[:, index[a]] for a, b in deform.values()], axis=1)
    want = np.stack([canonical[frames, j[k]] - canonical[frames, j[i]] for i, k in deform], axis=1)
    angle = _angles(got, want @ (rot @ BLENDER_AXES).T)
    print(f"\nrigify: limb directions max {angle.max():.2g} deg, mean {angle.mean():.2g}")
    assert angle.max() <= 5.0
