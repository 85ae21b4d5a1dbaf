# SPDX-License-Identifier: GPL-3.0-or-later
"""Armatures of the common rig families, built in the test from the canonical proportions.

Each family has its own names, extra bones (twist bones, MMD's centre and groove, finger and end
bones), rest pose (T or A), size and bone rolls, so retargeting meets what real rigs bring.
"""

import math

import bpy
import numpy as np
from mathutils import Vector

from tests.conftest import FIXTURES


def _canonical_points(sk, scale: float, arm_drop_deg: float) -> dict:
    """Canonical rest joint positions in Blender axes (z up, facing -Y), scaled, arms dropped."""
    c = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    heads = np.zeros((22, 3))
    heads[0] = [0.0, sk.REST_PELVIS_HEIGHT * scale, 0.0]
    turn = {}
    for j in range(1, 22):
        p = sk.PARENTS[j]
        rot = turn.get(p, np.eye(3))
        heads[j] = heads[p] + rot @ (sk.OFFSETS[j] * scale)
        name = sk.JOINT_NAMES[j]
        if name in ("l_shoulder", "r_shoulder"):
            a = math.radians(arm_drop_deg) * (-1 if name == "l_shoulder" else 1)
            rot = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
        turn[j] = rot
    return {n: Vector(c @ heads[j]) for j, n in enumerate(sk.JOINT_NAMES)}


def _build(context, name: str, bones: list, object_scale: float = 1.0, seed: int = 0):
    """An armature from (bone, parent, head, tail) rows, with random rolls; returns the object."""
    rng = np.random.default_rng(seed)
    data = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, data)
    context.collection.objects.link(obj)
    for other in context.view_layer.objects.selected:
        other.select_set(False)
    context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    made = {}
    for bone_name, parent, head, tail in bones:
        eb = data.edit_bones.new(bone_name)
        eb.head, eb.tail = head / object_scale, tail / object_scale
        eb.roll = float(rng.uniform(-math.pi, math.pi))
        if parent:
            eb.parent = made[parent]
        made[bone_name] = eb
    bpy.ops.object.mode_set(mode="OBJECT")
    obj.scale = (object_scale,) * 3
    return obj


def _up(p, d=0.08):
    return p + Vector((0, 0, d))


def mixamo(context, sk):
    """Mixamo: 'mixamorig:' names, A-pose (45 degrees), taller, fingers and end bones, FBX-style 0.01 scale."""
    p = _canonical_points(sk, 1.12, 45.0)
    n = {
        "pelvis": "Hips", "spine1": "Spine", "spine2": "Spine1", "spine3": "Spine2", "neck": "Neck", "head": "Head",
    }  # fmt: skip
    for s, side in (("l", "Left"), ("r", "Right")):
        n.update({f"{s}_collar": f"{side}Shoulder", f"{s}_shoulder": f"{side}Arm", f"{s}_elbow": f"{side}ForeArm"})
        n.update({f"{s}_wrist": f"{side}Hand", f"{s}_hip": f"{side}UpLeg", f"{s}_knee": f"{side}Leg"})
        n.update({f"{s}_ankle": f"{side}Foot", f"{s}_foot": f"{side}ToeBase"})
    rows = _direct_rows(sk, p, {k: f"mixamorig:{v}" for k, v in n.items()})
    rows.append(("mixamorig:HeadTop_End", "mixamorig:Head", _up(p["head"], 0.1), _up(p["head"], 0.2)))
    for side, s in (("Left", "l"), ("Right", "r")):
        hand = p[f"{s}_wrist"]
        tip = hand + (hand - p[f"{s}_elbow"]).normalized() * 0.08
        rows.append((f"mixamorig:{side}HandIndex1", f"mixamorig:{side}Hand", tip, tip + (tip - hand) * 0.5))
    return _build(context, "Mixamo Character", rows, object_scale=0.01, seed=1)


def smpl_like(context, sk):
    """SMPL-like: Pelvis, L_Hip, ... in T-pose, a little smaller."""
    p = _canonical_points(sk, 0.93, 0.0)
    n = {"pelvis": "Pelvis", "spine1": "Spine1", "spine2": "Spine2", "spine3": "Spine3", "neck": "Neck", "head": "Head"}
    for s, side in (("l", "L"), ("r", "R")):
        for j in ("collar", "shoulder", "elbow", "wrist", "hip", "knee", "ankle", "foot"):
            n[f"{s}_{j}"] = f"{side}_{j.capitalize()}"
    return _build(context, "SMPL Body", _direct_rows(sk, p, n), seed=2)


def rigify(context, sk):
    """Rigify deform bones: DEF-spine.00x (with an unmapped .005 in the neck), twist bones, pelvis bones."""
    p = _canonical_points(sk, 1.0, 0.0)
    rows = [
        ("DEF-spine", None, p["pelvis"], p["spine1"]),
        ("DEF-spine.001", "DEF-spine", p["spine1"], p["spine2"]),
        ("DEF-spine.002", "DEF-spine.001", p["spine2"], p["spine3"]),
        ("DEF-spine.003", "DEF-spine.002", p["spine3"], p["neck"]),
        ("DEF-spine.004", "DEF-spine.003", p["neck"], (p["neck"] + p["head"]) / 2),
        ("DEF-spine.005", "DEF-spine.004", (p["neck"] + p["head"]) / 2, p["head"]),
        ("DEF-spine.006", "DEF-spine.005", p["head"], _up(p["head"], 0.15)),
    ]
    for s, side in (("l", "L"), ("r", "R")):
        mid_arm, mid_fore = (p[f"{s}_shoulder"] + p[f"{s}_elbow"]) / 2, (p[f"{s}_elbow"] + p[f"{s}_wrist"]) / 2
        mid_thigh = (p[f"{s}_hip"] + p[f"{s}_knee"]) / 2
        hand_tip = p[f"{s}_wrist"] + (p[f"{s}_wrist"] - p[f"{s}_elbow"]).normalized() * 0.1
        rows += [
            (f"DEF-pelvis.{side}", "DEF-spine", p["pelvis"], p[f"{s}_hip"] + Vector((0, -0.1, 0.05))),
            (f"DEF-shoulder.{side}", "DEF-spine.003", p[f"{s}_collar"], p[f"{s}_shoulder"]),
            (f"DEF-upper_arm.{side}", f"DEF-shoulder.{side}", p[f"{s}_shoulder"], mid_arm),
            (f"DEF-upper_arm.{side}.001", f"DEF-upper_arm.{side}", mid_arm, p[f"{s}_elbow"]),
            (f"DEF-forearm.{side}", f"DEF-upper_arm.{side}.001", p[f"{s}_elbow"], mid_fore),
            (f"DEF-forearm.{side}.001", f"DEF-forearm.{side}", mid_fore, p[f"{s}_wrist"]),
            (f"DEF-hand.{side}", f"DEF-forearm.{side}.001", p[f"{s}_wrist"], hand_tip),
            (f"DEF-thigh.{side}", "DEF-spine", p[f"{s}_hip"], mid_thigh),
            (f"DEF-thigh.{side}.001", f"DEF-thigh.{side}", mid_thigh, p[f"{s}_knee"]),
            (f"DEF-shin.{side}", f"DEF-thigh.{side}.001", p[f"{s}_knee"], p[f"{s}_ankle"]),
            (f"DEF-foot.{side}", f"DEF-shin.{side}", p[f"{s}_ankle"], p[f"{s}_foot"]),
            (f"DEF-toe.{side}", f"DEF-foot.{side}", p[f"{s}_foot"], p[f"{s}_foot"] + Vector((0, -0.05, 0))),
        ]
    return _build(context, "Rigify Deform", rows, seed=3)


def mmd(context, sk):
    """An MMD model as mmd_tools imports it: Japanese names, centre/groove/waist bones, A-pose 35 degrees, small."""
    p = _canonical_points(sk, 0.8, 35.0)
    centre = Vector((0, 0, p["pelvis"].z * 0.9))
    rows = [
        ("全ての親", None, Vector((0, 0, 0)), Vector((0, 0, 0.3))),
        ("センター", "全ての親", centre, centre + Vector((0, 0, -0.2))),
        ("グルーブ", "センター", centre, centre + Vector((0, 0, 0.1))),
        ("腰", "グルーブ", p["pelvis"], p["spine1"]),
        ("上半身", "腰", p["spine1"], p["spine2"]),
        ("上半身2", "上半身", p["spine2"], p["neck"]),
        ("首", "上半身2", p["neck"], p["head"]),
        ("頭", "首", p["head"], _up(p["head"], 0.15)),
        ("下半身", "腰", p["spine1"], p["pelvis"]),
    ]
    for s, side in (("l", "左"), ("r", "右")):
        rows += [
            (f"{side}肩", "上半身2", p[f"{s}_collar"], p[f"{s}_shoulder"]),
            (f"{side}腕", f"{side}肩", p[f"{s}_shoulder"], p[f"{s}_elbow"]),
            (f"{side}ひじ", f"{side}腕", p[f"{s}_elbow"], p[f"{s}_wrist"]),
            (
                f"{side}手首",
                f"{side}ひじ",
                p[f"{s}_wrist"],
                p[f"{s}_wrist"] + (p[f"{s}_wrist"] - p[f"{s}_elbow"]) * 0.3,
            ),
            (f"{side}足", "下半身", p[f"{s}_hip"], p[f"{s}_knee"]),
            (f"{side}ひざ", f"{side}足", p[f"{s}_knee"], p[f"{s}_ankle"]),
            (f"{side}足首", f"{side}ひざ", p[f"{s}_ankle"], p[f"{s}_foot"]),
            (f"{side}つま先", f"{side}足首", p[f"{s}_foot"], p[f"{s}_foot"] + Vector((0, -0.04, 0))),
        ]
    return _build(context, "MMD Model", rows, seed=4)


def cmu_bvh(context, sk):
    """A CMU skeleton from the committed salsa BVH, through Blender's own BVH importer."""
    bpy.ops.import_anim.bvh(filepath=str(FIXTURES / "cmu_60_01_trim.bvh"), update_scene_fps=False)
    obj = context.active_object
    obj.animation_data_clear()
    return obj


def _direct_rows(sk, p, names):
    """Bones that match the canonical joints one to one (each to its main child)."""
    main_child = {0: 3, 3: 6, 6: 9, 9: 12, 12: 15, 13: 16, 14: 17, 16: 18, 17: 19, 18: 20, 19: 21}
    main_child.update({1: 4, 2: 5, 4: 7, 5: 8, 7: 10, 8: 11})
    rows = []
    for j, joint in enumerate(sk.JOINT_NAMES):
        head = p[joint]
        if j in main_child:
            tail = p[sk.JOINT_NAMES[main_child[j]]]
        else:
            parent = p[sk.JOINT_NAMES[sk.PARENTS[j]]]
            tail = head + (head - parent).normalized() * 0.08
        parent = names[sk.JOINT_NAMES[sk.PARENTS[j]]] if sk.PARENTS[j] >= 0 else None
        rows.append((names[joint], parent, head, tail))
    return rows


FAMILIES = {"mixamo": mixamo, "smpl_short": smpl_like, "rigify": rigify, "mmd": mmd, "cmu_bvh": cmu_bvh}
