# SPDX-License-Identifier: GPL-3.0-or-later
"""Canonical skeleton <-> Blender armature: create the dancer, write a motion into a new action, read poses.

Keys are written the fast way: F-curves filled with ``keyframe_points.add`` and ``foreach_set``.
On Blender 4.4+ they go in a slotted action (one layer, one keyframe strip, its channelbag); on
4.2 LTS and 4.3, whose actions have no slots, straight into ``action.fcurves``.
The retargeting maths (canonical motion -> this rig's pose bones) is the core's (``retarget``).
"""

import bpy
import numpy as np

from ..pcdance_addon.rig.rig_pose import BLENDER_AXES
from .takes import keep_previous_action

BONE_TIP = 0.08  # m: length of the leaf bones (head, wrists, toes), which have no child joint


def create_dancer(context, names, parents, offsets, rest_height: float, name: str = "PC-Dance Dancer"):
    """Add an armature of the canonical skeleton (T-pose, pelvis ``rest_height`` above the floor)."""
    data = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, data)
    context.collection.objects.link(obj)
    for other in context.view_layer.objects.selected:
        other.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj
    heads = np.zeros((len(names), 3))
    heads[0] = [0.0, rest_height, 0.0]
    for j in range(1, len(names)):
        heads[j] = heads[parents[j]] + offsets[j]
    children = {j: [k for k, p in enumerate(parents) if p == j] for j in range(len(names))}
    bpy.ops.object.mode_set(mode="EDIT")
    bones = {}
    for j, bone_name in enumerate(names):
        bone = data.edit_bones.new(bone_name)
        bone.head = BLENDER_AXES @ heads[j]
        kids = children[j]
        if kids:
            # The child along the body's main line, so spine and limb bones point along themselves.
            tail = heads[kids[0]] if len(kids) == 1 else heads[j] + _main_child_offset(kids, offsets)
        else:
            tail = heads[j] + _leaf_direction(j, parents, heads) * BONE_TIP
        bone.tail = BLENDER_AXES @ tail
        bone.roll = 0.0
        if parents[j] >= 0:
            bone.parent = bones[parents[j]]
        bones[j] = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in obj.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
    return obj


def _main_child_offset(kids, offsets):
    # A branching joint (pelvis, chest) points at the child above it: the spine.
    up = max(kids, key=lambda k: offsets[k][1])
    return offsets[up]


def _leaf_direction(j, parents, heads):
    d = heads[j] - heads[parents[j]]
    return d / max(np.linalg.norm(d), 1e-9)


EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def write_action(
    obj,
    motion,
    fps_scene: float,
    name: str,
    binding,
    frame_start: int = 1,
    tolerance=None,
    keep_frames=(),
    root_motion: str = "TRAVEL",
):
    """Write a canonical motion onto ``obj`` through ``binding`` (its bone map) in a new action.

    The motion is resampled to the scene's frame rate. The mapped bones and the bones above them get
    rotation keys, the root bone its location. Each bone keeps its rotation mode: a quaternion bone
    gets quaternion curves, an Euler bone Euler curves in its own order, each frame's angles the
    ones nearest the frame before (Blender's own discontinuity filter, ``to_euler`` with a
    compatible Euler); an axis-angle bone is switched to quaternions (returned in ``switched``).
    Without a ``tolerance`` every scene frame gets a LINEAR key; with one (a ``KeyTolerance``, Key
    Reduction) each bone keeps the Bezier keys that stay within it (rig/key_reduction.py), and every
    frame in ``keep_frames`` (0 = the first frame written: the beats, the anchors) on every curve.
    ``root_motion``: TRAVEL as danced, IN_PLACE without ground travel or turning, ROOT_BONE with them
    on the rig's top bone above the pelvis (rig/root_bone.py; SettingError where there is none).
    The previous action stays in ``bpy.data`` (a take by its take, the user's own with a fake user,
    scene/takes.py), so nothing the user had is lost.
    Returns (action, the core's RetargetedMotion, keys written, bones switched to quaternions).
    """
    from ..pcdance_addon.motion.root_motion import in_place
    from ..pcdance_addon.rig.retarget import retarget
    from ..pcdance_addon.rig.root_bone import root_bone, root_bone_travel

    motion = motion.resampled(fps_scene)
    danced = motion
    if root_motion == "ROOT_BONE":
        root_bone(binding)  # a rig without one is refused before anything is written
    if root_motion in ("IN_PLACE", "ROOT_BONE"):
        motion = in_place(motion)
    out = retarget(binding, motion.local_rot, motion.root_pos)
    extra = []
    if root_motion == "ROOT_BONE":
        pivot = out.positions[0, int(binding.bone_of[0])]
        top, location, turn = root_bone_travel(binding, danced, pivot)
        top_name = binding.rig.bone_names[top]
        if top_name in out.bones:
            out.quats[:, out.bones.index(top_name)] = turn
        else:
            out.bones.append(top_name)
            out.quats = np.concatenate([out.quats, turn[:, None]], axis=1)
        extra.append((top_name, f'pose.bones["{top_name}"].location', location))
    frames = frame_start + np.arange(motion.n_frames, dtype=np.float64)
    groups = [rotation_group(obj, bone, out.quats[:, k]) for k, bone in enumerate(out.bones)]
    switched = [bone for bone in out.bones if obj.pose.bones[bone].rotation_mode not in ("QUATERNION", *EULER_ORDERS)]
    quats = dict(enumerate(out.quats.transpose(1, 0, 2)))
    root = out.root_bone
    groups.append((root, f'pose.bones["{root}"].location', out.root_location))
    groups += extra
    action, curves = keyed_action(obj, name, frames, groups)
    if tolerance is not None:
        thin_keys(obj, groups, curves, frames, tolerance, keep_frames, quats)
    for bone in switched:
        obj.pose.bones[bone].rotation_mode = "QUATERNION"
    keys = sum(len(fc.keyframe_points) for fcs in curves for fc in fcs)
    return action, out, keys, switched


def rotation_group(obj, bone: str, quats: np.ndarray):
    """The (group, data path, values) that key ``bone``'s rotations ``quats`` [T, 4] in its own mode:
    Euler angles for an Euler bone, quaternions otherwise (an axis-angle bone is to be switched)."""
    mode = obj.pose.bones[bone].rotation_mode
    if mode in EULER_ORDERS:
        return bone, f'pose.bones["{bone}"].rotation_euler', euler_angles(quats, mode)
    return bone, f'pose.bones["{bone}"].rotation_quaternion', quats


def thin_keys(obj, groups, curves, frames, tolerance, keep_frames, quats) -> None:
    """Key Reduction over written ``groups`` and their F-curves ``curves``: locations within the
    tolerance's distance, rotations (``quats``: {group index: its rotations [T, 4]}) within its angle."""
    for k, ((bone, path, values), fcs) in enumerate(zip(groups, curves, strict=True)):
        if path.endswith("location"):
            _reduce_keys(fcs, frames, values, tolerance.location_metres(), keep_frames, "distance")
        else:
            order = None if path.endswith("quaternion") else obj.pose.bones[bone].rotation_mode
            _reduce_keys(fcs, frames, values, tolerance.angle_radians(), keep_frames, "rotation", quats[k], order)


def euler_angles(quats: np.ndarray, order: str) -> np.ndarray:
    """Euler angles [T, 3] in ``order`` of quaternions [T, 4] (w, x, y, z), each frame's the ones
    nearest the frame before, so no curve jumps by a turn (mathutils' compatible Euler)."""
    from mathutils import Quaternion

    out = np.empty((len(quats), 3))
    previous = None
    for t, q in enumerate(quats):
        euler = Quaternion(q).to_euler(order, previous) if previous is not None else Quaternion(q).to_euler(order)
        out[t] = euler
        previous = euler
    return out


def _as_quaternions(played: np.ndarray, order: str | None) -> np.ndarray:
    """Played rotation curves [T, 3 or 4] as quaternions [T, 4]: Euler angles in ``order``, or as they are."""
    if order is None:
        return played
    from mathutils import Euler

    return np.array([Euler(e, order).to_quaternion() for e in played])


# Rounds of adding keys where the written Bezier curves stray beyond the tolerance; after them every
# frame is keyed.
REFINE_ROUNDS = 40
# The linear split starts at this many times the tolerance: a Bezier curve follows a smooth motion on
# fewer keys than straight lines do. On the demo song's rotations (3 degrees, 30 fps) 2 kept 14 % fewer
# keys than 1, and 3 or 5 about as many as 2 (2026-12-20).
COARSE_START = 2.0


def _reduce_keys(fcurves, frames, values, limit: float, keep_frames, kind: str, quats=None, order=None) -> None:
    """Thin one bone's curves (all keyed on every frame, ``values`` [T, C]) to Bezier keys within
    ``limit``: the angle (rad) to the bone's rotation ``quats`` (its curves are quaternions, or Euler
    angles in ``order``), or the distance (m) for a location. A coarse linear split first, then,
    round by round, a key at the frame that strays furthest in each stretch between keys, as Blender
    evaluates the curves, until none strays."""
    from ..pcdance_addon.rig.key_reduction import kept_frames, quaternion_angle

    target = quats if kind == "rotation" else values
    keep = kept_frames(target, COARSE_START * limit, keep_frames, kind)
    for _ in range(REFINE_ROUNDS):
        _set_keys(fcurves, frames[keep], values[keep])
        played = np.array([[fc.evaluate(f) for fc in fcurves] for f in frames])
        if kind == "rotation":
            error = quaternion_angle(_as_quaternions(played, order), quats)
        else:
            error = np.linalg.norm(played - values, axis=1)
        # A hair over the tolerance lets through Blender's 32-bit evaluation of its curves.
        astray = np.flatnonzero(error > limit + 1e-5)
        if not len(astray):
            return
        stretch = np.searchsorted(keep, astray)
        order_of = np.lexsort((-error[astray], stretch))
        first = np.r_[True, stretch[order_of][1:] != stretch[order_of][:-1]]
        keep = np.union1d(keep, astray[order_of][first])
    _set_keys(fcurves, frames, values)  # the curves would not settle within the tolerance: every frame


def _set_keys(fcurves, frames: np.ndarray, values: np.ndarray) -> None:
    """Replace the keys of each F-curve by Bezier keys (auto-clamped handles) at ``frames``."""
    co = np.empty(2 * len(frames), dtype=np.float32)
    co[0::2] = frames
    bezier = np.full(len(frames), BEZIER, dtype=np.int32)
    for c, fc in enumerate(fcurves):
        fc.keyframe_points.clear()
        fc.keyframe_points.add(len(frames))  # new keys have auto-clamped handles
        co[1::2] = values[:, c]
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", bezier)
        fc.update()


LINEAR, BEZIER = 1, 2  # Keyframe.interpolation as foreach_set takes it


def keyed_action(obj, name: str, frames: np.ndarray, groups):
    """A new action on ``obj`` with F-curves keyed on every frame (LINEAR), one group per (group name,
    data path, values [T, C]) with one F-curve per column. Returns (action, each group's F-curves)."""
    keep_previous_action(obj)
    action = bpy.data.actions.new(name)
    slot = None
    if hasattr(action, "slots"):
        slot = action.slots.new(id_type="OBJECT", name=obj.name)
        strip = action.layers.new("Layer").strips.new(type="KEYFRAME")
        bag = strip.channelbag(slot, ensure=True)
        fcurves, bone_groups = bag.fcurves, bag.groups
    else:  # Blender 4.2 and 4.3: a legacy action holds its F-curves and groups itself
        fcurves, bone_groups = action.fcurves, action.groups
    curves = _new_curves(fcurves, bone_groups, frames, groups)
    if obj.animation_data is None:
        obj.animation_data_create()
    obj.animation_data.action = action
    if slot is not None:
        obj.animation_data.action_slot = slot
    return action, curves


def add_keyed_groups(action, frames: np.ndarray, groups):
    """More groups (as ``keyed_action`` takes them) keyed on every frame of ``action`` (one this
    module made); returns each group's F-curves."""
    if hasattr(action, "slots"):
        bag = action.layers[0].strips[0].channelbag(action.slots[0])
        return _new_curves(bag.fcurves, bag.groups, frames, groups)
    return _new_curves(action.fcurves, action.groups, frames, groups)


def _new_curves(fcurves, bone_groups, frames, groups):
    """F-curves keyed on every frame (LINEAR) in ``fcurves``, grouped in ``bone_groups``, for each
    (group name, data path, values [T, C]) of ``groups``; returns each group's F-curves."""
    made = {g.name: g for g in bone_groups}
    curves = []
    co = np.empty(2 * len(frames), dtype=np.float32)
    co[0::2] = frames
    linear = np.full(len(frames), LINEAR, dtype=np.int32)  # every frame is keyed
    for group, path, values in groups:
        values = np.asarray(values).reshape(len(frames), -1)
        mine = []
        for index in range(values.shape[1]):
            # Groups are set afterwards: 4.5's channelbag F-curves take no group name when created.
            fc = fcurves.new(path, index=index)
            if group not in made:
                made[group] = bone_groups.new(group)
            fc.group = made[group]
            fc.keyframe_points.add(len(frames))
            co[1::2] = values[:, index]
            fc.keyframe_points.foreach_set("co", co)
            fc.keyframe_points.foreach_set("interpolation", linear)
            fc.update()
            mine.append(fc)
        curves.append(mine)
    return curves


def action_fcurves(action):
    """The F-curves of ``action``: its first slot's channelbag on 4.4+, ``action.fcurves`` before."""
    if not hasattr(action, "slots"):
        return action.fcurves
    if not action.slots or not action.layers or not action.layers[0].strips:
        return []
    bag = action.layers[0].strips[0].channelbag(action.slots[0])
    return bag.fcurves if bag is not None else []


def push_to_nla(obj, action, track_name: str, frame_start: int = 1):
    """Move ``action`` from the armature's active slot into a new NLA track (``track_name``) at ``frame_start``.

    The active action is then empty, so the animator can layer their own actions over the dance;
    the dance plays from the track. Returns the track.
    """
    anim = obj.animation_data
    track = anim.nla_tracks.new()
    track.name = track_name
    strip = track.strips.new(action.name, int(frame_start), action)
    if hasattr(strip, "action_slot") and action.slots:
        strip.action_slot = action.slots[0]
    anim.action = None
    return track
