# SPDX-License-Identifier: GPL-3.0-or-later
"""Canonical skeleton <-> Blender armature: create the dancer and write a motion into a new action.

Axes: the canonical skeleton is y up and faces +z; Blender is z up and characters face -Y. The
change of axes ``C`` turns canonical (x, y, z) into Blender (x, -z, y).

A pose bone's rotation is relative to its rest orientation ``B`` (armature space), so a canonical
local rotation ``L`` (relative to world-aligned rest frames) becomes ``B^T (C L C^T) B`` for the
bone; the root's location is ``B^T (C p - head)``.

Keys are written the fast way that Blender 4.4+ and 5.0 share: a slotted action, one layer, one
keyframe strip, its channelbag, F-curves filled with ``keyframe_points.add`` and ``foreach_set``.
"""

import bpy
import numpy as np

C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
BONE_TIP = 0.08  # m: length of the leaf bones (head, wrists, toes), which have no child joint


def _quat_wxyz(rot: np.ndarray) -> np.ndarray:
    """Quaternions (w, x, y, z) of rotation matrices [..., 3, 3], Blender's order, sign-continuous in time."""
    from scipy.spatial.transform import Rotation

    shape = rot.shape[:-2]
    xyzw = Rotation.from_matrix(rot.reshape(-1, 3, 3)).as_quat().reshape(*shape, 4)
    q = np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)
    # q and -q are the same rotation; keep neighbours on one side so F-curves do not flip.
    if q.ndim == 3:
        flips = np.sign(np.sum(q[1:] * q[:-1], axis=-1))
        flips[flips == 0] = 1
        q[1:] *= np.cumprod(flips, axis=0)[..., None]
    return q


def create_dancer(context, names, parents, offsets, rest_height: float, name: str = "PC-Dance Dancer"):
    """Add an armature of the canonical skeleton (T-pose, pelvis ``rest_height`` above the floor)."""
    data = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, data)
    context.collection.objects.link(obj)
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
        bone.head = C @ heads[j]
        kids = children[j]
        if kids:
            # The child along the body's main line, so spine and limb bones point along themselves.
            tail = heads[kids[0]] if len(kids) == 1 else heads[j] + _main_child_offset(kids, offsets)
        else:
            tail = heads[j] + _leaf_direction(j, parents, heads) * BONE_TIP
        bone.tail = C @ tail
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


def rest_matrices(obj) -> np.ndarray:
    """Rest orientation of every bone in armature space, [bones, 3, 3], in the armature's bone order."""
    return np.array([np.array(b.matrix_local.to_3x3()) for b in obj.data.bones])


def write_action(
    obj,
    local_rot: np.ndarray,
    root_pos: np.ndarray,
    fps_scene: float,
    fps_motion: float,
    name: str,
    bone_names,
    frame_start: int = 1,
):
    """Write a canonical motion (local rotations [T, J, 3, 3], root [T, 3] m) into a new action on ``obj``.

    Bones are matched by name to ``bone_names`` (the canonical joints). The previous action stays
    in ``bpy.data`` (kept with a fake user) so nothing the user had is lost. Returns the action.
    """
    order = [obj.data.bones.find(n) for n in bone_names]
    if min(order) < 0:
        missing = [n for n, i in zip(bone_names, order, strict=True) if i < 0]
        raise ValueError(f"armature '{obj.name}' has no bones named {', '.join(missing)}")
    rest = rest_matrices(obj)[order]  # [J, 3, 3]
    world = np.einsum("ab,tjbc,dc->tjad", C, local_rot, C)  # C L C^T
    basis = np.einsum("jba,tjbc,jcd->tjad", rest, world, rest)  # B^T (C L C^T) B
    quats = _quat_wxyz(basis)
    head0 = np.array(obj.data.bones[order[0]].head_local)
    loc = np.einsum("ba,tb->ta", rest[0], root_pos @ C.T - head0)
    frames = frame_start + np.arange(len(local_rot)) * (fps_scene / fps_motion)

    if obj.animation_data and obj.animation_data.action:
        obj.animation_data.action.use_fake_user = True
    action = bpy.data.actions.new(name)
    slot = action.slots.new(id_type="OBJECT", name=obj.name)
    strip = action.layers.new("Layer").strips.new(type="KEYFRAME")
    bag = strip.channelbag(slot, ensure=True)
    groups = {}

    def curve(path, index, group, values):
        # Groups are set afterwards: 4.5's channelbag F-curves take no group name when created.
        fc = bag.fcurves.new(path, index=index)
        if group not in groups:
            groups[group] = bag.groups.new(group)
        fc.group = groups[group]
        fc.keyframe_points.add(len(values))
        co = np.empty(2 * len(values), dtype=np.float32)
        co[0::2], co[1::2] = frames, values
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", np.full(len(values), 1, dtype=np.int32))  # LINEAR
        fc.update()

    for j, bone_name in enumerate(bone_names):
        path = f'pose.bones["{bone_name}"].rotation_quaternion'
        for i in range(4):
            curve(path, i, bone_name, quats[:, j, i])
        obj.pose.bones[bone_name].rotation_mode = "QUATERNION"
    for i in range(3):
        curve(f'pose.bones["{bone_names[0]}"].location', i, bone_names[0], loc[:, i])
    if obj.animation_data is None:
        obj.animation_data_create()
    obj.animation_data.action = action
    obj.animation_data.action_slot = slot
    return action
