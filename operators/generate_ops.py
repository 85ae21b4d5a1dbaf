# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate Dance: the song's dance on the active armature, in a new action.

From the UI it runs modal: the core works on a worker thread (``pcdance_addon.jobs``), the status
bar shows progress and Esc (or the panel's Cancel) stops it with the scene untouched. From a
script or batch mode ``execute`` runs the same steps synchronously. Either way the scene is only
changed at the end, in one step on the main thread, so a failure or cancel leaves nothing behind.
"""

import time
from dataclasses import dataclass, field
from pathlib import Path

import bpy

from ..pcdance_addon.timing import SONG_START_FRAME, TARGET_FPS, song_seconds
from ..scene.timeline import scene_fps, song_end_frame
from .active_armature import active_armature

_running = {"job": None}  # the one generation in progress, for the Cancel button


@dataclass
class Request:
    """Everything the core needs, gathered from the scene before any work starts."""

    armature: str
    binding: object  # the core's retarget.Binding of the armature and its bone map
    song: str
    database: str | None
    settings: object
    anchors: list = field(default_factory=list)
    fps: float = TARGET_FPS


class UserError(Exception):
    """A setting the user must fix; the message says which and how."""


def gather(context) -> Request:
    """Read and check the scene's settings, the armature and its anchors; raise UserError if unusable."""
    from ..pcdance_addon.errors import SettingError
    from ..pcdance_addon.synthesis.synthesize import Anchor
    from ..scene.rig_binding import RigError, anchor_to_canonical, binding_for

    scene = context.scene
    settings = scene.pcdance
    obj = active_armature(context)
    if obj is None:
        raise UserError("Select an armature to dance (or use Create Dancer)")
    if not settings.song:
        raise UserError("Choose a song first (PC-Dance panel, Song)")
    try:
        binding = binding_for(obj)
    except RigError as exc:
        raise UserError(f"{exc} (edit the Bone Map, or use Create Dancer)") from None
    try:
        synthesis = settings.synthesis_settings()
        synthesis.check()
    except SettingError as exc:
        raise UserError(str(exc)) from exc
    fps = scene_fps(scene)
    anchors = []
    for anchor in obj.pcdance_anchors:
        if not anchor.enabled:
            continue
        if anchor.frame < SONG_START_FRAME:
            raise UserError(f"Anchor at frame {anchor.frame} is before the song starts (frame {SONG_START_FRAME})")
        pose = anchor_to_canonical(binding, anchor)
        anchors.append(Anchor(song_seconds(anchor.frame, fps), pose, f"at frame {anchor.frame}"))
    return Request(
        armature=obj.name,
        binding=binding,
        song=bpy.path.abspath(settings.song),
        database=bpy.path.abspath(settings.database) if settings.database else None,
        settings=synthesis,
        anchors=anchors,
        fps=fps,
    )


def run_core(request: Request, progress=None, cancel=None):
    """The core pipeline for ``request``; returns (GeneratedDance, database). Never touches bpy."""
    from ..pcdance_addon.synthesis.generate import generate

    return generate(
        request.song,
        request.database,
        settings=request.settings,
        progress=progress,
        anchors=request.anchors,
        cancel=cancel,
    )


def apply_result(context, request: Request, dance, seconds: float) -> str:
    """Write the dance into a new action on the armature, set the frame range; returns the report."""
    from ..scene.action_writer import write_action
    from ..scene.rig_binding import constrained_bones

    scene = context.scene
    obj = bpy.data.objects[request.armature]
    motion = dance.result.motion
    name = f"Dance {Path(request.song).stem}"
    action, moved = write_action(obj, motion, request.fps, name, request.binding, SONG_START_FRAME)
    scene.frame_start = SONG_START_FRAME
    scene.frame_end = song_end_frame(request.fps, motion.duration)
    r = dance.result
    text = f"'{action.name}': {len(r.path)} units, {len(r.cuts)} cuts"
    if r.anchor_error_cm:
        text += f", {len(r.anchor_error_cm)} anchors hit within {max(a for _, a in r.anchor_error_cm):.2g} cm"
    if r.variation:
        text += f", variation {r.variation['percent_above_best']:+.1f} % cost against the best"
    text += f", {seconds:.1f} s"
    if request.binding.family != "pcdance":
        text += f"; retargeted ({request.binding.family}), feet lifted up to {moved.foot_lift_cm:.1f} cm"
    constrained = constrained_bones(obj, request.binding)
    if constrained:
        text += f"; warning: constraints on {', '.join(constrained[:3])} override the keys: mute them to see the dance"
    scene.pcdance.last_report = text
    return text


def finish_generation(context, request: Request, job, started: float):
    """End of a modal run: (report level, message). Writes only when the job finished cleanly."""
    from ..pcdance_addon.errors import Cancelled, PCDanceError

    if job.cancelled or isinstance(job.error, Cancelled):
        return "WARNING", "Generation cancelled: nothing was changed"
    if isinstance(job.error, PCDanceError | ValueError):
        return "ERROR", str(job.error)
    if job.error is not None:
        return "ERROR", f"Generation failed: {type(job.error).__name__}: {job.error}"
    if request.armature not in bpy.data.objects:
        return "ERROR", f"Armature '{request.armature}' was deleted while generating: nothing was written"
    dance, _db = job.result
    return "INFO", apply_result(context, request, dance, time.perf_counter() - started)


class PCDANCE_OT_generate(bpy.types.Operator):
    """Analyse the song, search the motion database and write the dance into a new action on the active armature.
    The previous action is kept. Esc cancels"""

    bl_idname = "pcdance.generate"
    bl_label = "Generate Dance"
    bl_options = {"REGISTER", "UNDO"}

    _timer = None
    _job = None
    _request = None
    _started = 0.0

    @classmethod
    def poll(cls, context):
        return active_armature(context) is not None and _running["job"] is None

    def execute(self, context):
        from ..pcdance_addon.errors import PCDanceError

        started = time.perf_counter()
        try:
            request = gather(context)
        except UserError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, 100)
        try:
            dance, _db = run_core(request, progress=lambda stage, f: wm.progress_update(int(100 * f)))
        except (PCDanceError, ValueError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report({"INFO"}, apply_result(context, request, dance, time.perf_counter() - started))
        return {"FINISHED"}

    def invoke(self, context, event):
        from ..pcdance_addon.jobs import BackgroundJob

        try:
            self._request = gather(context)
        except UserError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._started = time.perf_counter()
        self._job = BackgroundJob(run_core, self._request).start()
        _running["job"] = self._job
        context.scene.pcdance.running = True
        wm = context.window_manager
        wm.progress_begin(0, 100)
        self._timer = wm.event_timer_add(0.2, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            # Esc is this job's: the worker stops at its next progress report, and the key goes
            # no further (it would cancel other tools too).
            self._job.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER" or not self._job.done:
            if event.type == "TIMER":
                context.window_manager.progress_update(int(100 * self._job.fraction))
                if context.area:
                    context.area.header_text_set(f"PC-Dance: {self._job.stage} {100 * self._job.fraction:.0f}% (Esc)")
            return {"PASS_THROUGH"}
        self._end(context)
        level, message = finish_generation(context, self._request, self._job, self._started)
        self.report({level}, message)
        return {"FINISHED"} if level == "INFO" else {"CANCELLED"}

    def cancel(self, context):
        """Blender ends a modal operator this way, without its last modal event, when a file is
        loaded or the window closes: stop the worker, free the timer and the Generate button."""
        if self._job is not None:
            self._job.cancel()
        self._end(context)

    def _end(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.area:
            context.area.header_text_set(None)
        _running["job"] = None
        context.scene.pcdance.running = False


class PCDANCE_OT_cancel_generation(bpy.types.Operator):
    """Stop the dance being generated; the scene stays as it was"""

    bl_idname = "pcdance.cancel_generation"
    bl_label = "Cancel"
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        return _running["job"] is not None

    def execute(self, context):
        _running["job"].cancel()
        return {"FINISHED"}


classes = (PCDANCE_OT_generate, PCDANCE_OT_cancel_generation)
