# SPDX-License-Identifier: GPL-3.0-or-later
"""Read motions out of Blender: sample an armature's action, or import a BVH with Blender's own importer."""

import contextlib

import bpy
import numpy as np


def sample_action(scene, obj, action):
    """The armature ``obj`` playing ``action`` as a core SourceMotion (every frame of the action's range).

    The armature's own action and the scene's frame are put back afterwards.
    """
    from ..pcdance_addon.armature_source import source_from_samples

    anim = obj.animation_data or obj.animation_data_create()
    previous = (anim.action, getattr(anim, "action_slot", None), scene.frame_current)
    bones = list(obj.data.bones)
    names = [b.name for b in bones]
    parents = [names.index(b.parent.name) if b.parent else -1 for b in bones]
    start, end = (int(round(f)) for f in action.frame_range)
    try:
        anim.action = action
        scene.frame_set(start)
        rest = np.array([np.array(obj.matrix_world @ b.matrix_local) for b in bones])
        poses = np.empty((end - start + 1, len(bones), 4, 4))
        for k, frame in enumerate(range(start, end + 1)):
            scene.frame_set(frame)
            world = obj.matrix_world
            poses[k] = [np.array(world @ pb.matrix) for pb in obj.pose.bones]
    finally:
        anim.action = previous[0]
        if previous[1] is not None and previous[0] is not None:
            anim.action_slot = previous[1]
        scene.frame_set(previous[2])
    fps = scene.render.fps / scene.render.fps_base
    return source_from_samples(f"{obj.name}/{action.name}", names, parents, rest, poses, fps)


@contextlib.contextmanager
def imported_bvh(context, path: str):
    """The armature Blender's BVH importer makes of ``path``; removed again (with its data) on exit."""
    before = set(bpy.data.objects)
    actions_before = set(bpy.data.actions)
    result = bpy.ops.import_anim.bvh(filepath=path, update_scene_fps=False, update_scene_duration=False)
    new = [o for o in bpy.data.objects if o not in before]
    try:
        if result != {"FINISHED"} or not new:
            raise ValueError(f"{path}: Blender's BVH importer could not read it")
        yield new[0]
    finally:
        for obj in new:
            data = obj.data
            bpy.data.objects.remove(obj)
            if isinstance(data, bpy.types.Armature) and data.users == 0:
                bpy.data.armatures.remove(data)
        for action in [a for a in bpy.data.actions if a not in actions_before]:
            bpy.data.actions.remove(action)
