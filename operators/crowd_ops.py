# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate for Selected Armatures: a crowd, every selected armature its own dance for the song.

The song's analysis and graph are shared (``synthesis.crowd.dances``); each dancer gets its own seed and
the dances differ pairwise by more than ``crowd.MIN_DISTANCE_CM``. Anchors are each armature's own,
or the active armature's for everyone (*Crowd Anchors*). The work runs on the worker like Generate,
progress per dancer, and the actions are written only once every dance is made, in one undo step:
a cancel leaves every dancer as it was. *Unison* ranges (scene frames) are where every dancer dances
the first dancer's (the active armature's) dance, each from its own place.
"""

import time
from dataclasses import dataclass

import bpy

from ..pcdance_addon.timing import song_seconds
from ..scene.timeline import scene_fps, song_start
from .generate_ops import UserError, WorkerOperator, apply_result, gather, job_failure

UNISON_DEFAULT_SECONDS = 4.0  # a new unison range's length: two bars at 120 bpm


@dataclass
class CrowdRequest:
    """One Request per dancer (the first is the active armature's when it is selected), and the
    unison ranges in song seconds."""

    requests: list
    unison: tuple = ()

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
    requests = [gather(context, obj, anchors_from=active if shared else None) for obj in rigs]
    return CrowdRequest(requests, unison_of(context.scene))


def unison_of(scene) -> tuple:
    """The scene's enabled unison ranges in song seconds; raises UserError naming a range that is
    not a range of the song's frames (the core checks them against the song's length)."""
    fps, start = scene_fps(scene), song_start(scene)
    out = []
    for k, item in enumerate(scene.pcdance.unison_ranges, start=1):
        if not item.enabled:
            continue
        if item.start < start:
            raise UserError(f"Unison range {k} starts at frame {item.start}, before the song (frame {start})")
        if item.end <= item.start:
            raise UserError(f"Unison range {k} (frames {item.start} to {item.end}) ends before it starts")
        out.append((song_seconds(item.start, fps, start), song_seconds(item.end, fps, start)))
    return tuple(out)


def run_crowd(crowd: CrowdRequest, progress=None, cancel=None):
    """The core's crowd for the request (never touches bpy); returns a synthesis.crowd.dances.Crowd."""
    from ..pcdance_addon.synthesis.crowd.dances import generate_crowd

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
        unison=crowd.unison,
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
    synced = [d.result.beat_sync for d in result.dances if "warning" not in d.result.beat_sync]
    if synced and all("matched" in sync for sync in synced):
        hits = [sync["matched"] for sync in synced]
        text += f"; a step on {min(hits)} to {max(hits)} of the song's {synced[0]['music_beats']} beats"
    if result.unison:
        spans = ", ".join(f"{a:.1f} to {b:.1f} s" for a, b in result.unison)
        text += f"; in unison over {spans}"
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
    # One undo step, but not REGISTER: Repeat Last and Adjust Last Operation would rerun it
    # synchronously, freezing the UI for the whole generation.
    bl_options = {"UNDO"}

    gather_request = staticmethod(gather_crowd)
    work = staticmethod(run_crowd)
    finish = staticmethod(finish_crowd)

    @staticmethod
    def not_ready(context):
        """Why the button is greyed out, or None."""
        return "Select two or more armatures" if len(selected_armatures(context)) < 2 else None


class PCDANCE_OT_add_unison_range(bpy.types.Operator):
    """Add a unison range from the current frame: there every dancer of the crowd dances the active
    armature's dance"""

    bl_idname = "pcdance.add_unison_range"
    bl_label = "Add Unison Range"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        item = scene.pcdance.unison_ranges.add()
        item.start = max(scene.frame_current, song_start(scene))
        item.end = item.start + int(round(UNISON_DEFAULT_SECONDS * scene_fps(scene)))
        return {"FINISHED"}


class PCDANCE_OT_remove_unison_range(bpy.types.Operator):
    """Remove this unison range"""

    bl_idname = "pcdance.remove_unison_range"
    bl_label = "Remove Unison Range"
    bl_options = {"REGISTER", "UNDO"}

    index: bpy.props.IntProperty(default=0)

    def execute(self, context):
        ranges = context.scene.pcdance.unison_ranges
        if not 0 <= self.index < len(ranges):
            self.report({"ERROR"}, f"No unison range {self.index + 1}")
            return {"CANCELLED"}
        ranges.remove(self.index)
        return {"FINISHED"}


classes = (PCDANCE_OT_generate_crowd, PCDANCE_OT_add_unison_range, PCDANCE_OT_remove_unison_range)
