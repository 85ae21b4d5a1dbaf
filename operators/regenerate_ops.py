# SPDX-License-Identifier: GPL-3.0-or-later
"""Regenerate Range: a new dance between two frames of the selected take, the rest key for key.

The new dance is the whole pipeline's, for the take's seed plus one (so it is another variation),
run on the worker like Generate. Its frames in the range replace the take's, with a crossfade at
each edge (``scene/range_splice.py``, ``synthesis/regenerate.py``), in a copy of the take's action
that becomes a new take: the old take stays, to compare or to go back to.
"""

import os
import time
from dataclasses import dataclass

import bpy

from .active_armature import active_armature
from .generate_ops import Request, UserError, WorkerOperator, gather, job_failure, run_core, write_dance


@dataclass
class RangeRequest:
    """A generation request, the take it regenerates and the frames."""

    request: Request
    take_action: str
    start: int
    end: int
    last: int  # the take's last frame


def regenerate_frames(scene) -> tuple[int, int]:
    """The range to regenerate: the preview range where Use Preview Range is on, else the panel's."""
    settings = scene.pcdance
    if settings.regenerate_use_preview and scene.use_preview_range:
        return scene.frame_preview_start, scene.frame_preview_end
    return settings.regenerate_start, settings.regenerate_end


def gather_range(context) -> RangeRequest:
    from ..pcdance_addon.errors import SettingError
    from ..pcdance_addon.synthesis.regenerate import check_range

    obj = active_armature(context)
    if obj is None or not len(obj.pcdance_takes):
        raise UserError("Regenerate Range works on a take: Generate a dance first")
    take = obj.pcdance_takes[min(max(obj.pcdance_take_index, 0), len(obj.pcdance_takes) - 1)]
    if take.action is None:
        raise UserError(f"Take '{take.name}' has no action any more: choose another take")
    request = gather(context, obj)
    if take.song and os.path.basename(request.song) != take.song:
        raise UserError(
            f"Take '{take.name}' was danced to {take.song}, not {os.path.basename(request.song)}: choose that song "
            "to regenerate part of it"
        )
    request.settings.seed = take.seed + 1
    start, end = regenerate_frames(context.scene)
    last = int(round(take.action.frame_range[1]))
    try:
        check_range(start, end, request.start_frame, last, request.fps)
    except SettingError as exc:
        raise UserError(str(exc)) from None
    return RangeRequest(request, take.action.name, start, end, last)


def work_range(job: RangeRequest, progress=None, cancel=None):
    return run_core(job.request, progress, cancel)


def finish_range(context, job_request: RangeRequest, job, started: float):
    """Write the new dance, splice its range into a copy of the take, list it as a new take."""
    from ..pcdance_addon.synthesis.regenerate import CROSSFADE_FRAMES
    from ..scene.range_splice import splice_range
    from ..scene.takes import add_take, play_take, take_index

    failed = job_failure(job)
    if failed:
        return failed
    request = job_request.request
    obj = bpy.data.objects.get(request.armature)
    take_action = bpy.data.actions.get(job_request.take_action)
    if obj is None or take_action is None:
        return "ERROR", "The armature or its take was deleted while generating: nothing was written"
    dance, _db = job.result
    settings = context.scene.pcdance
    start, end = job_request.start, job_request.end
    fresh, *_ = write_dance(obj, request, dance, settings, f"{take_action.name} (new {start}-{end})")
    try:
        spliced = splice_range(
            obj, take_action, fresh, start, end, CROSSFADE_FRAMES, request.start_frame, job_request.last,
            f"{take_action.name} {start}-{end}",
        )  # fmt: skip
    finally:
        bpy.data.actions.remove(fresh)
    add_take(obj, spliced, request.song, request.settings, settings.preset)
    play_take(obj, take_index(obj, spliced))
    seconds = time.perf_counter() - started
    text = (
        f"'{spliced.name}' (take {len(obj.pcdance_takes)}): frames {start}-{end} regenerated with seed "
        f"{request.settings.seed}; crossfaded over {CROSSFADE_FRAMES} frames each side, the take's own keys "
        f"before {start - CROSSFADE_FRAMES} and after {end + CROSSFADE_FRAMES}; {seconds:.1f} s"
    )
    settings.last_report = text
    return "INFO", text


class PCDANCE_OT_regenerate_range(WorkerOperator, bpy.types.Operator):
    """Dance the frames of the range anew (the selected take's seed plus one), crossfaded into the take at
    its edges, as a new take. Esc cancels"""

    bl_idname = "pcdance.regenerate_range"
    bl_label = "Regenerate Range"
    bl_options = {"UNDO"}  # as Generate: never rerun by Repeat Last

    gather_request = staticmethod(gather_range)
    work = staticmethod(work_range)
    finish = staticmethod(finish_range)

    @staticmethod
    def not_ready(context):
        obj = active_armature(context)
        if obj is None or not len(obj.pcdance_takes):
            return "Generate a dance first: Regenerate Range works on a take"
        return None


classes = (PCDANCE_OT_regenerate_range,)
