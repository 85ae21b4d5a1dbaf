# SPDX-License-Identifier: GPL-3.0-or-later
"""Read motions out of Blender: sample an armature's action, or import a BVH with Blender's own importer."""

import contextlib

import bpy
import numpy as np

from .timeline import scene_fps


def sample_action(scene, obj, action, fps: float | None = None):
    """The armature ``obj`` playing ``action`` as a core SourceMotion (every frame of the action's range).

    ``fps`` is the rate the action's frames play at (default: the scene's). The armature's own
    action and the scene's frame are put back afterwards.
    """
    from ..pcdance_addon.rig.armature_source import source_from_samples

    anim = obj.animation_data or obj.animation_data_create()
    previous = (anim.action, getattr(anim, "action_slot", None), scene.frame_current)
    bones = list(obj.data.bones)
    names = [b.name for b in bones]
    parents = [names.index(b.parent.name) if b.parent else -1 for b in bones]
    # Each leaf bone's tail is a joint too, '<bone>_end' as BVH End Sites are named: the toes and
    # fingertips of a BVH rig are only there.
    leaves = [k for k, b in enumerate(bones) if not b.children]
    names += [f"{bones[k].name}_end" for k in leaves]
    parents += leaves
    pose_bones = [obj.pose.bones[b.name] for b in bones]
    start, end = (int(round(f)) for f in action.frame_range)

    def with_head(matrix, head):
        m = np.array(matrix)
        m[:3, 3] = head
        return m

    try:
        anim.action = action
        scene.frame_set(start)
        world = obj.matrix_world
        rest = [np.array(world @ b.matrix_local) for b in bones]
        rest += [with_head(world @ bones[k].matrix_local, world @ bones[k].tail_local) for k in leaves]
        poses = np.empty((end - start + 1, len(names), 4, 4))
        for i, frame in enumerate(range(start, end + 1)):
            scene.frame_set(frame)
            world = obj.matrix_world
            posed = [world @ pb.matrix for pb in pose_bones]
            ends = [with_head(posed[k], world @ pose_bones[k].tail) for k in leaves]
            poses[i] = [np.array(m) for m in posed] + ends
    finally:
        anim.action = previous[0]
        if previous[1] is not None and previous[0] is not None:
            anim.action_slot = previous[1]
        scene.frame_set(previous[2])
    fps = fps or scene_fps(scene)
    return source_from_samples(f"{obj.name}/{action.name}", names, parents, np.array(rest), poses, fps)


def bvh_fps(path: str) -> float:
    """The frame rate a BVH file's ``Frame Time`` gives; ValueError naming the file when it has none."""
    with open(path, encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if line.strip().lower().startswith("frame time:"):
                try:
                    frame_time = float(line.split(":", 1)[1])
                except ValueError:
                    break
                if frame_time > 0:
                    return 1.0 / frame_time
                break
    raise ValueError(f"{path}: not a BVH file with a positive 'Frame Time'")


@contextlib.contextmanager
def imported_bvh(path: str):
    """The armature Blender's BVH importer makes of ``path`` (one BVH frame per scene frame); removed
    again, with its armature data and action, on exit."""
    before = set(bpy.data.objects)
    actions_before = set(bpy.data.actions)
    try:
        result = bpy.ops.import_anim.bvh(filepath=path, update_scene_fps=False, update_scene_duration=False)
    except RuntimeError as exc:
        result = {"CANCELLED", str(exc).strip()}
    new = [o for o in bpy.data.objects if o not in before]
    try:
        obj = new[0] if new else None
        if result != {"FINISHED"} or obj is None or obj.type != "ARMATURE" or len(obj.data.bones) == 0:
            raise ValueError(f"{path}: Blender's BVH importer could not read it")
        if not (obj.animation_data and obj.animation_data.action):
            raise ValueError(f"{path}: the BVH file holds no motion")
        yield obj
    finally:
        for obj in new:
            data = obj.data
            bpy.data.objects.remove(obj)
            if isinstance(data, bpy.types.Armature) and data.users == 0:
                bpy.data.armatures.remove(data)
        for action in [a for a in bpy.data.actions if a not in actions_before]:
            bpy.data.actions.remove(action)
