# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate for Selected Armatures: a crowd, every selected armature its own dance for the song.

The song's analysis and graph are shared (``synthesis.crowd``); each dancer gets its own seed and
the dances differ pairwise by more than ``crowd.MIN_DISTANCE_CM``. Anchors are each armature's own,
or the active armature's for everyone (*Crowd Anchors*). The work runs on the worker like Generate,
progress per dancer, and the actions are written only once every dance is made, in one undo step:
a cancel leaves every dancer as it was.
"""

import time
from dataclasses import dataclass

import bpy

from .generate_ops import UserError, WorkerOperator, apply_result, gather, job_failure


@dataclass
class CrowdRequest:
    """One Request per dancer (the first is the active armature's when it is selected)."""

    requests: list

    @property
    def song(self) -> str:
        return self.requests[0].song


def selected_armatures(context) -> list:
    """The selected armatures, the active one first when it is among them."""
    rigs = [o for o in context.selected_objects if o.type == "ARMATURE"]
    active = context.active_object
    if active in rigs:
        rigs.remove(active)
        rigs.insert(0, active)
    return rigs


def gather_crowd(context) -> CrowdRequest:
    """A Request for every selected armature; raises UserError naming what is wrong."""
    rigs = selected_armatures(context)
    if len(rigs) < 2:
        raise UserError("Select two or more armatures for a crowd (Generate Dance makes one dance)")
    shared = context.scene.pcdance.crowd_anchors == "SHARED"
    active = context.active_object if context.active_object in rigs else rigs[0]
    return CrowdRequest([gather(context, obj, anchors_from=active if shared else None) for obj in rigs])


def run_crowd(crowd: CrowdRequest, progress=None, cancel=None):
    """The core's crowd for the request (never touches bpy); returns a synthesis.crowd.Crowd."""
    from ..pcdance_addon.synthesis.crowd import generate_crowd

    first = crowd.requests[0]
    return generate_crowd(
        first.song,
        len(crowd.requests),
        first.database,
        settings=first.settings,
        anchors=[r.anchors for r in crowd.requests],
        progress=progress,
        cancel=cancel,
        cache_dir=first.cache_dir,
    )


def apply_crowd(context, crowd: CrowdRequest, result, seconds: float) -> str:
    """Write every dancer's action; returns the report."""
    missing = [r.armature for r in crowd.requests if r.armature not in bpy.data.objects]
    if missing:
        return f"Armature(s) {', '.join(missing)} were deleted while generating: nothing was written"
    for request, dance in zip(crowd.requests, result.dances, strict=True):
        apply_result(context, request, dance, seconds)
    costs = result.percent_above_best
    text = (
        f"{len(result.dances)} dancers (seeds {', '.join(map(str, result.seeds))}), the closest two "
        f"{result.closest_cm:.0f} cm apart, costs {min(costs):+.1f} to {max(costs):+.1f} % against the best "
        f"dance, {seconds:.1f} s"
    )
    if result.warnings:
        text += "; " + "; ".join(result.warnings)
    context.scene.pcdance.last_report = text
    return text


def finish_crowd(context, crowd: CrowdRequest, job, started: float):
    failed = job_failure(job)
    if failed:
        return failed
    text = apply_crowd(context, crowd, job.result, time.perf_counter() - started)
    return ("ERROR" if text.startswith("Armature(s)") else "INFO"), text


class PCDANCE_OT_generate_crowd(WorkerOperator, bpy.types.Operator):
    """Give every selected armature its own dance for the song: one analysis, a different seed each,
    all on the beat. One undo step; Esc cancels and leaves every dancer as it was"""

    bl_idname = "pcdance.generate_crowd"
    bl_label = "Generate for Selected Armatures"
    bl_options = {"REGISTER", "UNDO"}

    gather_request = staticmethod(gather_crowd)
    work = staticmethod(run_crowd)
    finish = staticmethod(finish_crowd)

    @staticmethod
    def not_ready(context):
        """Why the button is greyed out, or None."""
        return "Select two or more armatures" if len(selected_armatures(context)) < 2 else None


classes = (PCDANCE_OT_generate_crowd,)
