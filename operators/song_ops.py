# SPDX-License-Identifier: GPL-3.0-or-later
"""The Song panel's buttons: Analyse Song (the analysis itself, on a worker in the UI, is
``scene/song_analysis.py``), Add to Scene, Use Active Sound Strip, Mark Beats; and the song's sound
strip and beat markers, which Generate also writes.
"""

import os

import bpy

from ..pcdance_addon.timing import SONG_START_FRAME
from ..scene.song_analysis import (
    POLL_SECONDS,
    analyse_on_worker,
    analysis_step,
    refresh_song_info,
    song_analysis_running,
    start_song_analysis,
)
from ..scene.timeline import fit_timing, scene_fps, song_end_frame, song_start
from ..scene.tracker_choice import beat_tracker

STRIP_NAME = "PC-Dance Song"
BEAT_MARKER_PREFIX = "PC-Dance beat"  # the beat markers' own names: anchor markers are never touched
NO_AUDIO = "this Blender is built without audio (Audaspace), so the song cannot go in the sequencer"


def song_problem(settings) -> str:
    """Why the Song panel's song cannot be used now, or "": none is chosen, or it cannot be analysed
    (analysed here, at once, if the panel has not done it yet)."""
    if not settings.song:
        return "Choose a song first (PC-Dance panel, Song)"
    if settings.song_duration <= 0 and not refresh_song_info(settings):
        return settings.song_error
    return ""


class PCDANCE_OT_analyse_song(bpy.types.Operator):
    """Analyse the chosen song again: duration, tempo and beat count. Esc cancels"""

    bl_idname = "pcdance.analyse_song"
    bl_label = "Analyse Song"
    bl_options = {"REGISTER"}

    _timer = None

    @classmethod
    def poll(cls, context):
        if song_analysis_running():
            cls.poll_message_set("The song is being analysed")
            return False
        return True

    def invoke(self, context, event):
        """From the UI: the analysis on the worker (the panel shows its progress), Esc stops it."""
        if not analyse_on_worker():
            return self.execute(context)
        settings = context.scene.pcdance
        if not settings.song:
            self.report({"ERROR"}, "Choose a song first (PC-Dance panel, Song)")
            return {"CANCELLED"}
        start_song_analysis(context.scene)
        if context.window is not None:
            self._timer = context.window_manager.event_timer_add(POLL_SECONDS, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        ended = analysis_step(context.scene.pcdance, event.type)
        return {"PASS_THROUGH"} if ended is None else self._end(context, *ended)

    def _end(self, context, level: str, message: str):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        self.report({level}, message)
        return {"FINISHED"} if level == "INFO" else {"CANCELLED"}

    def execute(self, context):
        settings = context.scene.pcdance
        if not settings.song:
            self.report({"ERROR"}, "Choose a song first (PC-Dance panel, Song)")
            return {"CANCELLED"}
        if not refresh_song_info(settings):
            self.report({"ERROR"}, settings.song_error)
            return {"CANCELLED"}
        self.report(
            {"INFO"},
            f"{settings.song_duration:.1f} s, {settings.song_tempo:.0f} bpm, {settings.song_beats} beats",
        )
        return {"FINISHED"}


class PCDANCE_OT_mark_beats(bpy.types.Operator):
    """Put the song's beats on the timeline as markers, on the chosen Beat Grid, to check them against
    the music before generating (earlier beat markers are replaced; anchor and other markers stay)"""

    bl_idname = "pcdance.mark_beats"
    bl_label = "Mark Beats"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if song_analysis_running():
            cls.poll_message_set("The song is being analysed")
            return False
        return True

    def execute(self, context):
        from ..pcdance_addon.music.analysis import analyze_cached
        from ..pcdance_addon.music.beat_grid import BEAT_GRIDS

        scene = context.scene
        settings = scene.pcdance
        problem = song_problem(settings)
        if problem:
            self.report({"ERROR"}, problem)
            return {"CANCELLED"}
        # The panel's own analysis, from the cache: choosing the song already ran it.
        analysis = analyze_cached(bpy.path.abspath(settings.song), beat_tracker()).on_grid(settings.beat_grid)
        placed = set_beat_markers(scene, analysis.beats, scene_fps(scene), song_start(scene))
        grid = BEAT_GRIDS[settings.beat_grid][0]
        self.report({"INFO"}, f"{placed} beat markers ({grid}, {analysis.tempo_bpm:.0f} bpm)")
        return {"FINISHED"}


class PCDANCE_OT_add_song_to_scene(bpy.types.Operator):
    """Put the song in the sequencer as a sound strip at frame 1 and set the frame range to its length"""

    bl_idname = "pcdance.add_song_to_scene"
    bl_label = "Add to Scene"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        settings = scene.pcdance
        problem = song_problem(settings)
        if problem:
            self.report({"ERROR"}, problem)
            return {"CANCELLED"}
        # Asked for: the range and sync follow the song (and count as PC-Dance's for Scene Timing's Auto).
        start = song_start(scene)
        fit_timing(scene, "ALWAYS", song_end_frame(scene_fps(scene), settings.song_duration, start), start)
        if add_song_strip(scene, bpy.path.abspath(settings.song), start=start) is None:
            self.report({"WARNING"}, f"Frames {scene.frame_start}-{scene.frame_end} set, but {NO_AUDIO}")
            return {"FINISHED"}
        self.report({"INFO"}, f"Song on the timeline, frames {scene.frame_start}-{scene.frame_end}")
        return {"FINISHED"}


class PCDANCE_OT_use_sound_strip(bpy.types.Operator):
    """Dance to the sequencer's active sound strip: its file becomes the song, and its start frame the
    song start. Generate then leaves the strip as it is instead of adding the PC-Dance strip"""

    bl_idname = "pcdance.use_sound_strip"
    bl_label = "Use Active Sound Strip"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        editor = context.scene.sequence_editor
        if editor is None or not any(s.type == "SOUND" for s in _all_strips(editor)):
            cls.poll_message_set("The sequencer has no sound strip")
            return False
        return True

    def execute(self, context):
        scene = context.scene
        strip = scene.sequence_editor.active_strip if scene.sequence_editor else None
        if strip is None or strip.type != "SOUND":
            self.report({"ERROR"}, "Select a sound strip in the sequencer (the active strip is the song)")
            return {"CANCELLED"}
        problem = sound_strip_problem(strip)
        if problem:
            self.report({"ERROR"}, problem)
            return {"CANCELLED"}
        settings = scene.pcdance
        settings.song = os.path.normpath(bpy.path.abspath(strip.sound.filepath, library=strip.sound.library))
        settings.song_start_frame = round(strip.frame_start)
        settings.song_strip = strip.name  # after the song: choosing a song by hand forgets the strip
        if settings.song_error:
            self.report({"ERROR"}, f"Sound strip '{strip.name}': {settings.song_error}")
            return {"CANCELLED"}
        name = os.path.basename(settings.song)
        self.report({"INFO"}, f"Dancing to strip '{strip.name}' ({name}) from frame {settings.song_start_frame}")
        return {"FINISHED"}


def sound_strip_problem(strip) -> str:
    """Why a sound strip cannot be the song (its file is packed into the .blend, or missing), or ""."""
    sound = strip.sound
    if sound is None:
        return f"Sound strip '{strip.name}' has no sound"
    if sound.packed_file is not None:
        return (
            f"Sound strip '{strip.name}': its sound is packed into the .blend; unpack it (File > External Data > "
            "Unpack Resources) so the song can be analysed"
        )
    path = bpy.path.abspath(sound.filepath, library=sound.library)
    if not os.path.isfile(path):
        return f"Sound strip '{strip.name}': its file {path} is missing"
    return ""


def _strips(editor):
    # Blender 4.4 added `strips`, 5.0 removed `sequences`.
    return editor.strips if hasattr(editor, "strips") else editor.sequences


def _all_strips(editor):
    """Every strip, inside meta strips too."""
    return editor.strips_all if hasattr(editor, "strips_all") else editor.sequences_all


def song_strip_file(scene) -> tuple[str, int] | None:
    """The file the song strip plays (absolute) and the frame it starts at, or None without one: the
    user's strip chosen with Use Active Sound Strip where it still exists, else the PC-Dance strip."""
    editor = scene.sequence_editor
    if editor is None:
        return None
    own = scene.pcdance.song_strip
    strip = _all_strips(editor).get(own) if own else None
    if strip is None or strip.type != "SOUND":
        strip = _strips(editor).get(STRIP_NAME)
    if strip is None or strip.sound is None:
        return None
    path = bpy.path.abspath(strip.sound.filepath, library=strip.sound.library)
    return os.path.normpath(path), round(strip.frame_start)


def add_song_strip(scene, path: str, sync: bool = True, start: int = SONG_START_FRAME):
    """The song as the scene's one PC-Dance sound strip from frame ``start`` (an earlier one is
    replaced), with audio-synced playback unless ``sync`` is False (the scene's own sync mode kept).

    Returns the strip, or None when this Blender has no audio support (the bpy module of 4.2 has
    none): the caller says so, and nothing else changes.
    """
    if not bpy.app.build_options.audaspace:
        return None
    editor = scene.sequence_editor or scene.sequence_editor_create()
    strips = _strips(editor)
    old = strips.get(STRIP_NAME)
    if old is not None:
        strips.remove(old)
    # Its own channel above the user's strips, so nothing of theirs is overlapped or moved.
    channel = max((s.channel for s in strips), default=0) + 1
    strip = strips.new_sound(STRIP_NAME, path, channel, start)
    if sync:
        scene.sync_mode = "AUDIO_SYNC"
    return strip


def set_beat_markers(scene, beats, fps: float, start: int = SONG_START_FRAME) -> int:
    """The song's beats (seconds) as timeline markers named ``PC-Dance beat N``; earlier beat markers replaced.

    Only markers with that prefix are removed, so the anchor markers and the user's own stay. A beat
    lands on the scene frame nearest to it. Returns the number of markers placed.
    """
    from ..pcdance_addon.timing import song_frame

    markers = scene.timeline_markers
    for marker in [m for m in markers if m.name.startswith(BEAT_MARKER_PREFIX)]:
        markers.remove(marker)
    for k, seconds in enumerate(beats):
        markers.new(f"{BEAT_MARKER_PREFIX} {k + 1}", frame=song_frame(float(seconds), fps, start))
    return len(beats)


classes = (PCDANCE_OT_analyse_song, PCDANCE_OT_add_song_to_scene, PCDANCE_OT_use_sound_strip, PCDANCE_OT_mark_beats)
