# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators on motion databases: the summary, and building one from the blend file or BVH files."""

import time
from pathlib import Path

import bpy


def _core():
    # The core is imported on use so that registering the add-on stays cheap.
    from .. import pcdance_addon
    from ..pcdance_addon import errors
    from ..pcdance_addon.formats import database

    return pcdance_addon, database, errors


def summary_text(summary: dict) -> str:
    styles = sorted({s["style"] or "unlabelled" for s in summary["sources"]})
    return (
        f"{summary['units']} units, {summary['minutes']:.1f} min from {len(summary['sources'])} clips "
        f"({', '.join(styles)})"
    )


class PCDANCE_OT_database_summary(bpy.types.Operator):
    """Read the motion database and report its units, minutes and sources"""

    bl_idname = "pcdance.database_summary"
    bl_label = "Database Summary"
    bl_options = {"REGISTER"}

    filepath: bpy.props.StringProperty(
        name="Database",
        description="Motion database file (.npz); empty for the scene's database (or the one that ships)",
        subtype="FILE_PATH",
        default="",
    )

    def execute(self, context):
        core, database, errors = _core()
        chosen = self.filepath or context.scene.pcdance.database
        path = bpy.path.abspath(chosen) if chosen else str(core.DEFAULT_DATABASE)
        try:
            summary = database.load_database(path).summary()
        except errors.PCDanceError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, summary_text(summary))
        return {"FINISHED"}


def build_and_save(context, sources, out_path: str, report_progress, mirror: bool = False) -> str:
    """Canonicalise SourceMotions, cut, embed and save a database at ``out_path``; returns the summary text.

    With ``mirror`` every clip's left-right mirror image is added. Nothing is written unless every
    source maps and the database builds.
    """
    from ..pcdance_addon.formats.database import build_database, embed_units, save_database
    from ..pcdance_addon.rig.canonicalize import canonicalize

    motions = []
    for k, source in enumerate(sources):
        clip = canonicalize(source, source_info={"name": source.path, "style": "", "license": "user"})
        if clip.motion.duration < 2.0:
            raise ValueError(f"{source.path}: {clip.motion.duration:.1f} s long, shorter than one 2-s unit")
        motions.append(clip.motion)
        report_progress(0.5 * (k + 1) / len(sources))
    db = embed_units(build_database(motions, mirror=mirror))
    report_progress(0.9)
    save_database(db, out_path)
    context.scene.pcdance.database = out_path
    return summary_text(db.summary())


class _BuildDatabase(bpy.types.Operator):
    bl_options = {"REGISTER"}

    def run(self, context, collect):
        """Collect sources with ``collect(progress)``, build, save; report and return the operator result."""
        _core_pkg, _database, errors = _core()
        chosen = context.scene.pcdance.database_out
        if chosen.startswith("//") and not bpy.data.filepath:
            # Blender resolves // against its working directory for an unsaved file: not what "beside
            # the blend file" means to the user.
            self.report(
                {"ERROR"},
                f"New Database path '{chosen}' is relative to the blend file, which is not saved yet: "
                "save the blend file or choose an absolute path",
            )
            return {"CANCELLED"}
        out = bpy.path.abspath(chosen)
        if not out or not out.endswith(".npz"):
            self.report({"ERROR"}, f"New Database path '{out}' must be a .npz file")
            return {"CANCELLED"}
        if not Path(out).parent.is_dir():
            self.report(
                {"ERROR"}, f"New Database path: folder {Path(out).parent} does not exist (save the blend file?)"
            )
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, 100)
        start = time.perf_counter()
        try:
            sources = collect(lambda f: wm.progress_update(int(40 * f)))
            mirror = context.scene.pcdance.database_mirror
            text = build_and_save(context, sources, out, lambda f: wm.progress_update(40 + int(60 * f)), mirror)
        except (errors.PCDanceError, ValueError, RuntimeError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report({"INFO"}, f"Built {Path(out).name} in {time.perf_counter() - start:.1f} s: {text}")
        return {"FINISHED"}


class PCDANCE_OT_build_database_from_actions(_BuildDatabase):
    """Build a motion database from the actions of the selected armatures (each one's current action)"""

    bl_idname = "pcdance.build_database_from_actions"
    bl_label = "Build from Selected Armatures"

    def execute(self, context):
        from ..scene.armature_sampling import sample_action

        rigs = [o for o in context.selected_objects if o.type == "ARMATURE"]
        if not rigs:
            self.report({"ERROR"}, "Select one or more armatures with actions to build a database from")
            return {"CANCELLED"}
        empty = [o.name for o in rigs if not (o.animation_data and o.animation_data.action)]
        if empty:
            self.report({"ERROR"}, f"Armature(s) {', '.join(empty)} have no action to build from")
            return {"CANCELLED"}

        def collect(progress):
            sources = []
            for k, obj in enumerate(rigs):
                sources.append(sample_action(context.scene, obj, obj.animation_data.action))
                progress((k + 1) / len(rigs))
            return sources

        return self.run(context, collect)


class PCDANCE_OT_build_database_from_bvh(_BuildDatabase):
    """Build a motion database from BVH files, read with Blender's own BVH importer"""

    bl_idname = "pcdance.build_database_from_bvh"
    bl_label = "Build from BVH Files"

    directory: bpy.props.StringProperty(subtype="DIR_PATH")
    files: bpy.props.CollectionProperty(type=bpy.types.OperatorFileListElement)
    filter_glob: bpy.props.StringProperty(default="*.bvh", options={"HIDDEN"})

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        from ..scene.armature_sampling import imported_motion, sample_action

        paths = [str(Path(self.directory) / f.name) for f in self.files if f.name]
        if not paths:
            self.report({"ERROR"}, "Choose one or more BVH files")
            return {"CANCELLED"}
        for path in paths:
            if not Path(path).is_file():
                self.report({"ERROR"}, f"{path}: file not found")
                return {"CANCELLED"}
        view_layer = context.view_layer
        active, selected = view_layer.objects.active, list(context.selected_objects)

        def collect(progress):
            sources = []
            for k, path in enumerate(paths):
                with imported_motion(path) as (obj, action, fps):
                    source = sample_action(context.scene, obj, action, fps)
                source.path = path
                sources.append(source)
                progress((k + 1) / len(paths))
            return sources

        try:
            return self.run(context, collect)
        finally:
            for obj in selected:
                obj.select_set(True)
            view_layer.objects.active = active


classes = (PCDANCE_OT_database_summary, PCDANCE_OT_build_database_from_actions, PCDANCE_OT_build_database_from_bvh)
