# SPDX-License-Identifier: GPL-3.0-or-later
"""The armature side of retargeting: its rest pose for the core, and its bone map, stored on the object.

The bone map lives on the armature object (``object.pcdance_bone_map``: canonical joint -> bone
name), so it is saved with the rig. An empty map is detected from the bone names when first needed.
"""

import numpy as np


class RigError(Exception):
    """The armature cannot take a dance as it is; the message says why and what to do."""


def target_rig(obj):
    """The core's TargetRig of ``obj``'s rest pose (armature space)."""
    from ..pcdance_addon.rig.retarget import TargetRig

    bones = list(obj.data.bones)
    names = [b.name for b in bones]
    index = {n: k for k, n in enumerate(names)}
    return TargetRig(
        name=obj.name,
        bone_names=names,
        parents=[index[b.parent.name] if b.parent else -1 for b in bones],
        rest_heads=np.array([np.array(b.head_local) for b in bones]),
        rest_rots=np.array([np.array(b.matrix_local.to_3x3()) for b in bones]),
    )


def check_transform(obj) -> None:
    """Refuse an armature whose world transform scales unevenly: bone directions would shear."""
    scale = np.array(obj.matrix_world.to_scale())
    if np.ptp(np.abs(scale)) > 1e-4 * np.abs(scale).max() or (scale < 0).any():
        values = ", ".join(f"{v:g}" for v in scale)
        raise RigError(f"'{obj.name}' has non-uniform or negative scale ({values}): apply the scale (Ctrl+A) first")


def stored_map(obj) -> dict:
    return {item.name: item.bone for item in obj.pcdance_bone_map if item.bone}


def store_map(obj, mapping: dict) -> None:
    from ..pcdance_addon.motion.skeleton import JOINT_NAMES

    obj.pcdance_bone_map.clear()
    for joint in JOINT_NAMES:
        item = obj.pcdance_bone_map.add()
        item.name = joint
        item.bone = mapping.get(joint, "")


def detect_and_store(obj) -> str:
    """Detect ``obj``'s bone map from its names and store it; returns the rig family found."""
    from ..pcdance_addon.errors import SettingError
    from ..pcdance_addon.rig.retarget import detect_bone_map

    try:
        family, mapping = detect_bone_map(target_rig(obj))
    except SettingError as exc:
        raise RigError(str(exc)) from None
    store_map(obj, mapping)
    return family


def binding_for(obj, mapping: dict | None = None):
    """The checked core Binding of ``obj`` with ``mapping`` (default: its stored map, detected if empty)."""
    from ..pcdance_addon.errors import SettingError
    from ..pcdance_addon.rig.retarget import bind

    if obj is None or obj.type != "ARMATURE":
        raise RigError("Select an armature to dance (or use Create Dancer)")
    check_transform(obj)
    if mapping is None:
        if not stored_map(obj):
            detect_and_store(obj)
        mapping = stored_map(obj)
    try:
        return bind(target_rig(obj), mapping)
    except SettingError as exc:
        raise RigError(str(exc)) from None


def constrained_bones(obj, binding) -> list[str]:
    """Mapped bones whose constraints (IK, copy rotation...) would override the keys written to them."""
    names = set(binding.mapping.values())
    return [pb.name for pb in obj.pose.bones if pb.name in names and any(c.enabled for c in pb.constraints)]


def anchor_to_canonical(binding, anchor) -> np.ndarray:
    """An anchor stored on the rig (bone rotations by name) as canonical local rotations [22, 3, 3]."""
    from ..pcdance_addon.rig.retarget import pose_to_canonical

    return pose_to_canonical(binding, {b.name: tuple(b.rotation) for b in anchor.bones})


def load_map_file(path, obj) -> dict:
    """A bone-map preset file ({canonical joint: bone name}) checked against ``obj``."""
    from ..pcdance_addon.errors import InputFileError
    from ..pcdance_addon.files import read_json

    data = read_json(path, "bone map file")
    if not isinstance(data, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
        raise InputFileError(path, 'a bone map must be an object {"canonical joint": "bone name"}')
    mapping = {k: v for k, v in data.items() if v}
    binding_for(obj, mapping)  # raises with the problem named
    return mapping
