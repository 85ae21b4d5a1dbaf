# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate Dance: the song's dance on the active armature, in a new action.

From the UI it runs modal: the core works on a worker thread (``pcdance_addon.jobs``), the status
bar shows progress and Esc (or the panel's Cancel) stops it with the scene untouched. From a
script or batch mode ``execute`` runs the same steps synchronously. Either way the scene is only
changed at the end, in one step on the main thread, so a failure or cancel leaves nothing behind.
"""

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import bpy
import numpy as np

from ..pcdance_addon.timing import SONG_START_FRAME, TARGET_FPS, song_seconds
from ..scene.timeline import scene_fps, song_end_frame, song_start
from ..scene.tracker_choice import beat_tracker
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
    cache_dir: str | None = None  # the motion-graph cache: the extension's user folder
    key_tolerance: object = None  # Key Reduction's rig.key_reduction.KeyTolerance, None: every frame keyed
    start_frame: int = SONG_START_FRAME  # the scene frame the song starts at (Song Start)


def extension_cache_dir(kind: str) -> str | None:
    """``kind`` under the extension's user folder (``bpy.utils.extension_path_user``), created.

    None when the add-on was loaded as a plain package (batch.py from a source checkout), so the
    core's own cache folder is used.
    """
    package = __package__.rpartition(".")[0]
    try:
        return bpy.utils.extension_path_user(package, path=kind, create=True)
    except ValueError:
        return None


class UserError(Exception):
    """A setting the user must fix; the message says which and how."""


def gather(context, obj=None, anchors_from=None) -> Request:
    """Read and check the scene's settings, the armature (the active one unless ``obj``) and the anchors
    (of ``anchors_from``, by default the armature itself); raise UserError if unusable."""
    from ..pcdance_addon.errors import SettingError
    from ..pcdance_addon.rig.root_bone import root_bone
    from ..pcdance_addon.synthesis.anchors import Anchor
    from ..scene.rig_binding import RigError, anchor_to_canonical, binding_for
    from ..scene.rigify_ik import check_ik_controls

    scene = context.scene
    settings = scene.pcdance
    obj = obj or active_armature(context)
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
        synthesis.beat_tracker = beat_tracker(context)
        synthesis.check()
        key_tolerance = settings.key_tolerance()
        if key_tolerance is not None:
            key_tolerance.check()
        if settings.root_motion == "ROOT_BONE":
            root_bone(binding)  # a rig without one is refused before the work starts
        check_ik_controls(obj, settings.rig_controls)
    except SettingError as exc:
        raise UserError(str(exc)) from exc
    fps = scene_fps(scene)
    start = song_start(scene)
    anchors = []
    source = anchors_from or obj
    source_binding = binding if source is obj else binding_for(source)
    for anchor in source.pcdance_anchors:
        if not anchor.enabled:
            continue
        if anchor.frame < start:
            raise UserError(f"Anchor at frame {anchor.frame} is before the song starts (frame {start}, Song Start)")
        pose = anchor_to_canonical(source_binding, anchor)
        anchors.append(Anchor(song_seconds(anchor.frame, fps, start), pose, f"at frame {anchor.frame}"))
    return Request(
        armature=obj.name,
        binding=binding,
        song=bpy.path.abspath(settings.song),
        database=bpy.path.abspath(settings.database) if settings.database else None,
        settings=synthesis,
        anchors=anchors,
        fps=fps,
        cache_dir=extension_cache_dir("graphs"),
        key_tolerance=key_tolerance,
        start_frame=start,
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
        cache_dir=request.cache_dir,
    )


def delivered_motion(settings, motion):
    """The dance on the canonical skeleton (the BVH) as the scene's Root Motion asks for it: in place
    for In Place; as danced otherwise (the skeleton has no root bone to carry the travel)."""
    from ..pcdance_addon.motion.root_motion import in_place

    return in_place(motion) if settings.root_motion == "IN_PLACE" else motion


def write_dance(obj, request: Request, dance, settings, name: str):
    """The dance into a new action on ``obj`` as the scene's After Generate options ask (Key
    Reduction, Root Motion, Rig Controls); returns (action, retargeted motion, keys, bones switched
    to quaternions)."""
    from ..scene.action_writer import write_action
    from ..scene.rigify_ik import bake_ik_controls

    # Key Reduction keeps a key on every beat and every anchor (frames from the song's start).
    keep = [round(t * request.fps) for t in dance.analysis.beats] + [
        round(a.time * request.fps) for a in request.anchors
    ]
    action, moved, keys, switched = write_action(
        obj,
        dance.result.motion,
        request.fps,
        name,
        request.binding,
        request.start_frame,
        request.key_tolerance,
        keep,
        settings.root_motion,
    )
    if settings.rig_controls != "FK":
        frames = request.start_frame + np.arange(moved.quats.shape[0], dtype=np.float64)
        keys += bake_ik_controls(obj, action, frames, request.key_tolerance, keep)
    return action, moved, keys, switched


def apply_result(context, request: Request, dance, seconds: float) -> str:
    """Write the dance into a new action on the armature, set the frame range; returns the report.

    With Song in Sequencer on (the default), the PC-Dance strip plays the song danced (a strip
    holding another file is replaced), so Play is heard. Scene Timing decides whether the frame
    range and sync mode follow the dance (``timeline.fit_timing``). Beat Markers and Push to NLA are
    opt-in.
    """
    from ..pcdance_addon.motion.foot_lock import describe_feet
    from ..pcdance_addon.music.beat_grid import AS_TRACKED, describe_grid
    from ..pcdance_addon.rig.root_bone import root_bone
    from ..pcdance_addon.synthesis.beat_sync import describe_sync
    from ..scene.action_writer import push_to_nla
    from ..scene.rig_binding import constrained_bones
    from ..scene.rigify_ik import set_switches
    from ..scene.takes import add_take
    from ..scene.timeline import fit_timing
    from .song_ops import NO_AUDIO, add_song_strip, set_beat_markers, song_strip_file

    scene = context.scene
    settings = scene.pcdance
    obj = bpy.data.objects[request.armature]
    motion = dance.result.motion
    action, moved, keys, switched = write_dance(obj, request, dance, settings, f"Dance {Path(request.song).stem}")
    add_take(obj, action, request.song, request.settings, settings.preset)
    start = request.start_frame
    timed = fit_timing(scene, settings.scene_timing, song_end_frame(request.fps, motion.duration, start), start)
    r = dance.result
    text = f"'{action.name}' (take {len(obj.pcdance_takes)}): {len(r.path)} units, {len(r.cuts)} cuts"
    if request.key_tolerance is not None:
        every = moved.quats.shape[0] * (4 * moved.quats.shape[1] + 3)
        text += f", {keys:,} keys ({every / max(keys, 1):.1f} times fewer than a key on every frame)"
    if r.anchor_error_cm:
        text += f", {len(r.anchor_error_cm)} anchors hit within {max(a for _, a in r.anchor_error_cm):.2g} cm"
    if r.variation:
        text += f", variation {r.variation['percent_above_best']:+.1f} % cost against the best"
    text += f", {seconds:.1f} s"
    if request.settings.style != "music":
        text += f"; danced as {request.settings.style} (chosen, not the music's style)"
    if request.settings.beat_grid != AS_TRACKED:
        text += f"; {describe_grid(request.settings.beat_grid, dance.analysis.beats, dance.analysis.tempo_bpm)}"
    if r.beat_sync:
        text += f"; beat sync: {describe_sync(r.beat_sync)}"
    if r.feet:
        text += f"; {describe_feet(r.feet)}"
    if r.repetition.get("note"):
        text += f"; warning: {r.repetition['note']}"
    if request.binding.family != "pcdance":
        text += f"; retargeted ({request.binding.family}), feet lifted up to {moved.foot_lift_cm:.1f} cm"
    if settings.root_motion == "IN_PLACE":
        text += "; in place (no ground travel or turning)"
    elif settings.root_motion == "ROOT_BONE":
        text += f"; travel and turning on the root bone '{request.binding.rig.bone_names[root_bone(request.binding)]}'"
    if switched:
        text += f"; {', '.join(switched[:3])}{' and more' if len(switched) > 3 else ''} switched to quaternions"
    switches = set_switches(obj, settings.rig_controls) if request.binding.family == "rigify_fk" else ""
    if switches:
        text += f"; {switches}"
    if settings.push_to_nla:
        track = push_to_nla(obj, action, f"PC-Dance {Path(request.song).stem}", start)
        text += f"; in NLA track '{track.name}'"
    # The strip always holds the song that was danced: one holding another file is replaced.
    playing = song_strip_file(scene)
    if settings.song_to_sequencer and playing != (os.path.normpath(request.song), start):
        if add_song_strip(scene, request.song, sync=timed, start=start) is None:
            text += f"; {NO_AUDIO}"
        elif playing is not None and playing[0] != os.path.normpath(request.song):
            text += f"; the song strip now plays {Path(request.song).name} (it played {Path(playing[0]).name})"
    if not timed:
        text += (
            f"; the scene's frame range {scene.frame_start}-{scene.frame_end} and sync mode were kept "
            "(Scene Timing: Always to fit them to the dance)"
        )
    if settings.beat_markers:
        text += f"; {set_beat_markers(scene, dance.analysis.beats, request.fps, start)} beat markers"
    constrained = constrained_bones(obj, request.binding)
    if constrained:
        text += f"; warning: constraints on {', '.join(constrained[:3])} override the keys: mute them to see the dance"
    settings.last_report = text
    return text


def job_failure(job):
    """(level, message) when the worker was cancelled or failed, else None."""
    from ..pcdance_addon.errors import Cancelled, PCDanceError

    if job.cancelled or isinstance(job.error, Cancelled):
        return "WARNING", "Generation cancelled: nothing was changed"
    if isinstance(job.error, PCDanceError | ValueError | OSError):
        return "ERROR", str(job.error)
    if job.error is not None:
        return "ERROR", f"Generation failed: {type(job.error).__name__}: {job.error}"
    return None


def finish_generation(context, request: Request, job, started: float):
    """End of a modal run: (report level, message). Writes only when the job finished cleanly."""
    failed = job_failure(job)
    if failed:
        return failed
    if request.armature not in bpy.data.objects:
        return "ERROR", f"Armature '{request.armature}' was deleted while generating: nothing was written"
    dance, _db = job.result
    return "INFO", apply_result(context, request, dance, time.perf_counter() - started)


class GenerationRun:
    """One modal generation: the worker, its timer and the UI state, apart from the operator object.

    The operator's invoke, modal and cancel hand their work to this, so a test can drive the whole
    modal path in the bpy module (which has no window to run a modal handler in).
    """

    def __init__(self, request, work=None, finish=None):
        self.request = request
        self.work = work or run_core  # the worker's function of the request
        self.finish = finish or finish_generation  # (context, request, job, started) -> (level, message)
        self.job = None
        self.timer = None
        self.started = 0.0

    def start(self, context) -> None:
        """Start the worker and the progress timer; the Generate button greys out."""
        from ..pcdance_addon.jobs import BackgroundJob

        self.started = time.perf_counter()
        self.job = BackgroundJob(self.work, self.request).start()
        _running["job"] = self.job
        context.scene.pcdance.running = True
        context.scene.pcdance.running_progress = 0.0
        wm = context.window_manager
        wm.progress_begin(0, 100)
        if context.window is not None:
            self.timer = wm.event_timer_add(0.2, window=context.window)

    def tick(self, context):
        """A timer event: progress while the worker runs; (level, message) once it has ended and been written."""
        if not self.job.done:
            context.window_manager.progress_update(int(100 * self.job.fraction))
            if context.scene is not None:  # the panel's progress bar
                context.scene.pcdance.running_progress = self.job.fraction
                context.scene.pcdance.running_stage = self.job.stage or ""
            if context.area:
                context.area.header_text_set(f"PC-Dance: {self.job.stage} {100 * self.job.fraction:.0f}% (Esc)")
            return None
        self.end(context)
        return self.finish(context, self.request, self.job, self.started)

    def cancel(self, context) -> None:
        """Stop the worker and end the run (Blender dropping the operator: a file load, the window closing)."""
        self.job.cancel()
        self.end(context)

    def end(self, context) -> None:
        wm = context.window_manager
        if self.timer is not None:
            wm.event_timer_remove(self.timer)
            self.timer = None
        wm.progress_end()
        if context.area:
            context.area.header_text_set(None)
        if _running["job"] is self.job:
            _running["job"] = None
        if context.scene is not None:
            context.scene.pcdance.running = False


class WorkerOperator:
    """Execute (synchronous, for scripts and batch) and invoke, modal and cancel (on the worker, for the
    UI) of a job made of three steps, which the operator class names (with ``not_ready(context)``, why
    its button is greyed out or None): ``gather_request(context)``
    reads the scene or raises UserError, ``work(request, progress, cancel)`` is the core's part and
    never touches bpy, ``finish(context, request, job, started)`` writes the result and gives
    (level, message). Both paths end in ``finish``, so they write and report the same."""

    _run = None

    @classmethod
    def poll(cls, context):
        if _running["job"] is not None:
            cls.poll_message_set("A dance is being generated (Esc or Cancel stops it)")
            return False
        problem = cls.not_ready(context)
        if problem:
            cls.poll_message_set(problem)
            return False
        return True

    def execute(self, context):
        from ..pcdance_addon.jobs import BackgroundJob

        started = time.perf_counter()
        try:
            request = self.gather_request(context)
        except UserError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, 100)
        try:
            job = BackgroundJob(self.work, request).run_here(lambda stage, f: wm.progress_update(int(100 * f)))
        finally:
            wm.progress_end()
        level, message = self.finish(context, request, job, started)
        self.report({level}, message)
        return {"FINISHED"} if level == "INFO" else {"CANCELLED"}

    def invoke(self, context, event):
        try:
            self._run = GenerationRun(self.gather_request(context), work=self.work, finish=self.finish)
        except UserError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._run.start(context)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            # Esc is this job's: the worker stops within one music unit or one song chunk, and the
            # key goes no further (it would cancel other tools too).
            self._run.job.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        ended = self._run.tick(context)
        if ended is None:
            return {"PASS_THROUGH"}
        level, message = ended
        self.report({level}, message)
        return {"FINISHED"} if level == "INFO" else {"CANCELLED"}

    def cancel(self, context):
        """Blender ends a modal operator this way, without its last modal event, when a file is
        loaded or the window closes: stop the worker, free the timer and the Generate button."""
        if self._run is not None:
            self._run.cancel(context)


class PCDANCE_OT_generate(WorkerOperator, bpy.types.Operator):
    """Analyse the song, search the motion database and write the dance into a new action on the active armature,
    listed as a take. The previous action is kept. Esc cancels"""

    bl_idname = "pcdance.generate"
    bl_label = "Generate Dance"
    # One undo step, but not REGISTER: Repeat Last and Adjust Last Operation would rerun it
    # synchronously, freezing the UI for the whole generation.
    bl_options = {"UNDO"}

    gather_request = staticmethod(gather)
    work = staticmethod(run_core)
    finish = staticmethod(finish_generation)

    @staticmethod
    def not_ready(context):
        """Why the button is greyed out, or None: no armature (the workflow's first step), or no song yet."""
        if active_armature(context) is None:
            return "Select an armature to dance (or use Create Dancer)"
        return "Choose a song first (PC-Dance panel, Song)" if not context.scene.pcdance.song else None


def stop_running_jobs() -> None:
    """Cancel the generation and the song analysis running on workers (a file is being loaded)."""
    from ..scene.song_analysis import stop_song_analysis

    job = _running["job"]
    if job is not None:
        job.cancel()
        _running["job"] = None
    stop_song_analysis()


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
