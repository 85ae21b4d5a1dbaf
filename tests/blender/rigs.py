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


def _mid(a, b, t=0.5):
    return a + (b - a) * t


def _limb_rows(p, s, names, twist=None):
    """Arm and leg rows of one side, from {canonical joint: bone}; twist bones as the limb's children."""
    hand_tip = p[f"{s}_wrist"] + (p[f"{s}_wrist"] - p[f"{s}_elbow"]).normalized() * 0.09
    toe_tip = p[f"{s}_foot"] + Vector((0, -0.06, 0))
    n = {j: names[f"{s}_{j}"] for j in ("collar", "shoulder", "elbow", "wrist", "hip", "knee", "ankle", "foot")}
    rows = [
        (n["collar"], names["spine3_top"], p[f"{s}_collar"], p[f"{s}_shoulder"]),
        (n["shoulder"], n["collar"], p[f"{s}_shoulder"], p[f"{s}_elbow"]),
        (n["elbow"], n["shoulder"], p[f"{s}_elbow"], p[f"{s}_wrist"]),
        (n["wrist"], n["elbow"], p[f"{s}_wrist"], hand_tip),
        (n["hip"], names["pelvis"], p[f"{s}_hip"], p[f"{s}_knee"]),
        (n["knee"], n["hip"], p[f"{s}_knee"], p[f"{s}_ankle"]),
        (n["ankle"], n["knee"], p[f"{s}_ankle"], p[f"{s}_foot"]),
        (n["foot"], n["ankle"], p[f"{s}_foot"], toe_tip),
    ]
    for joint, child, bone in twist or ():
        rows.append((bone, n[joint], _mid(p[f"{s}_{joint}"], p[f"{s}_{child}"]), p[f"{s}_{child}"]))
    return rows


def ue5_mannequin(context, sk):
    """The UE5 mannequin as its FBX imports: a root bone, five spine and two neck bones, twist and IK
    helper bones, A-pose (40 degrees), centimetres (0.01 object scale)."""
    p = _canonical_points(sk, 1.05, 40.0)
    s1, s2, s3, nk, hd = p["spine1"], p["spine2"], p["spine3"], p["neck"], p["head"]
    rows = [
        ("root", None, Vector((0, 0, 0)), Vector((0, 0.25, 0))),
        ("pelvis", "root", p["pelvis"], s1),
        ("spine_01", "pelvis", s1, _mid(s1, s2)),
        ("spine_02", "spine_01", _mid(s1, s2), s2),
        ("spine_03", "spine_02", s2, _mid(s2, s3)),
        ("spine_04", "spine_03", _mid(s2, s3), s3),
        ("spine_05", "spine_04", s3, nk),
        ("neck_01", "spine_05", nk, _mid(nk, hd)),
        ("neck_02", "neck_01", _mid(nk, hd), hd),
        ("head", "neck_02", hd, _up(hd, 0.18)),
        ("ik_foot_root", "root", Vector((0, 0, 0)), Vector((0, 0.2, 0))),
    ]
    for s in ("l", "r"):
        names = {"pelvis": "pelvis", "spine3_top": "spine_05"}
        for j, ue in (("collar", "clavicle"), ("shoulder", "upperarm"), ("elbow", "lowerarm"), ("wrist", "hand")):
            names[f"{s}_{j}"] = f"{ue}_{s}"
        for j, ue in (("hip", "thigh"), ("knee", "calf"), ("ankle", "foot"), ("foot", "ball")):
            names[f"{s}_{j}"] = f"{ue}_{s}"
        twist = [("shoulder", "elbow", f"upperarm_twist_01_{s}"), ("elbow", "wrist", f"lowerarm_twist_01_{s}")]
        twist += [("hip", "knee", f"thigh_twist_01_{s}"), ("knee", "ankle", f"calf_twist_01_{s}")]
        rows += _limb_rows(p, s, names, twist)
        rows.append((f"ik_foot_{s}", "ik_foot_root", p[f"{s}_ankle"], _up(p[f"{s}_ankle"], 0.1)))
    return _build(context, "UE5 Mannequin", rows, object_scale=0.01, seed=5)


def auto_rig_pro(context, sk):
    """Auto-Rig Pro's deform bones: 'c_traj' at the root, '.x' middles, stretch and twist bones, arms
    dropped 20 degrees."""
    p = _canonical_points(sk, 0.97, 20.0)
    rows = [
        ("c_traj", None, Vector((0, 0, 0)), Vector((0, 0.3, 0))),
        ("root.x", "c_traj", p["pelvis"], p["spine1"]),
        ("spine_01.x", "root.x", p["spine1"], p["spine2"]),
        ("spine_02.x", "spine_01.x", p["spine2"], p["spine3"]),
        ("spine_03.x", "spine_02.x", p["spine3"], p["neck"]),
        ("neck.x", "spine_03.x", p["neck"], p["head"]),
        ("head.x", "neck.x", p["head"], _up(p["head"], 0.16)),
    ]
    for s in ("l", "r"):
        names = {"pelvis": "root.x", "spine3_top": "spine_03.x"}
        for j, arp in (("collar", "shoulder"), ("shoulder", "arm_stretch"), ("elbow", "forearm_stretch")):
            names[f"{s}_{j}"] = f"{arp}.{s}"
        for j, arp in (("wrist", "hand"), ("hip", "thigh_stretch"), ("knee", "leg_stretch"), ("ankle", "foot")):
            names[f"{s}_{j}"] = f"{arp}.{s}"
        names[f"{s}_foot"] = f"toes_01.{s}"
        twist = [("shoulder", "elbow", f"arm_twist.{s}"), ("elbow", "wrist", f"forearm_twist.{s}")]
        twist += [("hip", "knee", f"thigh_twist.{s}"), ("knee", "ankle", f"leg_twist.{s}")]
        rows += _limb_rows(p, s, names, twist)
    return _build(context, "ARP Character", rows, seed=6)


def vroid(context, sk):
    """A VRoid Studio VRM: J_Bip_ names under a 'Root', T-pose, small (anime proportions), hair bones."""
    p = _canonical_points(sk, 0.86, 0.0)
    rows = [
        ("Root", None, Vector((0, 0, 0)), Vector((0, 0, 0.1))),
        ("J_Bip_C_Hips", "Root", p["pelvis"], p["spine1"]),
        ("J_Bip_C_Spine", "J_Bip_C_Hips", p["spine1"], p["spine2"]),
        ("J_Bip_C_Chest", "J_Bip_C_Spine", p["spine2"], p["spine3"]),
        ("J_Bip_C_UpperChest", "J_Bip_C_Chest", p["spine3"], p["neck"]),
        ("J_Bip_C_Neck", "J_Bip_C_UpperChest", p["neck"], p["head"]),
        ("J_Bip_C_Head", "J_Bip_C_Neck", p["head"], _up(p["head"], 0.14)),
        ("J_Sec_Hair1_01", "J_Bip_C_Head", _up(p["head"], 0.14), _up(p["head"], 0.05) + Vector((0, 0.08, 0))),
    ]
    for s, side in (("l", "L"), ("r", "R")):
        names = {"pelvis": "J_Bip_C_Hips", "spine3_top": "J_Bip_C_UpperChest"}
        for j, v in (("collar", "Shoulder"), ("shoulder", "UpperArm"), ("elbow", "LowerArm"), ("wrist", "Hand")):
            names[f"{s}_{j}"] = f"J_Bip_{side}_{v}"
        for j, v in (("hip", "UpperLeg"), ("knee", "LowerLeg"), ("ankle", "Foot"), ("foot", "ToeBase")):
            names[f"{s}_{j}"] = f"J_Bip_{side}_{v}"
        rows += _limb_rows(p, s, names)
    return _build(context, "VRoid Avatar", rows, seed=7)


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


FAMILIES = {
    "mixamo": mixamo,
    "smpl_short": smpl_like,
    "rigify": rigify,
    "mmd": mmd,
    "cmu_bvh": cmu_bvh,
    "ue5_mannequin": ue5_mannequin,
    "auto_rig_pro": auto_rig_pro,
    "vroid": vroid,
}
