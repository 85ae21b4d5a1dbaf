# SPDX-License-Identifier: GPL-3.0-or-later
"""Rig Controls for a generated Rigify rig: the dance on its FK controls, its IK controls, or both.

The dance is always written on the FK controls first (the bone map). For IK, Blender plays that
action frame by frame and the IK controls are keyed where the core (``pcdance_addon/rig/rigify_ik``)
puts them from the evaluated FK bones: the IK feet and hands ride with the FK ones (so they hold the
foot lock's planted feet), the pole targets sit off the knees and elbows. Blender's own evaluation is
read because Rigify's FK chains hang from mechanism bones with constraints that only it evaluates.
"""

import bpy
import numpy as np
from mathutils import Matrix

from .action_writer import add_keyed_groups, rotation_group, thin_keys

CONTROLS = ("FK", "IK", "BOTH")


def check_ik_controls(obj, controls: str) -> None:
    """SettingError when ``controls`` asks for IK keys and ``obj`` lacks Rigify's IK controls."""
    from ..pcdance_addon.errors import SettingError
    from ..pcdance_addon.rig.rigify_ik import missing_ik_bones

    if controls not in CONTROLS:
        raise SettingError("rig controls", f"'{controls}' is not one of {', '.join(CONTROLS)}")
    if controls == "FK":
        return
    missing = missing_ik_bones([b.name for b in obj.data.bones])
    if missing:
        raise SettingError(
            "rig controls",
            f"{controls}: armature '{obj.name}' has no Rigify IK controls ({', '.join(missing[:4])}"
            f"{' and more' if len(missing) > 4 else ''} missing); use FK, or generate the rig with Rigify",
        )


def bake_ik_controls(obj, action, frames: np.ndarray, tolerance=None, keep_frames=()) -> int:
    """Key Rigify's IK controls of ``obj`` in ``action`` (its FK controls already keyed on ``frames``)
    so the IK limbs land where the FK ones are. Returns the keys written. The scene's current frame
    is put back after.

    Two passes over the frames: the first keys the feet, hands and poles; the second the toes, whose
    IK parent is the foot the first pass keyed. The poles are turned on (``pole_vector``), as they
    are keyed. Rigify's IK solver may shorten the chain a little (its stretch) rather than bend it,
    so the IK knees and elbows can sit a little off the FK ones (measured in the Blender tier) while
    the feet and hands land on them.
    """
    from ..pcdance_addon.rig.rigify_ik import RIGIFY_IK_LIMBS, follow, pole_positions

    scene, bones, poses = bpy.context.scene, obj.data.bones, obj.pose.bones
    rest = {b: np.array(bones[b].matrix_local) for limb in RIGIFY_IK_LIMBS for b in limb.bones()}
    n = len(frames)
    location, rotation = {}, {}  # IK control -> [T, 3] local location, [T, 4] rotation (w, x, y, z)
    for limb in RIGIFY_IK_LIMBS:
        for _fk, ik in limb.followers:
            location[ik], rotation[ik] = np.empty((n, 3)), np.empty((n, 4))
        location[limb.pole] = np.empty((n, 3))

    def key_follower(k, fk, ik):
        local = _local(obj, ik, follow(np.array(poses[fk].matrix), rest[fk], rest[ik]))
        location[ik][k], rotation[ik][k] = local.to_translation(), local.to_quaternion()

    def key_pole(k, limb, where):
        want = rest[limb.pole].copy()
        want[:3, 3] = where
        location[limb.pole][k] = _local(obj, limb.pole, want).to_translation()

    # The poles steer the IK knees and elbows (keyed below).
    for limb in RIGIFY_IK_LIMBS:
        if poses[limb.switch].get("pole_vector") is not None:
            poses[limb.switch]["pole_vector"] = True
    obj.update_tag()
    back = scene.frame_current
    try:
        for k, frame in enumerate(frames):
            scene.frame_set(int(frame))
            for limb in RIGIFY_IK_LIMBS:
                chain = np.array([np.array(poses[b].matrix) for b in limb.fk_chain])
                rest_chain = np.array([rest[b] for b in limb.fk_chain])
                pole = pole_positions(
                    chain[None, :, :3, 3], rest_chain[:, :3, 3], chain[None, 0, :3, :3], rest_chain[0, :3, :3],
                    rest[limb.pole][:3, 3],
                )[0]  # fmt: skip
                key_pole(k, limb, pole)
                key_follower(k, *limb.followers[0])
        first = [ik for limb in RIGIFY_IK_LIMBS for ik in (limb.followers[0][1], limb.pole)]
        groups, quats = _groups(obj, first, location, rotation)
        curves = add_keyed_groups(action, frames, groups)
        obj.update_tag()  # the feet's new curves play in the second pass
        for k, frame in enumerate(frames):
            scene.frame_set(int(frame))
            for limb in RIGIFY_IK_LIMBS:
                for fk, ik in limb.followers[1:]:
                    key_follower(k, fk, ik)
    finally:
        scene.frame_set(back)
    rest_groups, rest_quats = _groups(obj, [ik for limb in RIGIFY_IK_LIMBS for _fk, ik in limb.followers[1:]],
                                      location, rotation)  # fmt: skip
    curves += add_keyed_groups(action, frames, rest_groups)
    quats.update({len(groups) + k: q for k, q in rest_quats.items()})
    groups += rest_groups
    if tolerance is not None:
        thin_keys(obj, groups, curves, frames, tolerance, keep_frames, quats)
    for bone in rotation:
        if poses[bone].rotation_mode == "AXIS_ANGLE":
            poses[bone].rotation_mode = "QUATERNION"
    return sum(len(fc.keyframe_points) for fcs in curves for fc in fcs)


def _groups(obj, controls, location, rotation):
    """The (group, data path, values) of ``controls``' keys, and {group index: rotations [T, 4]}."""
    from ..pcdance_addon.rig.rig_pose import sign_continuous

    groups, quats = [], {}
    for bone in controls:
        groups.append((bone, f'pose.bones["{bone}"].location', location[bone]))
        if bone in rotation:
            q = sign_continuous(rotation[bone])
            quats[len(groups)] = q
            groups.append(rotation_group(obj, bone, q))
    return groups, quats


def _set_values(fcurves, values: np.ndarray) -> None:
    """New values [T, C] for F-curves keyed on every frame, one column each."""
    for c, fc in enumerate(fcurves):
        co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
        fc.keyframe_points.foreach_get("co", co)
        co[1::2] = values[:, c]
        fc.keyframe_points.foreach_set("co", co)
        fc.update()


def _local(obj, bone: str, pose_matrix: np.ndarray) -> Matrix:
    """The local (channel) matrix that puts ``bone`` at armature-space ``pose_matrix``, its parent as
    Blender has just evaluated it."""
    return obj.convert_space(
        pose_bone=obj.pose.bones[bone], matrix=Matrix(pose_matrix.tolist()), from_space="POSE", to_space="LOCAL"
    )


def set_switches(obj, controls: str) -> str:
    """Set Rigify's IK/FK switches for the keys ``controls`` wrote; returns what was set, for the report.

    FK: every limb plays FK (IK_FK 1). IK: every limb plays IK (IK_FK 0). Both: the switches left as
    the user set them, since either plays the dance. (The IK bake has turned the poles on.)
    """
    from ..pcdance_addon.rig.rigify_ik import RIGIFY_IK_LIMBS

    switches = [obj.pose.bones[limb.switch] for limb in RIGIFY_IK_LIMBS if limb.switch in obj.pose.bones]
    switches = [pb for pb in switches if pb.get("IK_FK") is not None]
    if not switches:
        return ""
    if controls == "FK":
        for pb in switches:
            pb["IK_FK"] = 1.0
        return "Rigify arms and legs switched to FK"
    if controls == "IK":
        for pb in switches:
            pb["IK_FK"] = 0.0
        return "Rigify arms and legs keyed on their IK controls (poles on) and switched to IK"
    playing = sorted({"FK" if pb["IK_FK"] > 0.5 else "IK" for pb in switches})
    return f"Rigify arms and legs keyed on FK and IK controls (poles on), switches left at {' and '.join(playing)}"
