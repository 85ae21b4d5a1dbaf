# SPDX-License-Identifier: GPL-3.0-or-later
"""Name tables that map the bones of common rigs onto the canonical joints.

A table maps canonical joint -> source joint name. Names are compared after
:func:`normalise_name` (case, separators and namespace prefixes such as 'mixamorig:' removed).
Canonical joints a table leaves out are placed from their neighbours by ``canonicalize``.
"""

import re

from ..errors import InputFileError, SettingError
from ..motion.skeleton import ESSENTIAL_JOINTS, JOINT_NAMES


def _sided(table: dict[str, str], left: str, right: str) -> dict[str, str]:
    """Expand '{s}' in a half table into both sides."""
    out = {}
    for canon, src in table.items():
        if "{s}" in canon:
            out[canon.replace("{s}", "l")] = src.replace("{s}", left)
            out[canon.replace("{s}", "r")] = src.replace("{s}", right)
        else:
            out[canon] = src
    return out


_MIXAMO_HALF = {
    "pelvis": "Hips",
    "spine1": "Spine",
    "spine2": "Spine1",
    "spine3": "Spine2",
    "neck": "Neck",
    "head": "Head",
    "{s}_collar": "{s}Shoulder",
    "{s}_shoulder": "{s}Arm",
    "{s}_elbow": "{s}ForeArm",
    "{s}_wrist": "{s}Hand",
    "{s}_hip": "{s}UpLeg",
    "{s}_knee": "{s}Leg",
    "{s}_ankle": "{s}Foot",
    "{s}_foot": "{s}ToeBase",
}

RIG_TABLES: dict[str, dict[str, str]] = {
    # CMU's own BVH conversion as shipped in the salsa set (Poser-style names).
    "cmu_bvh": _sided(
        {
            "pelvis": "hip",
            "spine1": "abdomen",
            "spine2": "chest",
            "neck": "neck",
            "head": "head",
            "{s}_collar": "{s}Collar",
            "{s}_shoulder": "{s}Shldr",
            "{s}_elbow": "{s}ForeArm",
            "{s}_wrist": "{s}Hand",
            "{s}_hip": "{s}Thigh",
            "{s}_knee": "{s}Shin",
            "{s}_ankle": "{s}Foot",
            "{s}_foot": "{s}Foot_end",
        },
        "l",
        "r",
    ),
    # CMU Acclaim ASF/AMC bone names (joints at bone starts).
    "cmu_asf": _sided(
        {
            "pelvis": "root",
            "spine1": "lowerback",
            "spine2": "upperback",
            "spine3": "thorax",
            "neck": "lowerneck",
            "head": "head",
            "{s}_collar": "{s}clavicle",
            "{s}_shoulder": "{s}humerus",
            "{s}_elbow": "{s}radius",
            "{s}_wrist": "{s}wrist",
            "{s}_hip": "{s}femur",
            "{s}_knee": "{s}tibia",
            "{s}_ankle": "{s}foot",
            "{s}_foot": "{s}toes",
        },
        "l",
        "r",
    ),
    # Mixamo (names after the 'mixamorig:' prefix is removed).
    "mixamo": _sided(_MIXAMO_HALF, "Left", "Right"),
    # The cgspeed / bvhacker conversion of the CMU database (root 'Hips', 'LHipJoint'): Mixamo's limb
    # names, its own spine.
    "cmu_cgspeed": _sided(
        {**_MIXAMO_HALF, "spine1": "LowerBack", "spine2": "Spine", "spine3": "Spine1"}, "Left", "Right"
    ),
    # SMPL joint names, and PC-Dance's own canonical names (a BVH this add-on exported).
    "smpl": _sided(
        {
            "pelvis": "pelvis",
            "spine1": "spine1",
            "spine2": "spine2",
            "spine3": "spine3",
            "neck": "neck",
            "head": "head",
            "{s}_collar": "{s}_collar",
            "{s}_shoulder": "{s}_shoulder",
            "{s}_elbow": "{s}_elbow",
            "{s}_wrist": "{s}_wrist",
            "{s}_hip": "{s}_hip",
            "{s}_knee": "{s}_knee",
            "{s}_ankle": "{s}_ankle",
            "{s}_foot": "{s}_foot",
        },
        "left",
        "right",
    ),
    # SMPL-like rigs with short side prefixes (Pelvis, L_Hip, R_Knee, ...).
    "smpl_short": _sided(
        {
            "pelvis": "Pelvis",
            "spine1": "Spine1",
            "spine2": "Spine2",
            "spine3": "Spine3",
            "neck": "Neck",
            "head": "Head",
            "{s}_collar": "{s}_Collar",
            "{s}_shoulder": "{s}_Shoulder",
            "{s}_elbow": "{s}_Elbow",
            "{s}_wrist": "{s}_Wrist",
            "{s}_hip": "{s}_Hip",
            "{s}_knee": "{s}_Knee",
            "{s}_ankle": "{s}_Ankle",
            "{s}_foot": "{s}_Foot",
        },
        "L",
        "R",
    ),
    # MikuMikuDance models as mmd_tools imports them (Japanese names). 'センター' (centre) is the
    # parent of both the upper and the lower body, so it plays the pelvis.
    "mmd": _sided(
        {
            "pelvis": "センター",
            "spine1": "上半身",
            "spine2": "上半身2",
            "spine3": "上半身3",
            "neck": "首",
            "head": "頭",
            "{s}_collar": "{s}肩",
            "{s}_shoulder": "{s}腕",
            "{s}_elbow": "{s}ひじ",
            "{s}_wrist": "{s}手首",
            "{s}_hip": "{s}足",
            "{s}_knee": "{s}ひざ",
            "{s}_ankle": "{s}足首",
            "{s}_foot": "{s}つま先",
        },
        "左",
        "右",
    ),
    # The same with mmd_tools' English translation of the names.
    "mmd_english": _sided(
        {
            "pelvis": "center",
            "spine1": "upper body",
            "spine2": "upper body2",
            "spine3": "upper body3",
            "neck": "neck",
            "head": "head",
            "{s}_collar": "shoulder_{s}",
            "{s}_shoulder": "arm_{s}",
            "{s}_elbow": "elbow_{s}",
            "{s}_wrist": "wrist_{s}",
            "{s}_hip": "leg_{s}",
            "{s}_knee": "knee_{s}",
            "{s}_ankle": "ankle_{s}",
            "{s}_foot": "toe_{s}",
        },
        "L",
        "R",
    ),
    # Rigify's deform bones (a generated rig, or one exported with only its DEF- bones).
    "rigify": _sided(
        {
            "pelvis": "DEF-spine",
            "spine1": "DEF-spine.001",
            "spine2": "DEF-spine.002",
            "spine3": "DEF-spine.003",
            "neck": "DEF-spine.004",
            "head": "DEF-spine.006",
            "{s}_collar": "DEF-shoulder.{s}",
            "{s}_shoulder": "DEF-upper_arm.{s}",
            "{s}_elbow": "DEF-forearm.{s}",
            "{s}_wrist": "DEF-hand.{s}",
            "{s}_hip": "DEF-thigh.{s}",
            "{s}_knee": "DEF-shin.{s}",
            "{s}_ankle": "DEF-foot.{s}",
            "{s}_foot": "DEF-toe.{s}",
        },
        "L",
        "R",
    ),
    # The Unreal Engine 5 mannequin (Manny, Quinn and the MetaHuman body): five spine bones, two neck
    # bones; the canonical spine takes every other one.
    "ue5_mannequin": _sided(
        {
            "pelvis": "pelvis",
            "spine1": "spine_01",
            "spine2": "spine_03",
            "spine3": "spine_05",
            "neck": "neck_01",
            "head": "head",
            "{s}_collar": "clavicle_{s}",
            "{s}_shoulder": "upperarm_{s}",
            "{s}_elbow": "lowerarm_{s}",
            "{s}_wrist": "hand_{s}",
            "{s}_hip": "thigh_{s}",
            "{s}_knee": "calf_{s}",
            "{s}_ankle": "foot_{s}",
            "{s}_foot": "ball_{s}",
        },
        "l",
        "r",
    ),
    # Auto-Rig Pro's deform bones ('.x' for the middle, '.l'/'.r' for the sides); its controls
    # ('c_' bones) drive them by constraints.
    "auto_rig_pro": _sided(
        {
            "pelvis": "root.x",
            "spine1": "spine_01.x",
            "spine2": "spine_02.x",
            "spine3": "spine_03.x",
            "neck": "neck.x",
            "head": "head.x",
            "{s}_collar": "shoulder.{s}",
            "{s}_shoulder": "arm_stretch.{s}",
            "{s}_elbow": "forearm_stretch.{s}",
            "{s}_wrist": "hand.{s}",
            "{s}_hip": "thigh_stretch.{s}",
            "{s}_knee": "leg_stretch.{s}",
            "{s}_ankle": "foot.{s}",
            "{s}_foot": "toes_01.{s}",
        },
        "l",
        "r",
    ),
    # VRM humanoids named by the VRM specification's humanoid bones (as UniVRM and the VRM add-on
    # export them).
    "vrm": _sided(
        {
            "pelvis": "hips",
            "spine1": "spine",
            "spine2": "chest",
            "spine3": "upperChest",
            "neck": "neck",
            "head": "head",
            "{s}_collar": "{s}Shoulder",
            "{s}_shoulder": "{s}UpperArm",
            "{s}_elbow": "{s}LowerArm",
            "{s}_wrist": "{s}Hand",
            "{s}_hip": "{s}UpperLeg",
            "{s}_knee": "{s}LowerLeg",
            "{s}_ankle": "{s}Foot",
            "{s}_foot": "{s}Toes",
        },
        "left",
        "right",
    ),
    # VRoid Studio's VRM models (J_Bip_C_ for the middle, J_Bip_L_/J_Bip_R_ for the sides).
    "vroid": _sided(
        {
            "pelvis": "J_Bip_C_Hips",
            "spine1": "J_Bip_C_Spine",
            "spine2": "J_Bip_C_Chest",
            "spine3": "J_Bip_C_UpperChest",
            "neck": "J_Bip_C_Neck",
            "head": "J_Bip_C_Head",
            "{s}_collar": "J_Bip_{s}_Shoulder",
            "{s}_shoulder": "J_Bip_{s}_UpperArm",
            "{s}_elbow": "J_Bip_{s}_LowerArm",
            "{s}_wrist": "J_Bip_{s}_Hand",
            "{s}_hip": "J_Bip_{s}_UpperLeg",
            "{s}_knee": "J_Bip_{s}_LowerLeg",
            "{s}_ankle": "J_Bip_{s}_Foot",
            "{s}_foot": "J_Bip_{s}_ToeBase",
        },
        "L",
        "R",
    ),
}
# The Unreal Engine 4 mannequin: three spine bones, one neck bone, otherwise UE5's names.
RIG_TABLES["ue4_mannequin"] = {
    **RIG_TABLES["ue5_mannequin"],
    "spine1": "spine_01",
    "spine2": "spine_02",
    "spine3": "spine_03",
}
# A generated Rigify rig animates through its FK controls: its DEF- bones follow them by constraints,
# so keys on DEF- bones would do nothing. The torso control carries the pelvis; the FK spine's hip
# bones hang the other way (spine_fk below spine_fk.001) and stay unkeyed; the shoulder controls
# move the arms by constraint, not by parenting, so the collars are left to their rest.
RIG_TABLES["rigify_fk"] = _sided(
    {
        "pelvis": "torso",
        "spine1": "spine_fk.002",
        "spine2": "spine_fk.003",
        "neck": "neck",
        "head": "head",
        "{s}_shoulder": "upper_arm_fk.{s}",
        "{s}_elbow": "forearm_fk.{s}",
        "{s}_wrist": "hand_fk.{s}",
        "{s}_hip": "thigh_fk.{s}",
        "{s}_knee": "shin_fk.{s}",
        "{s}_ankle": "foot_fk.{s}",
        "{s}_foot": "toe_fk.{s}",
    },
    "L",
    "R",
)
RIG_TABLES["pcdance"] = {name: name for name in JOINT_NAMES}


def normalise_name(name: str) -> str:
    """Lower case, namespace prefix ('mixamorig:', 'Armature|') and separators removed."""
    name = re.split(r"[:|]", name)[-1]
    return re.sub(r"[\s_.\-]", "", name).lower()


def detect_mapping(source_names: list[str], path: str = "", parents=None) -> tuple[str, dict[str, str]]:
    """Pick the table that maps most essential joints onto ``source_names``.

    Returns (table name, {canonical joint: source joint name as spelled in the source}). When no
    table maps every essential joint and the hierarchy (``parents``) is given, the joints are
    matched by spelling and checked by shape (``joint_matcher``), reported as that. Raises
    InputFileError when neither works, naming what is missing or the candidates in doubt.
    """
    by_norm = {}
    for name in source_names:
        by_norm.setdefault(normalise_name(name), name)
    best = None
    for rig, table in RIG_TABLES.items():
        mapping = {c: by_norm[normalise_name(s)] for c, s in table.items() if normalise_name(s) in by_norm}
        # Ties (tables that differ only in case) go to the table spelt exactly as the rig is.
        exact = sum(table[c] == b for c, b in mapping.items())
        score = (sum(c in mapping for c in ESSENTIAL_JOINTS), len(mapping), exact)
        if best is None or score > best[0]:
            best = (score, rig, mapping)
    (n_essential, _, _), rig, mapping = best
    fk = RIG_TABLES["rigify_fk"]
    controls = {c: by_norm[normalise_name(s)] for c, s in fk.items() if normalise_name(s) in by_norm}
    if rig == "rigify" and all(c in controls for c in ESSENTIAL_JOINTS):
        # A generated Rigify rig has both: its controls move it, its DEF- bones only follow.
        rig, mapping = "rigify_fk", controls
    missing = [c for c in ESSENTIAL_JOINTS if c not in mapping]
    if missing and parents is not None:
        from .joint_matcher import MATCHED, match_joints

        matched = match_joints(list(source_names), list(parents), path)
        if matched is not None:
            return MATCHED, matched
    if missing:
        if n_essential == 0:
            raise InputFileError(
                path,
                "no joint names this add-on knows (CMU, Mixamo, SMPL, MMD, Rigify, UE4/UE5, Auto-Rig Pro, VRM): "
                "give an explicit joint mapping",
            )
        raise InputFileError(
            path, f"closest rig '{rig}' lacks essential joints {', '.join(missing)}: give an explicit joint mapping"
        )
    return rig, mapping


def check_mapping(
    mapping: dict[str, str], source_names: list[str], path: str = "", setting: str = "joint mapping", owner=None
) -> dict[str, str]:
    """Validate an explicit mapping {canonical joint: source name}; returns it unchanged.

    Names the file (``path``) when a source name is missing; with ``owner`` (e.g. "armature 'Rig'")
    the map is a setting of that owner instead, and every problem is a SettingError on ``setting``.
    """
    for canon, src in mapping.items():
        if canon not in JOINT_NAMES:
            raise SettingError(setting, f"'{canon}' is not a canonical joint (one of {', '.join(JOINT_NAMES)})")
        if src not in source_names:
            if owner:
                raise SettingError(setting, f"{owner} has no bone '{src}' (mapped to '{canon}')")
            raise InputFileError(path, f"the joint mapping names '{src}' for '{canon}', which the file does not have")
    used = {}
    for canon, src in mapping.items():
        if src in used:
            raise SettingError(setting, f"'{src}' is mapped to both '{used[src]}' and '{canon}'")
        used[src] = canon
    missing = [c for c in ESSENTIAL_JOINTS if c not in mapping]
    if missing:
        where = f"{owner}: " if owner else ""
        raise SettingError(setting, f"{where}essential joints not mapped: {', '.join(missing)}")
    return mapping
