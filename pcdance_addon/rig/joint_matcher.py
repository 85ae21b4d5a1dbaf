# SPDX-License-Identifier: GPL-3.0-or-later
"""Joint names found by spelling and checked by shape, for rigs that no name table knows.

Each joint name is cut into words (separators, camelCase, digits; a namespace such as
``mixamorig7:`` dropped). Side words (``L``/``R``, ``Left``/``Right``, a leading ``l``/``r`` as in
Daz's ``lThighBend``) give the side; the rest is looked up in ``ROLES``, the synonyms of each limb
joint (UpLeg, Thigh, UpperLeg; Leg, Calf, Shin, LowerLeg; Arm, UpperArm, Shldr; ForeArm, LowerArm;
...). Twist and helper bones have no role. The hierarchy then decides the rest and checks it all:

- the pelvis is the lowest common ancestor of both hips and the neck, or a joint named pelvis or
  hips just above it (a Biped's thighs hang from its first spine bone);
- the spine is the chain from the pelvis to the neck (its first, middle and last joints play the
  canonical spine1..3), the neck the one named neck nearest the pelvis;
- every limb joint hangs below the one before it on its chain, the legs below the pelvis and not
  the upper spine, the arms below the spine (or the neck bone, as a Biped's) and not the head.

Two joints that could play one canonical joint, or a hierarchy that fails a check, are refused
with the candidates named: nothing is guessed. A non-human rig (eight legs) fails so.
"""

import re

from ..errors import InputFileError

SIDE_WORDS = {"l": "l", "left": "l", "r": "r", "right": "r"}
TIP_WORDS = {"end", "nub", "top", "tip", "twist", "roll"}  # end sites and helpers: never a canonical joint
IGNORED_WORDS = {"bip", "mixamorig", "def", "jnt", "joint", "bone", "b", "ctrl", "j"}
# canonical limb joint (without side) -> the words (joined, lower case) that name it
ROLES = {
    "collar": {"clavicle", "collar", "shoulder"},
    "shoulder": {"upperarm", "arm", "shldr", "shldrbend", "humerus"},
    "elbow": {"forearm", "lowerarm", "elbow", "forearmbend", "radius"},
    "wrist": {"hand", "wrist"},
    "hip": {"upleg", "upperleg", "thigh", "thighbend", "femur"},
    "knee": {"leg", "lowerleg", "calf", "shin", "knee", "tibia"},
    "ankle": {"foot", "ankle"},
    "foot": {"toe", "toes", "toebase", "ball", "toe0"},
}
CENTRE_ROLES = {"pelvis": {"pelvis", "hips", "hip"}, "neck": {"neck"}, "head": {"head"}}
ARM, LEG = ("collar", "shoulder", "elbow", "wrist"), ("hip", "knee", "ankle", "foot")
MATCHED = "matched by name and shape"


def words(name: str) -> list[str]:
    """The words of a joint name, lower case: 'mixamorig7:LeftUpLeg' -> ['left', 'up', 'leg']."""
    name = re.split(r"[:|]", name)[-1]
    parts = re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+", name)
    return [p.lower() for p in parts]


def side_and_role(name: str) -> tuple[str | None, str | None]:
    """(side 'l'/'r' or None, canonical role or None) from a joint's name alone."""
    ws = [w for w in words(name) if w not in IGNORED_WORDS]
    side = None
    for w in ws:
        if w in SIDE_WORDS:
            side = SIDE_WORDS[w]
    rest = [w for w in ws if w not in SIDE_WORDS]
    if not rest or TIP_WORDS & set(rest):
        return side, None
    # Numbers ('spine_01', 'Bip01 L Thigh') do not change the role; 'Toe0' keeps its own.
    key = "".join(rest)
    bare = "".join(w for w in rest if not w.isdigit())
    for role, spellings in CENTRE_ROLES.items():
        # 'neckLower' and 'neck_01' are necks too (the one nearest the pelvis is taken).
        if side is None and (key in spellings or bare in spellings or rest[0] in spellings and role == "neck"):
            return None, role
    for role, spellings in ROLES.items():
        if key in spellings or bare in spellings:
            return side, role
    return side, None


def _ancestors(j: int, parents) -> list[int]:
    out = []
    while j >= 0:
        out.append(j)
        j = parents[j]
    return out


def match_joints(names: list[str], parents: list[int], path: str = "") -> dict[str, str] | None:
    """{canonical joint: source name} for a humanoid hierarchy.

    None when too few names read as body parts (no hips, knees, ankles, shoulders or head on either
    side); InputFileError naming the candidates when two joints could play one canonical joint or the
    hierarchy fails a check.
    """
    candidates: dict[tuple, list[int]] = {}
    for j, name in enumerate(names):
        side, role = side_and_role(name)
        if role in ROLES and side is None:
            continue  # a limb word without a side: a helper, never a limb joint
        if role is not None:
            candidates.setdefault((side, role), []).append(j)

    def refuse(reason: str):
        raise InputFileError(path, f"joint names matched by spelling but {reason}: give an explicit joint mapping")

    def below(child: int, parent: int) -> bool:
        return parent in _ancestors(parents[child], parents)

    picked: dict[str, int] = {}
    for side in ("l", "r"):
        for chain in (LEG, ARM):
            prev = None
            for role in chain:
                found = candidates.get((side, role), [])
                if role == "collar" and found:
                    # 'Shoulder' names the collar only when an upper arm hangs below it; alone it is the upper arm.
                    arms = candidates.get((side, "shoulder"), [])
                    found = [j for j in found if any(below(a, j) for a in arms)] or []
                if prev is not None:
                    found = [j for j in found if below(j, prev)]
                if len(found) > 1:
                    # The nearest below the previous joint when one is the other's ancestor (a Daz bend
                    # and its twist); otherwise two different limbs claim it.
                    chained = [j for j in found if not any(below(j, k) for k in found if k != j)]
                    if len(chained) > 1:
                        refuse(f"{', '.join(repr(names[j]) for j in chained)} could each be the {side}_{role}")
                    found = chained
                if found:
                    picked[f"{side}_{role}"] = found[0]
                    prev = found[0]
    essential = ("l_hip", "r_hip", "l_knee", "r_knee", "l_ankle", "r_ankle", "l_shoulder", "r_shoulder")
    heads = candidates.get((None, "head"), [])
    if any(joint not in picked for joint in essential) or not heads:
        return None  # too little reads as a body: the caller says what no table knew
    necks = candidates.get((None, "neck"), [])
    if len(heads) != 1:
        refuse(f"{', '.join(repr(names[j]) for j in heads)} could each be the head")
    head = heads[0]
    necks = [n for n in necks if n == head or below(head, n)]
    chain_to_head = _ancestors(head, parents)
    neck = min(necks, key=lambda n: -chain_to_head.index(n)) if necks else parents[head]
    # The pelvis: where both legs and the neck meet, or a pelvis-named joint just above that.
    lines = [set(_ancestors(picked[j], parents)) for j in ("l_hip", "r_hip")] + [set(_ancestors(neck, parents))]
    common = set.intersection(*lines)
    if not common:
        refuse("the legs and the neck do not meet in one hierarchy")
    meet = max(common, key=lambda j: len(_ancestors(j, parents)))
    named = [j for j in candidates.get((None, "pelvis"), []) if j in common]
    pelvis = max(named, key=lambda j: len(_ancestors(j, parents))) if named else meet
    spine = [j for j in reversed(_ancestors(parents[neck], parents)) if j not in _ancestors(pelvis, parents)]
    for leg in ("l_hip", "r_hip"):
        if neck in _ancestors(picked[leg], parents) or any(s in _ancestors(picked[leg], parents) for s in spine[1:]):
            refuse(f"'{names[picked[leg]]}' hangs from the spine above its first joint, not below the hips")
    for arm in ("l_shoulder", "r_shoulder"):
        line = _ancestors(picked[arm], parents)
        # A Biped's clavicles hang from its neck bone; below the head is not an arm.
        if head in line:
            refuse(f"'{names[picked[arm]]}' hangs below the head")
        if not any(s in line for s in spine) and neck not in line:
            refuse(f"'{names[picked[arm]]}' does not hang below the spine")
    mapping = {"pelvis": pelvis, "neck": neck, "head": head, **picked}
    if spine:
        mapping["spine1"] = spine[0]
        if len(spine) >= 3:
            mapping["spine2"], mapping["spine3"] = spine[(len(spine) - 1) // 2], spine[-1]
        elif len(spine) == 2:
            mapping["spine2"] = spine[1]
    used = {}
    for canon, j in mapping.items():
        if j in used:
            refuse(f"'{names[j]}' would play both {used[j]} and {canon}")
        used[j] = canon
    return {canon: names[j] for canon, j in mapping.items()}
