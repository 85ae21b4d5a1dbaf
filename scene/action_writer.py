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


def write_action(obj, motion, fps_scene: float, name: str, binding, frame_start: int = 1):
    """Write a canonical motion onto ``obj`` through ``binding`` (its bone map) in a new action.

    The motion is resampled to the scene's frame rate and every scene frame gets a key. The mapped
    bones and the bones above them get rotation keys, the root bone its location. The previous
    action stays in ``bpy.data`` (kept with a fake user) so nothing the user had is lost.
    Returns (action, the core's RetargetedMotion).
    """
    from ..pcdance_addon.rig.retarget import retarget

    motion = motion.resampled(fps_scene)
    out = retarget(binding, motion.local_rot, motion.root_pos)
    frames = frame_start + np.arange(motion.n_frames, dtype=np.float64)
    channels = []
    for k, bone in enumerate(out.bones):
        channels += [(f'pose.bones["{bone}"].rotation_quaternion', i, bone, out.quats[:, k, i]) for i in range(4)]
    root = out.root_bone
    channels += [(f'pose.bones["{root}"].location', i, root, out.root_location[:, i]) for i in range(3)]
    action = keyed_action(obj, name, frames, channels)
    for bone in out.bones:
        obj.pose.bones[bone].rotation_mode = "QUATERNION"
    return action, out


def keyed_action(obj, name: str, frames: np.ndarray, channels):
    """A new action on ``obj`` with one F-curve per (data path, index, group, values) channel."""
    if obj.animation_data and obj.animation_data.action:
        obj.animation_data.action.use_fake_user = True
    action = bpy.data.actions.new(name)
    slot = None
    if hasattr(action, "slots"):
        slot = action.slots.new(id_type="OBJECT", name=obj.name)
        strip = action.layers.new("Layer").strips.new(type="KEYFRAME")
        bag = strip.channelbag(slot, ensure=True)
        fcurves, groups = bag.fcurves, bag.groups
    else:  # Blender 4.2 and 4.3: a legacy action holds its F-curves and groups itself
        fcurves, groups = action.fcurves, action.groups
    made = {}
    co = np.empty(2 * len(frames), dtype=np.float32)
    co[0::2] = frames
    linear = np.full(len(frames), 1, dtype=np.int32)  # LINEAR: every frame is keyed
    for path, index, group, values in channels:
        # Groups are set afterwards: 4.5's channelbag F-curves take no group name when created.
        fc = fcurves.new(path, index=index)
        if group not in made:
            made[group] = groups.new(group)
        fc.group = made[group]
        fc.keyframe_points.add(len(frames))
        co[1::2] = values
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", linear)
        fc.update()
    if obj.animation_data is None:
        obj.animation_data_create()
    obj.animation_data.action = action
    if slot is not None:
        obj.animation_data.action_slot = slot
    return action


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
