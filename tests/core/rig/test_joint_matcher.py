# SPDX-License-Identifier: GPL-3.0-or-later
"""Joint names found by spelling and checked by shape: each family built from its joint names and
hierarchy alone, mapped or refused with the candidates named."""

import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.rig.joint_maps import detect_mapping
from pcdance_addon.rig.joint_matcher import MATCHED, side_and_role


def _tree(edges):
    """names, parents from [(name, parent name or None)] listed parents first."""
    names = [n for n, _ in edges]
    return names, [names.index(p) if p else -1 for _, p in edges]


def _limbs(spine_top, pattern, arm, leg, pelvis, extra=()):
    """Both sides' arm chain under ``spine_top`` and leg chain under ``pelvis``; ``pattern`` spells a side."""
    edges = []
    for side in ("L", "R"):
        parent = spine_top
        for part in arm:
            edges.append((pattern(side, part), parent))
            parent = pattern(side, part)
        parent = pelvis
        for part in leg:
            edges.append((pattern(side, part), parent))
            parent = pattern(side, part)
        for name, under in extra:
            edges.append((pattern(side, name), pattern(side, under)))
    return edges


def _expect(prefix_map, pattern, arm, leg, arm_roles=("collar", "shoulder", "elbow", "wrist"),
            leg_roles=("hip", "knee", "ankle", "foot")):  # fmt: skip
    out = dict(prefix_map)
    for side, s in (("L", "l"), ("R", "r")):
        out.update({f"{s}_{r}": pattern(side, p) for r, p in zip(arm_roles, arm, strict=True)})
        out.update({f"{s}_{r}": pattern(side, p) for r, p in zip(leg_roles, leg, strict=True)})
    return out


def family(kind):
    if kind == "dance_dataset":  # the public dance dataset of the issue: six channels, a dummy root
        p = lambda s, n: f"{n}_{s}"  # noqa: E731
        arm, leg = ["Shoulder", "UpperArm", "LowerArm", "Hand"], ["UpperLeg", "LowerLeg", "Foot", "Toes"]
        edges = [("joint_Root", None), ("Hips", "joint_Root"), ("Spine", "Hips"), ("Chest", "Spine"),
                 ("Neck", "Chest"), ("Head", "Neck"), *_limbs("Chest", p, arm, leg, "Hips")]  # fmt: skip
        centre = {"pelvis": "Hips", "spine1": "Spine", "spine2": "Chest", "neck": "Neck", "head": "Head"}
    elif kind == "unreal":
        p = lambda s, n: f"{n}_{s.lower()}"  # noqa: E731
        arm, leg = ["clavicle", "upperarm", "lowerarm", "hand"], ["thigh", "calf", "foot", "ball"]
        spines = [f"spine_0{k}" for k in range(1, 6)]
        edges = [("root", None), ("pelvis", "root")] + [
            (s, q) for s, q in zip(spines, ["pelvis", *spines[:-1]], strict=True)
        ]
        edges += [("neck_01", "spine_05"), ("head", "neck_01"), *_limbs("spine_05", p, arm, leg, "pelvis",
                  extra=[("upperarm_twist_01", "upperarm"), ("calf_twist_01", "calf")])]  # fmt: skip
        edges += [("ik_foot_root", "root"), ("ik_foot_l", "ik_foot_root")]
        centre = {"pelvis": "pelvis", "spine1": "spine_01", "spine2": "spine_03", "spine3": "spine_05",
                  "neck": "neck_01", "head": "head"}  # fmt: skip
    elif kind == "biped":  # 3ds Max: thighs hang from the first spine bone, clavicles from the neck
        p = lambda s, n: f"Bip01 {s} {n}"  # noqa: E731
        arm, leg = ["Clavicle", "UpperArm", "Forearm", "Hand"], ["Thigh", "Calf", "Foot", "Toe0"]
        edges = [("Bip01", None), ("Bip01 Pelvis", "Bip01"), ("Bip01 Spine", "Bip01 Pelvis"),
                 ("Bip01 Spine1", "Bip01 Spine"), ("Bip01 Spine2", "Bip01 Spine1"), ("Bip01 Neck", "Bip01 Spine2"),
                 ("Bip01 Head", "Bip01 Neck"), *_limbs("Bip01 Neck", p, arm, leg, "Bip01 Spine")]  # fmt: skip
        centre = {"pelvis": "Bip01 Pelvis", "spine1": "Bip01 Spine", "spine2": "Bip01 Spine1",
                  "spine3": "Bip01 Spine2", "neck": "Bip01 Neck", "head": "Bip01 Head"}  # fmt: skip
    elif kind == "daz":  # Genesis: bend and twist bones, the legs under a 'pelvis' below the 'hip'
        p = lambda s, n: f"{s.lower()}{n}"  # noqa: E731
        arm = ["Collar", "ShldrBend", "ShldrTwist", "ForearmBend", "ForearmTwist", "Hand"]
        leg = ["ThighBend", "ThighTwist", "Shin", "Foot", "Metatarsals", "Toe"]
        spine = ["abdomenLower", "abdomenUpper", "chestLower", "chestUpper"]
        edges = [("hip", None), ("pelvis", "hip")] + [(s, q) for s, q in zip(spine, ["hip", *spine[:-1]], strict=True)]
        edges += [("neckLower", "chestUpper"), ("neckUpper", "neckLower"), ("head", "neckUpper"),
                  *_limbs("chestUpper", p, arm, leg, "pelvis")]  # fmt: skip
        centre = {"pelvis": "hip", "spine1": "abdomenLower", "spine2": "abdomenUpper", "spine3": "chestUpper",
                  "neck": "neckLower", "head": "head"}  # fmt: skip
        return _tree(edges), _expect(centre, p, ["Collar", "ShldrBend", "ForearmBend", "Hand"],
                                     ["ThighBend", "Shin", "Foot", "Toe"])  # fmt: skip
    elif kind == "xsens":
        p = lambda s, n: f"{'Left' if s == 'L' else 'Right'}{n}"  # noqa: E731
        arm, leg = ["Shoulder", "UpperArm", "ForeArm", "Hand"], ["UpperLeg", "LowerLeg", "Foot", "Toe"]
        spine = ["L5", "L3", "T12", "T8"]
        edges = [("Pelvis", None)] + [(s, q) for s, q in zip(spine, ["Pelvis", *spine[:-1]], strict=True)]
        edges += [("Neck", "T8"), ("Head", "Neck"), *_limbs("T8", p, arm, leg, "Pelvis")]
        centre = {"pelvis": "Pelvis", "spine1": "L5", "spine2": "L3", "spine3": "T8", "neck": "Neck", "head": "Head"}
    elif kind == "rokoko":
        p = lambda s, n: f"{'Left' if s == 'L' else 'Right'}{n}"  # noqa: E731
        arm, leg = ["Shoulder", "Arm", "ForeArm", "Hand"], ["Thigh", "Shin", "Foot", "Toe"]
        spine = ["Spine1", "Spine2", "Spine3", "Spine4"]
        edges = [("Hips", None)] + [(s, q) for s, q in zip(spine, ["Hips", *spine[:-1]], strict=True)]
        edges += [("Neck", "Spine4"), ("Head", "Neck"), *_limbs("Spine4", p, arm, leg, "Hips")]
        centre = {"pelvis": "Hips", "spine1": "Spine1", "spine2": "Spine2", "spine3": "Spine4", "neck": "Neck",
                  "head": "Head"}  # fmt: skip
    return _tree(edges), _expect(centre, p, arm, leg)


@pytest.mark.parametrize("kind", ["dance_dataset", "unreal", "biped", "daz", "xsens", "rokoko"])
def test_each_family_is_mapped_by_spelling_and_shape_and_says_so(kind):
    (names, parents), want = family(kind)
    rig, mapping = detect_mapping(names, f"{kind}.bvh", parents)
    # The UE5 mannequin has a name table now: it maps the same joints as the matcher did.
    assert rig == ("ue5_mannequin" if kind == "unreal" else MATCHED) and mapping == want


@pytest.mark.parametrize("prefix", ["mixamorig7:", "mixamorig:", ""])
def test_mixamo_with_any_namespace_is_the_mixamo_table(prefix):
    names = [f"{prefix}{n}" for n in ("Hips", "Spine", "Spine1", "Spine2", "Neck", "Head")]
    for side in ("Left", "Right"):
        names += [
            f"{prefix}{side}{n}" for n in ("Shoulder", "Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase")
        ]
    rig, mapping = detect_mapping(names, "mixamo.fbx", [-1] * len(names))
    assert rig == "mixamo" and mapping["l_knee"] == f"{prefix}LeftLeg"


def test_a_crab_is_refused_not_guessed():
    edges = [("body", None), ("head", "body")]
    for side in ("l", "r"):
        for k in range(1, 5):
            edges += [(f"leg{k}_{side}", "body"), (f"leg{k}_foot_{side}", f"leg{k}_{side}")]
        edges += [(f"claw_{side}", "body")]
    names, parents = _tree(edges)
    with pytest.raises(InputFileError, match="no joint names this add-on knows|could each be"):
        detect_mapping(names, "crab.bvh", parents)


def test_two_joints_that_could_play_one_are_both_named():
    (names, parents), _ = family("dance_dataset")
    names, parents = names + ["hand.L"], parents + [names.index("LowerArm_L")]  # a second left hand
    with pytest.raises(InputFileError, match="'Hand_L', 'hand.L' could each be the l_wrist"):
        detect_mapping(names, "doubled.bvh", parents)


def test_legs_hanging_from_the_chest_fail_the_shape_check():
    (names, parents), _ = family("dance_dataset")
    parents[names.index("UpperLeg_L")] = names.index("Chest")
    with pytest.raises(InputFileError, match="'UpperLeg_L' hangs from the spine"):
        detect_mapping(names, "odd.bvh", parents)


@pytest.mark.parametrize(
    "name, side, role",
    [("lThighBend", "l", "hip"), ("RightUpperLeg", "r", "hip"), ("Bip01 L Calf", "l", "knee"), ("thigh_l", "l", "hip"),
     ("UpperArm_L", "l", "shoulder"), ("DEF-forearm.R", "r", "elbow"), ("mixamorig7:LeftToeBase", "l", "foot"),
     ("lShldrTwist", "l", None), ("Head_end", None, None), ("neckLower", None, "neck"), ("L5", "l", None)],
)  # fmt: skip
def test_side_and_role_from_the_name(name, side, role):
    assert side_and_role(name) == (side, role)
