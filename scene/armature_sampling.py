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


GLTF_SAMPLE_FPS = 60  # glTF keys are in seconds, with no rate of their own: sampled at this rate
IMPORTERS = {  # suffix -> (what, Blender's importer operator, its keyword arguments)
    ".bvh": ("BVH", "import_anim.bvh", {"update_scene_fps": False, "update_scene_duration": False}),
    ".fbx": ("FBX", "import_scene.fbx", {}),
    ".glb": ("glTF", "import_scene.gltf", {}),
    ".gltf": ("glTF", "import_scene.gltf", {}),
    ".dae": ("COLLADA", "wm.collada_import", {}),
}


def _operator(dotted: str):
    """The bpy.ops operator ``dotted`` names, or None when this Blender has none (COLLADA left in 5.0)."""
    group, name = dotted.split(".")
    op = getattr(getattr(bpy.ops, group), name)
    try:
        op.get_rna_type()
    except KeyError:
        return None
    return op


def _motion_of(obj):
    """The action an imported armature plays: its active one, else the first on its NLA tracks."""
    anim = obj.animation_data
    if anim is None:
        return None
    if anim.action is not None:
        return anim.action
    strips = [s for t in anim.nla_tracks for s in t.strips if s.action is not None]
    return strips[0].action if strips else None


@contextlib.contextmanager
def imported_motion(path: str):
    """(armature, action, fps) that Blender's own importer makes of the motion file ``path`` (BVH, FBX,
    glTF, or COLLADA where Blender still has it). Everything the import added is removed again on exit.

    A BVH plays at its own Frame Time. The FBX importer sets the scene's rate to the file's and keys
    its frames at it; glTF keys are in seconds, put on the frames of ``GLTF_SAMPLE_FPS`` here. Either
    way the motion plays at the scene's rate after the import; the rate is then put back as it was.
    Raises ValueError naming the file for a file the importer refuses, one without an armature, or
    one without motion.
    """
    from pathlib import Path

    suffix = Path(path).suffix.lower()
    if suffix not in IMPORTERS:
        raise ValueError(f"{path}: not a motion file this add-on imports (BVH, FBX, glTF, COLLADA)")
    what, dotted, options = IMPORTERS[suffix]
    importer = _operator(dotted)
    if importer is None:
        raise ValueError(f"{path}: Blender {bpy.app.version_string} has no {what} importer")
    render = bpy.context.scene.render
    rate = (render.fps, render.fps_base)
    if what == "glTF":
        render.fps, render.fps_base = GLTF_SAMPLE_FPS, 1.0
    kinds = ("objects", "armatures", "actions", "meshes", "materials", "images", "collections")
    before = {kind: set(getattr(bpy.data, kind)) for kind in kinds}
    try:
        result = importer(filepath=str(path), **options)
    except RuntimeError as exc:
        result = {"CANCELLED", str(exc).strip()}
    new = [o for o in bpy.data.objects if o not in before["objects"]]
    try:
        rigs = [o for o in new if o.type == "ARMATURE" and len(o.data.bones) > 0]
        if result != {"FINISHED"}:
            raise ValueError(f"{path}: Blender's {what} importer could not read it")
        if not rigs:
            raise ValueError(f"{path}: the {what} file holds no armature")
        moving = [(o, _motion_of(o)) for o in rigs if _motion_of(o) is not None]
        if not moving:
            raise ValueError(f"{path}: the {what} file holds no motion")
        obj, action = moving[0]
        yield obj, action, bvh_fps(path) if suffix == ".bvh" else scene_fps(bpy.context.scene)
    finally:
        render.fps, render.fps_base = rate
        for kind in kinds:
            collection = getattr(bpy.data, kind)
            for block in [b for b in collection if b not in before[kind]]:
                collection.remove(block)
