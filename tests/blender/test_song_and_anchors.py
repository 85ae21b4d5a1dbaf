# SPDX-License-Identifier: GPL-3.0-or-later
"""The Song and Anchor Poses panels' operators, and the anchor round trip through Generate."""

import importlib
import math
import os
import re

import bpy
import numpy as np
import pytest
from mathutils import Quaternion, Vector

from tests.blender.keys import fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _dancer():
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    return bpy.context.active_object


def _strips(scene):
    editor = scene.sequence_editor
    return editor.strips if hasattr(editor, "strips") else editor.sequences


def test_choosing_a_song_shows_its_duration_tempo_and_beats(fresh_scene):
    settings = bpy.context.scene.pcdance
    settings.song = str(SONG)
    assert abs(settings.song_duration - 12.0) < 0.05
    assert 60 < settings.song_tempo < 200 and settings.song_beats >= 12 and settings.song_error == ""
    # The style line: one of the training data's four styles, with the classifier's confidence (or
    # "unsure:" and the two likeliest), and the bar length it was told from.
    style = settings.song_style
    assert re.fullmatch(r"Style: (unsure: )?(cha-cha|rumba|tango|waltz) \(?\d+ %.*", style), style
    assert settings.song_beats_per_bar in (3, 4)
    assert bpy.ops.pcdance.analyse_song() == {"FINISHED"}


def test_the_beat_tracker_preference_chooses_the_tracker_the_panel_names(fresh_scene, installed):
    beats = importlib.import_module(f"{installed}.pcdance_addon.music.trackers")
    prefs = bpy.context.preferences.addons[installed].preferences
    settings = bpy.context.scene.pcdance
    settings.song = str(SONG)
    assert settings.song_tracker == beats.BEATNET and "CC BY 4.0" in settings.song_tracker
    default_beats = settings.song_beats
    try:
        prefs.beat_tracker = "librosa"
        settings.song = ""
        settings.song = str(SONG)
        assert settings.song_tracker == beats.LIBROSA
        assert settings.song_beats != default_beats  # librosa hears the clip at madmom's 187 bpm
    finally:
        prefs.beat_tracker = "beatnet"


def test_an_unreadable_song_is_named_in_the_panel_and_the_report(fresh_scene, tmp_path):
    bad = tmp_path / "broken.ogg"
    bad.write_bytes(b"OggS not really")
    settings = bpy.context.scene.pcdance
    settings.song = str(bad)
    assert "broken.ogg" in settings.song_error and settings.song_duration == 0.0
    with pytest.raises(RuntimeError, match="broken.ogg"):
        bpy.ops.pcdance.analyse_song()
    with pytest.raises(RuntimeError, match="broken.ogg"):
        bpy.ops.pcdance.add_song_to_scene()
    editor = bpy.context.scene.sequence_editor
    assert editor is None or len(_strips(bpy.context.scene)) == 0


AUDIO = bpy.app.build_options.audaspace  # the bpy module of 4.2 is built without audio


def test_add_to_scene_puts_a_sound_strip_at_frame_1_and_sets_the_range(fresh_scene):
    scene = bpy.context.scene
    scene.render.fps = 24
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.add_song_to_scene() == {"FINISHED"}
    assert bpy.ops.pcdance.add_song_to_scene() == {"FINISHED"}  # again: replaced, not doubled
    assert scene.frame_start == 1 and scene.frame_end == 12 * 24
    if not AUDIO:  # the range is set and nothing else changes; the report says why
        assert scene.sequence_editor is None or len(_strips(scene)) == 0
        return
    strips = [s for s in _strips(scene) if s.type == "SOUND"]
    assert len(strips) == 1 and strips[0].frame_start == 1
    assert abs(strips[0].frame_final_duration - 12 * 24) <= 1
    assert scene.sync_mode == "AUDIO_SYNC"


def test_generate_puts_the_song_in_the_sequencer_once_and_the_setting_turns_it_off(fresh_scene):
    scene = bpy.context.scene
    _dancer()
    scene.pcdance.song = str(SONG)
    assert scene.pcdance.song_to_sequencer is True  # on by default: Play is heard
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    if AUDIO:
        assert [s.name for s in _strips(scene)] == ["PC-Dance Song"]
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        assert [s.name for s in _strips(scene)] == ["PC-Dance Song"]  # one strip, not one per Generate
    else:
        assert "without audio" in scene.pcdance.last_report
        assert scene.sequence_editor is None or len(_strips(scene)) == 0
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    _dancer()
    scene.pcdance.song, scene.pcdance.song_to_sequencer = str(SONG), False
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert scene.sequence_editor is None or len(_strips(scene)) == 0


def test_the_song_strip_always_holds_the_song_that_was_danced(fresh_scene, tmp_path):
    """Generate with one song, then another: the strip plays the second (it kept the first before)."""
    import shutil

    scene = bpy.context.scene
    _dancer()
    other = tmp_path / "other song.ogg"
    shutil.copy(SONG, other)
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    scene.pcdance.song = str(other)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    if not AUDIO:
        pytest.skip("this Blender has no audio: no strip to hold a song")
    (strip,) = [s for s in _strips(scene) if s.name == "PC-Dance Song"]
    assert os.path.samefile(bpy.path.abspath(strip.sound.filepath), other)
    assert "the song strip now plays other song.ogg (it played xmoto_madeirastew_trim.ogg)" in scene.pcdance.last_report


def test_scene_timing_keeps_a_frame_range_the_user_set(fresh_scene):
    """Auto (the default) fits a new scene's range to the dance and keeps one the user set; Always fits
    it anyway, Never leaves even a new scene's."""
    scene = bpy.context.scene
    scene.render.fps = 24
    _dancer()
    scene.pcdance.song = str(SONG)
    end = 12 * 24
    assert (scene.frame_start, scene.frame_end) == (1, 250) and scene.pcdance.scene_timing == "AUTO"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end) == (1, end) and scene.sync_mode == "AUDIO_SYNC"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}  # PC-Dance's own range: still its to change
    assert (scene.frame_start, scene.frame_end) == (1, end)
    scene.frame_start, scene.frame_end, scene.sync_mode = 10, 500, "NONE"  # the user's
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end, scene.sync_mode) == (10, 500, "NONE")
    assert "frame range 10-500 and sync mode were kept" in scene.pcdance.last_report
    scene.pcdance.scene_timing = "ALWAYS"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end) == (1, end) and scene.sync_mode == "AUDIO_SYNC"
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    _dancer()
    scene.pcdance.song, scene.pcdance.scene_timing = str(SONG), "NEVER"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end) == (1, 250)


def test_the_song_start_shifts_the_dance_strip_markers_and_range_together(fresh_scene):
    scene = bpy.context.scene
    scene.render.fps = 24
    obj = _dancer()
    scene.pcdance.song, scene.pcdance.beat_markers = str(SONG), True
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    frames = [1, 40, 200]

    def pose_at(frame):
        scene.frame_set(frame)
        return np.array([np.array(b.matrix) for b in obj.pose.bones])

    before = [pose_at(f) for f in frames]
    beats = sorted(m.frame for m in scene.timeline_markers if m.name.startswith("PC-Dance beat"))
    scene.pcdance.song_start_frame = 101
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    for f, pose in zip(frames, before, strict=True):
        assert np.abs(pose_at(f + 100) - pose).max() < 1e-5  # the same dance, 100 frames later
    assert (scene.frame_start, scene.frame_end) == (101, 100 + 12 * 24)
    shifted = sorted(m.frame for m in scene.timeline_markers if m.name.startswith("PC-Dance beat"))
    assert shifted == [b + 100 for b in beats]
    if AUDIO:
        (strip,) = [s for s in _strips(scene) if s.name == "PC-Dance Song"]
        assert strip.frame_start == 101
    # Anchors count from the song's start: one before it is refused, by name.
    scene.frame_set(60)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    with pytest.raises(RuntimeError, match="Anchor at frame 60 is before the song starts \\(frame 101, Song Start\\)"):
        bpy.ops.pcdance.generate()


def test_generate_is_greyed_out_with_the_reason_until_there_is_a_song(fresh_scene):
    _dancer()
    assert not bpy.ops.pcdance.generate.poll()
    with pytest.raises(RuntimeError, match="Choose a song first"):
        bpy.ops.pcdance.generate()
    bpy.context.scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate.poll()


def test_beat_markers_mark_the_songs_beats_and_leave_the_anchor_markers(fresh_scene, installed):
    analysis = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    scene = bpy.context.scene
    scene.render.fps = 24
    _dancer()
    scene.pcdance.song = str(SONG)
    scene.frame_set(100)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    scene.timeline_markers.new("mine", frame=7)
    scene.pcdance.beat_markers = True
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert bpy.ops.pcdance.generate() == {"FINISHED"}  # again: replaced, not doubled
    beats = analysis.analyze_cached(str(SONG)).beats
    marked = sorted(m.frame for m in scene.timeline_markers if m.name.startswith("PC-Dance beat"))
    assert marked == sorted(1 + int(round(b * 24)) for b in beats) and len(marked) >= 12
    others = sorted((m.name, m.frame) for m in scene.timeline_markers if not m.name.startswith("PC-Dance beat"))
    assert others == [("PC-Dance anchor 1", 100), ("mine", 7)]


def test_the_beat_grid_moves_the_beat_markers_and_its_take_keeps_it(fresh_scene, installed):
    """Double Time: a beat marker half-way between every two of the tracker's, the report says so,
    and the take remembers the grid, so Next Seed makes its next dance on the same beats."""
    analysis = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    beat_grid = importlib.import_module(f"{installed}.pcdance_addon.music.beat_grid")
    scene = bpy.context.scene
    scene.render.fps = 24
    obj = _dancer()
    scene.pcdance.song = str(SONG)
    scene.pcdance.beat_markers = True
    scene.pcdance.beat_grid = "double"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    tracked = analysis.analyze_cached(str(SONG))
    doubled = beat_grid.regrid(tracked.beats, "double", tracked.duration)
    marked = sorted(m.frame for m in scene.timeline_markers if m.name.startswith("PC-Dance beat"))
    assert marked == sorted(1 + int(round(b * 24)) for b in doubled) and len(marked) >= 2 * len(tracked.beats) - 1
    assert "Beat Grid Double Time" in scene.pcdance.last_report
    assert obj.pcdance_takes[-1].beat_grid == "double"
    scene.pcdance.beat_grid = "as-tracked"
    obj.pcdance_take_index = 0
    assert bpy.ops.pcdance.take_next_seed() == {"FINISHED"}
    assert scene.pcdance.beat_grid == "double" and obj.pcdance_takes[-1].beat_grid == "double"


def test_mark_beats_puts_the_grids_beats_on_the_timeline_before_any_dance(fresh_scene, installed):
    """Mark Beats: the chosen grid's beats as markers without generating, replaced (not added to) when
    marked again on another grid; the user's own markers stay; without a song, a clear refusal."""
    analysis = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    beat_grid = importlib.import_module(f"{installed}.pcdance_addon.music.beat_grid")
    scene = bpy.context.scene
    with pytest.raises(RuntimeError, match="Choose a song first"):
        bpy.ops.pcdance.mark_beats()
    scene.render.fps = 24
    scene.timeline_markers.new("mine", frame=7)
    scene.pcdance.song = str(SONG)
    tracked = analysis.analyze_cached(str(SONG))
    for grid in ("half-other", "as-tracked"):
        scene.pcdance.beat_grid = grid
        assert bpy.ops.pcdance.mark_beats() == {"FINISHED"}
        beats = beat_grid.regrid(tracked.beats, grid, tracked.duration)
        marked = sorted(m.frame for m in scene.timeline_markers if m.name.startswith("PC-Dance beat"))
        assert marked == sorted(1 + int(round(b * 24)) for b in beats)
    assert len(marked) == len(tracked.beats) and [m.name for m in scene.timeline_markers if m.frame == 7] == ["mine"]
    assert not bpy.data.actions  # nothing was danced


def test_push_to_nla_plays_the_dance_from_a_track_named_after_the_song(fresh_scene):
    scene = bpy.context.scene
    obj = _dancer()
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    action = obj.animation_data.action
    scene.frame_set(40)
    keyed = [np.array(b.rotation_quaternion) for b in obj.pose.bones]
    obj.animation_data.action = None
    scene.pcdance.push_to_nla = True
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    anim = obj.animation_data
    assert anim.action is None  # free for the animator's own layer
    (track,) = anim.nla_tracks
    assert track.name == "PC-Dance xmoto_madeirastew_trim" and "NLA track" in scene.pcdance.last_report
    (strip,) = track.strips
    assert strip.action.name.startswith("Dance xmoto") and strip.action != action
    assert strip.frame_start == 1
    scene.frame_set(1)
    scene.frame_set(40)
    played = [np.array(b.rotation_quaternion) for b in obj.pose.bones]
    assert max(np.abs(a - b).max() for a, b in zip(played, keyed, strict=True)) < 1e-4  # same dance, same pose


def test_no_song_is_refused(fresh_scene):
    with pytest.raises(RuntimeError, match="Choose a song"):
        bpy.ops.pcdance.add_song_to_scene()


def _pose(obj):
    """A clear pose: arms raised, one knee bent, the chest turned."""
    pb = obj.pose.bones
    pb["l_shoulder"].rotation_quaternion = Quaternion((0, 1, 0), math.radians(-60))
    pb["r_shoulder"].rotation_quaternion = Quaternion((0, 1, 0), math.radians(60))
    pb["l_knee"].rotation_quaternion = Quaternion((1, 0, 0), math.radians(70))
    pb["spine3"].rotation_quaternion = Quaternion((0, 0, 1), math.radians(25))


def test_anchor_list_operations_and_markers(fresh_scene):
    obj = _dancer()
    scene = bpy.context.scene
    scene.frame_set(40)
    _pose(obj)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    scene.frame_set(100)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    assert [a.frame for a in obj.pcdance_anchors] == [40, 100]
    assert sorted(m.frame for m in scene.timeline_markers) == [40, 100]
    stored = {b.name: Quaternion(b.rotation) for b in obj.pcdance_anchors[0].bones}
    assert stored["l_knee"].angle == pytest.approx(math.radians(70), abs=1e-5)
    # Disable one: its marker goes; jump to the other; update it from a new pose; remove it.
    obj.pcdance_anchors[1].enabled = False
    assert [m.frame for m in scene.timeline_markers] == [40]
    assert bpy.ops.pcdance.jump_to_anchor(index=0) == {"FINISHED"} and scene.frame_current == 40
    obj.pose.bones["l_knee"].rotation_quaternion = (1, 0, 0, 0)
    assert bpy.ops.pcdance.update_anchor(index=0) == {"FINISHED"}
    assert Quaternion(obj.pcdance_anchors[0].bones["l_knee"].rotation).angle < 1e-6
    scene.frame_set(40)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}  # same frame: replaced, not added
    assert len(obj.pcdance_anchors) == 2
    assert bpy.ops.pcdance.remove_anchor(index=0) == {"FINISHED"}
    assert [a.frame for a in obj.pcdance_anchors] == [100] and len(scene.timeline_markers) == 0
    with pytest.raises(RuntimeError, match="no anchor 5"):
        bpy.ops.pcdance.remove_anchor(index=4)


def _joint_positions(obj, frame, names):
    bpy.context.scene.frame_set(frame)
    bpy.context.view_layer.update()
    return np.array([np.array(obj.pose.bones[n].head) for n in names])


@pytest.mark.parametrize(("fps", "frame"), [(24, 122), (24, 123), (25, 128), (60, 302), (30, 181)])
def test_anchors_are_hit_at_any_scene_frame_rate(fresh_scene, installed, fps, frame):
    """Set a pose in Pose Mode, add an anchor, generate, read the pose back at that frame (root-relative,
    facing +z). Off the dance's 30-fps grid too: 24-fps frame 123 is 5.083 s, between two dance frames."""
    costs = importlib.import_module(f"{installed}.pcdance_addon.synthesis.costs")
    names = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton").JOINT_NAMES
    obj = _dancer()
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = fps, 1.0
    scene.pcdance.song = str(SONG)
    scene.frame_set(frame)
    _pose(obj)
    want = _joint_positions(obj, frame, names)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    got = _joint_positions(obj, frame, names)
    to_y_up = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    a, b = costs.facing_poses(got @ to_y_up.T), costs.facing_poses(want @ to_y_up.T)
    error_cm = 100 * np.linalg.norm((a - b).reshape(-1, 3), axis=-1)
    assert error_cm.max() < 0.01, error_cm
    assert "anchors hit" in scene.pcdance.last_report


def test_an_anchor_beyond_the_song_is_refused_and_nothing_is_written(fresh_scene):
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    scene.frame_set(900)  # 30 s: the song is 12 s
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    with pytest.raises(RuntimeError, match="at frame 900.*outside the song"):
        bpy.ops.pcdance.generate()
    assert obj.animation_data is None and len(bpy.data.actions) == 0


def test_an_anchor_on_an_ik_leg_stores_the_pose_as_it_is_seen(fresh_scene):
    """The knee's own channel stays at rest; the IK constraint bends it. The anchor holds the bend."""
    obj = _dancer()
    target = bpy.data.objects.new("foot target", None)
    bpy.context.collection.objects.link(target)
    ankle = obj.matrix_world @ obj.pose.bones["l_ankle"].head
    target.location = ankle + Vector((0.0, -0.25, 0.3))  # forward and up: the knee must bend
    ik = obj.pose.bones["l_knee"].constraints.new("IK")
    ik.target, ik.chain_count = target, 2
    bpy.context.view_layer.objects.active = obj
    bpy.context.scene.frame_set(30)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    bpy.context.view_layer.update()
    seen_ankle = np.array(obj.matrix_world @ obj.pose.bones["l_ankle"].head)
    stored = obj.pcdance_anchors[0].bones
    assert np.abs(np.array(obj.pose.bones["l_knee"].rotation_quaternion) - (1, 0, 0, 0)).max() < 1e-9
    assert abs(stored["l_knee"].rotation[0]) < 0.999  # a real bend was stored, not the rest channel
    # Without the constraint, the stored rotations put the ankle where the IK had it.
    obj.pose.bones["l_knee"].constraints.remove(ik)
    for name in ("l_hip", "l_knee"):
        obj.pose.bones[name].rotation_quaternion = stored[name].rotation
    bpy.context.view_layer.update()
    assert np.linalg.norm(np.array(obj.matrix_world @ obj.pose.bones["l_ankle"].head) - seen_ankle) < 1e-4


def test_a_sound_strip_already_in_the_sequencer_can_be_the_song(fresh_scene, tmp_path):
    """Use Active Sound Strip: the strip's file is the song and its start the song start; Generate then
    dances there and adds no second strip. A strip whose file is missing is refused by name."""
    import shutil

    scene = bpy.context.scene
    obj = _dancer()
    assert not bpy.ops.pcdance.use_sound_strip.poll()  # no sequencer, no sound strip
    if not AUDIO:
        pytest.skip("this Blender has no audio: it cannot make a sound strip")
    editor = scene.sequence_editor_create()
    mine = _strips(scene).new_sound("My Song", str(SONG), 2, 25)
    editor.active_strip = mine
    assert bpy.ops.pcdance.use_sound_strip() == {"FINISHED"}
    settings = scene.pcdance
    assert os.path.samefile(settings.song, SONG) and settings.song_start_frame == 25
    assert settings.song_strip == "My Song" and settings.song_duration > 11
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert [s.name for s in _strips(scene)] == ["My Song"]  # the user's strip plays it: none added
    curve = fcurves(obj.animation_data.action).find('pose.bones["pelvis"].location', index=0)
    assert curve.keyframe_points[0].co[0] == 25  # the dance starts where the strip does
    # A song chosen by hand is no longer the strip's.
    settings.song = str(SONG)
    assert settings.song_strip == ""
    # A strip whose file has gone: refused by name, and the song chosen stays.
    gone = tmp_path / "gone.ogg"
    shutil.copy(SONG, gone)
    lost = _strips(scene).new_sound("Lost", str(gone), 3, 1)
    gone.unlink()
    editor.active_strip = lost
    with pytest.raises(RuntimeError, match="Sound strip 'Lost': its file .*gone.ogg is missing"):
        bpy.ops.pcdance.use_sound_strip()
    assert os.path.samefile(settings.song, SONG) and settings.song_strip == ""
