# SPDX-License-Identifier: GPL-3.0-or-later
"""The song: its analysis shown in the panel, and a sound strip in the sequencer for playback."""

import bpy

from ..pcdance_addon.timing import SONG_START_FRAME
from ..scene.timeline import scene_fps, song_end_frame

STRIP_NAME = "PC-Dance Song"


def refresh_song_info(settings) -> bool:
    """Analyse ``settings.song`` and fill the song fields; a problem goes to ``song_error``. True on success."""
    from ..pcdance_addon.errors import PCDanceError
    from ..pcdance_addon.music.analysis import analyze_cached

    settings.song_duration, settings.song_tempo, settings.song_beats = 0.0, 0.0, 0
    settings.song_tracker, settings.song_error = "", ""
    if not settings.song:
        return False
    try:
        analysis = analyze_cached(bpy.path.abspath(settings.song))
    except PCDanceError as exc:
        settings.song_error = str(exc)
        return False
    settings.song_duration = analysis.duration
    settings.song_tempo = analysis.tempo_bpm
    settings.song_beats = len(analysis.beats)
    settings.song_tracker = analysis.tracker
    return True


class PCDANCE_OT_analyse_song(bpy.types.Operator):
    """Analyse the chosen song again: duration, tempo and beat count"""

    bl_idname = "pcdance.analyse_song"
    bl_label = "Analyse Song"
    bl_options = {"REGISTER"}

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


class PCDANCE_OT_add_song_to_scene(bpy.types.Operator):
    """Put the song in the sequencer as a sound strip at frame 1 and set the frame range to its length"""

    bl_idname = "pcdance.add_song_to_scene"
    bl_label = "Add to Scene"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        settings = scene.pcdance
        if not settings.song:
            self.report({"ERROR"}, "Choose a song first (PC-Dance panel, Song)")
            return {"CANCELLED"}
        if settings.song_duration <= 0 and not refresh_song_info(settings):
            self.report({"ERROR"}, settings.song_error)
            return {"CANCELLED"}
        add_song_strip(scene, bpy.path.abspath(settings.song))
        scene.frame_start = SONG_START_FRAME
        scene.frame_end = song_end_frame(scene_fps(scene), settings.song_duration)
        self.report({"INFO"}, f"Song on the timeline, frames {scene.frame_start}-{scene.frame_end}")
        return {"FINISHED"}


def add_song_strip(scene, path: str):
    """The song as the scene's one PC-Dance sound strip (an earlier one is replaced), audio-synced playback."""
    editor = scene.sequence_editor or scene.sequence_editor_create()
    # Blender 4.4 added `strips`, 5.0 removed `sequences`.
    strips = editor.strips if hasattr(editor, "strips") else editor.sequences
    old = strips.get(STRIP_NAME)
    if old is not None:
        strips.remove(old)
    # Its own channel above the user's strips, so nothing of theirs is overlapped or moved.
    channel = max((s.channel for s in strips), default=0) + 1
    strip = strips.new_sound(STRIP_NAME, path, channel, SONG_START_FRAME)
    scene.sync_mode = "AUDIO_SYNC"
    return strip


classes = (PCDANCE_OT_analyse_song, PCDANCE_OT_add_song_to_scene)
