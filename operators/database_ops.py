# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators on motion databases: the summary, and building one from the blend file or BVH files.

A build samples its sources from Blender on the main thread, then canonicalises, cuts and embeds
them on a worker (from the UI, with progress and Esc, as Generate) and saves at the end."""

import time
from dataclasses import dataclass
from pathlib import Path

import bpy

from .generate_ops import UserError, WorkerOperator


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


@dataclass
class BuildRequest:
    """A database build gathered on the main thread: the sampled sources, where to save, mirrored or not."""

    sources: list
    out: str
    mirror: bool


def build_core(request: BuildRequest, progress=None, cancel=None):
    """The core's part of a build, on the worker (no bpy): canonicalise, cut and embed. Returns the
    database; saving it is the main thread's (``finish_build``), so a cancel leaves no file."""
    from ..pcdance_addon.errors import Cancelled
    from ..pcdance_addon.formats.database import build_database
    from ..pcdance_addon.rig.canonicalize import canonicalize
    from ..pcdance_addon.synthesis.encoders import embed_units

    progress = progress or (lambda stage, fraction: None)
    motions = []
    for k, source in enumerate(request.sources):
        if cancel is not None and cancel():
            raise Cancelled("database build cancelled")
        clip = canonicalize(source, source_info={"name": source.path, "style": "", "license": "user"})
        if clip.motion.duration < 2.0:
            raise ValueError(f"{source.path}: {clip.motion.duration:.1f} s long, shorter than one 2-s unit")
        motions.append(clip.motion)
        progress("canonicalise", 0.5 * (k + 1) / len(request.sources))
    db = build_database(motions, mirror=request.mirror)
    if cancel is not None and cancel():
        raise Cancelled("database build cancelled")
    progress("embed", 0.6)
    return embed_units(db)


def build_and_save(context, sources, out_path: str, report_progress, mirror: bool = False) -> str:
    """Build (``build_core``) and save a database here and now (batch mode), make it the scene's;
    returns the summary text. Nothing is written unless every source maps and the database builds."""
    from ..pcdance_addon.formats.database import save_database

    db = build_core(BuildRequest(sources, out_path, mirror), progress=lambda stage, f: report_progress(f))
    save_database(db, out_path)
    context.scene.pcdance.database = out_path
    return summary_text(db.summary())


def finish_build(context, request: BuildRequest, job, started: float):
    """End of a build: save the database and make it the scene's, or say why not. (level, message)."""
    from ..pcdance_addon.errors import Cancelled, PCDanceError
    from ..pcdance_addon.formats.database import save_database

    if job.cancelled or isinstance(job.error, Cancelled):
        return "WARNING", "Database build cancelled: nothing was written"
    if isinstance(job.error, PCDanceError | ValueError | RuntimeError | OSError):
        return "ERROR", str(job.error)
    if job.error is not None:
        return "ERROR", f"Database build failed: {type(job.error).__name__}: {job.error}"
    try:
        save_database(job.result, request.out)
    except (PCDanceError, OSError) as exc:
        return "ERROR", str(exc)
    context.scene.pcdance.database = request.out
    text = summary_text(job.result.summary())
    return "INFO", f"Built {Path(request.out).name} in {time.perf_counter() - started:.1f} s: {text}"


def _out_path(context) -> str:
    """The scene's New Database path, checked; UserError saying what is wrong with it."""
    chosen = context.scene.pcdance.database_out
    if chosen.startswith("//") and not bpy.data.filepath:
        # Blender resolves // against its working directory for an unsaved file: not what "beside
        # the blend file" means to the user.
        raise UserError(
            f"New Database path '{chosen}' is relative to the blend file, which is not saved yet: "
            "save the blend file or choose an absolute path"
        )
    out = bpy.path.abspath(chosen)
    if not out or not out.endswith(".npz"):
        raise UserError(f"New Database path '{out}' must be a .npz file")
    if not Path(out).parent.is_dir():
        raise UserError(f"New Database path: folder {Path(out).parent} does not exist (save the blend file?)")
    return out


class _BuildDatabase(WorkerOperator):
    """A database build: the sources sampled from Blender on the main thread (``collect``), the
    core's build on the worker with progress and Esc from the UI (synchronous from scripts), the file
    saved at the end."""

    bl_options = {"REGISTER"}
    work = staticmethod(build_core)
    finish = staticmethod(finish_build)

    @staticmethod
    def not_ready(context):
        return None

    def gather_request(self, context) -> BuildRequest:
        """The sources' own checks (``inputs``), then the output path's, then the sampling (``collect``)."""
        from ..pcdance_addon.errors import PCDanceError

        chosen = self.inputs(context)
        out = _out_path(context)
        try:
            sources = self.collect(context, chosen)
        except (PCDanceError, ValueError, RuntimeError, OSError) as exc:
            raise UserError(str(exc)) from None
        return BuildRequest(sources, out, context.scene.pcdance.database_mirror)


class PCDANCE_OT_build_database_from_actions(_BuildDatabase, bpy.types.Operator):
    """Build a motion database from the actions of the selected armatures (each one's current action).
    Esc cancels"""

    bl_idname = "pcdance.build_database_from_actions"
    bl_label = "Build from Selected Armatures"

    def inputs(self, context):
        """The selected armatures, each with an action; UserError naming what is missing."""
        rigs = [o for o in context.selected_objects if o.type == "ARMATURE"]
        if not rigs:
            raise UserError("Select one or more armatures with actions to build a database from")
        empty = [o.name for o in rigs if not (o.animation_data and o.animation_data.action)]
        if empty:
            raise UserError(f"Armature(s) {', '.join(empty)} have no action to build from")
        return rigs

    def collect(self, context, rigs):
        from ..scene.armature_sampling import sample_action

        return [sample_action(context.scene, obj, obj.animation_data.action) for obj in rigs]


class PCDANCE_OT_build_database_from_bvh(_BuildDatabase, bpy.types.Operator):
    """Build a motion database from BVH files, read with Blender's own BVH importer. Esc cancels"""

    bl_idname = "pcdance.build_database_from_bvh"
    bl_label = "Build from BVH Files"

    directory: bpy.props.StringProperty(subtype="DIR_PATH")
    files: bpy.props.CollectionProperty(type=bpy.types.OperatorFileListElement)
    filter_glob: bpy.props.StringProperty(default="*.bvh", options={"HIDDEN"})

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        # Called by the file browser in the UI: the build then runs on the worker, as from a button.
        if context.window is not None and not bpy.app.background:
            return WorkerOperator.invoke(self, context, None)
        return WorkerOperator.execute(self, context)

    def inputs(self, context):
        """The chosen BVH files, each there; UserError naming the first that is not."""
        paths = [str(Path(self.directory) / f.name) for f in self.files if f.name]
        if not paths:
            raise UserError("Choose one or more BVH files")
        for path in paths:
            if not Path(path).is_file():
                raise UserError(f"{path}: file not found")
        return paths

    def collect(self, context, paths):
        from ..scene.armature_sampling import imported_motion, sample_action

        view_layer = context.view_layer
        active, selected = view_layer.objects.active, list(context.selected_objects)
        try:
            sources = []
            for path in paths:
                with imported_motion(path) as (obj, action, fps):
                    source = sample_action(context.scene, obj, action, fps)
                source.path = path
                sources.append(source)
            return sources
        finally:
            for obj in selected:
                obj.select_set(True)
            view_layer.objects.active = active


classes = (PCDANCE_OT_database_summary, PCDANCE_OT_build_database_from_actions, PCDANCE_OT_build_database_from_bvh)
