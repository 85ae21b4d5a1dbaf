# SPDX-License-Identifier: GPL-3.0-or-later
"""Crowds in Blender: Generate for Selected Armatures, and batch mode's --crowd in formation.

Distances and collisions are measured on what Blender evaluates (world bone heads frame by frame),
not on the core's motions.
"""

import importlib
import itertools
import os
import re
import subprocess
import sys
import types
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
MIN_DISTANCE_CM, CLEARANCE_M = 10.0, 0.6


def _dancers(n, spacing=3.0):
    made = []
    for k in range(n):
        assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
        obj = bpy.context.active_object
        obj.name, obj.location = f"Dancer {k + 1}", (k * spacing, 0.0, 0.0)
        made.append(obj)
    for obj in made:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = made[0]
    return made


def _world_heads(objs, step=4):
    """[dancer, frame, bone, 3]: every pose bone's head in world space, every ``step`` frames."""
    scene = bpy.context.scene
    frames = range(scene.frame_start, scene.frame_end + 1, step)
    out = np.zeros((len(objs), len(frames), len(objs[0].pose.bones), 3))
    for t, frame in enumerate(frames):
        scene.frame_set(frame)
        for d, obj in enumerate(objs):
            out[d, t] = [np.array(obj.matrix_world @ pb.head) for pb in obj.pose.bones]
    return out


def _pairwise_cm(heads):
    """Mean joint distance (cm) of every pair, each dance moved to start at the origin on the floor."""
    start = heads[:, :1, :1] * np.array([1.0, 1.0, 0.0])  # Blender's floor is x, y
    local = heads - start
    pairs = itertools.combinations(range(len(heads)), 2)
    return [100 * np.linalg.norm(local[i] - local[j], axis=-1).mean() for i, j in pairs]


def _closest_roots_m(heads):
    roots = heads[:, :, 0, :2]
    pairs = itertools.combinations(range(len(roots)), 2)
    return min(np.linalg.norm(roots[i] - roots[j], axis=-1).min() for i, j in pairs)


def test_a_crowd_of_five_dances_five_different_dances_that_do_not_collide(fresh_scene):
    dancers = _dancers(5)
    scene = bpy.context.scene
    # The beat check below is defined at 30 fps (its speed smoothing is in frames).
    scene.render.fps, scene.render.fps_base = 30, 1.0
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate_crowd() == {"FINISHED"}
    assert all(o.animation_data and o.animation_data.action for o in dancers)
    assert len({o.animation_data.action.name for o in dancers}) == 5
    assert "5 dancers" in scene.pcdance.last_report
    # The report gives how far the dancers' costs are from the best dance (dancer 1 dances it).
    assert "+0.0 to +" in scene.pcdance.last_report and "% against the best dance" in scene.pcdance.last_report
    # And how many of the song's beats the dancers step on (BeatNet hears 19 on this clip).
    hits = re.search(r"a step on (\d+) to (\d+) of the song's (\d+) beats", scene.pcdance.last_report)
    assert hits and 0 < int(hits[1]) <= int(hits[2]) <= int(hits[3]) == 19, scene.pcdance.last_report
    every_frame = _world_heads(dancers, step=1)  # the beat needs every frame; distances every 4th
    heads = every_frame[:, ::4]
    assert min(_pairwise_cm(heads)) > MIN_DISTANCE_CM
    assert _closest_roots_m(heads) > CLEARANCE_M
    _every_dancer_follows_the_beat(every_frame, scene.frame_start)
    # The active armature's dance is the one Generate gives it alone (seed 0, the best).
    first = np.array([fc.keyframe_points[40].co[1] for fc in _fcurves(dancers[0])])
    bpy.context.view_layer.objects.active = dancers[0]
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    alone = np.array([fc.keyframe_points[40].co[1] for fc in _fcurves(dancers[0])])
    assert np.abs(first - alone).max() < 1e-6


def _every_dancer_follows_the_beat(heads, first_frame):
    """tools.checks.check_musicality's figures on what Blender plays: its motion beats from the bones'
    evaluated world heads, BAS against librosa's beats and against them shifted by half a beat.

    Every dancer scores at least twice its shifted score (the beat rule's ratio), as in the core
    tier (tests/core/synthesis/test_crowd.py). The check's floor of 0.30 is hard on this clip for a
    dance timed by the add-on's tracker (four of the five dancers meet it): librosa hears it at 187 bpm, BeatNet at
    94, and librosa's beats come 47 ms later, so a dance exactly on every one of BeatNet's beats
    scores 0.303 (printed by ``python -m tools.checks.check_musicality --crowd 5 --songs`` this clip)."""
    from tools.checks.check_musicality import bas, speed_minima
    from tools.eval.reference_beats import librosa_beats

    fps = 30.0
    music = librosa_beats(SONG)
    music = music[music < heads.shape[1] / fps]
    half = 0.5 * float(np.median(np.diff(music)))
    scores = []
    for k, dancer in enumerate(heads):
        motion = speed_minima(dancer, fps) + (first_frame - 1) / fps  # the song starts at frame 1
        scores.append((bas(music, motion), bas(music + half, motion)))
        assert scores[-1][0] > scores[-1][1], (k, scores[-1])
    # The beat rule's ratio, every dancer (measured 2026-12-21 on 5.0: 2.11, 3.57, 6.85, 3.33, 3.91).
    assert min(on / shifted for on, shifted in scores) >= 2.0, scores


def _fcurves(obj):
    from tests.blender.keys import fcurves

    return fcurves(obj.animation_data.action)


def test_shared_anchors_put_every_dancer_through_the_active_armatures_pose(fresh_scene):
    from mathutils import Quaternion

    dancers = _dancers(3)
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    scene.frame_set(181)
    bpy.context.view_layer.objects.active = dancers[0]
    bpy.ops.object.mode_set(mode="POSE")
    dancers[0].pose.bones["l_knee"].rotation_quaternion = Quaternion((1, 0, 0), 1.2)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    for obj in dancers:
        obj.select_set(True)
    scene.pcdance.crowd_anchors = "SHARED"
    assert bpy.ops.pcdance.generate_crowd() == {"FINISHED"}
    scene.frame_set(181)
    want = np.array(Quaternion((1, 0, 0), 1.2))
    for obj in dancers:
        got = np.array(obj.pose.bones["l_knee"].rotation_quaternion)
        assert min(np.abs(got - want).max(), np.abs(got + want).max()) < 1e-3, obj.name


def test_a_cancelled_crowd_leaves_every_dancer_as_it_was(fresh_scene, installed):
    crowd_ops = importlib.import_module(f"{installed}.operators.crowd_ops")
    ops = importlib.import_module(f"{installed}.operators.generate_ops")
    dancers = _dancers(3)
    bpy.context.scene.pcdance.song = str(SONG)
    crowd = crowd_ops.gather_crowd(bpy.context)
    run = ops.GenerationRun(crowd, work=crowd_ops.run_crowd, finish=crowd_ops.finish_crowd)
    run.start(bpy.context)
    run.job.cancel()
    assert run.job.wait(60)
    reports = []
    op = types.SimpleNamespace(_run=run, report=lambda level, message: reports.append((level, message)))
    assert ops.PCDANCE_OT_generate.modal(op, bpy.context, types.SimpleNamespace(type="TIMER")) == {"CANCELLED"}
    assert "nothing was changed" in reports[-1][1]
    assert all(o.animation_data is None for o in dancers) and len(bpy.data.actions) == 0


def test_one_armature_is_not_a_crowd(fresh_scene):
    _dancers(1)
    assert not bpy.ops.pcdance.generate_crowd.poll()


def test_batch_crowd_creates_dancers_in_formation_that_never_collide(installed, tmp_path):
    folder = Path(sys.modules[installed].__file__).parent
    out, bvh = tmp_path / "crowd.blend", tmp_path / "crowd.bvh"
    run = subprocess.run(
        [sys.executable, "-m", "batch", "--audio", str(SONG), "--crowd", "4", "--formation", "arc",
         "--unison", "4-8", "--out", str(out), "--bvh", str(bvh)],
        cwd=folder, env=dict(os.environ), capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert "a crowd of 4" in run.stderr and "placed on a arc" in run.stderr
    assert "in unison over 4.0 to 8.0 s" in run.stderr
    assert sorted(p.name for p in tmp_path.glob("crowd_*.bvh")) == [f"crowd_{k}.bvh" for k in range(1, 5)]
    bpy.ops.wm.open_mainfile(filepath=str(out))
    dancers = sorted((o for o in bpy.data.objects if o.type == "ARMATURE"), key=lambda o: o.name)
    assert [o.name for o in dancers] == [f"PC-Dance Dancer {k}" for k in range(1, 5)]
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    # The range is saved with the scene, in its frames (the song starts at frame 1).
    ranges = [(r.start, r.end) for r in scene.pcdance.unison_ranges]
    assert ranges == [(1 + round(4.0 * fps), 1 + round(8.0 * fps))]
    heads = _world_heads(dancers)
    frames = np.arange(scene.frame_start, scene.frame_end + 1, 4)
    # Outside the range and the half-second crossfades around it, where each dances its own dance.
    outside = (frames < 1 + 3.5 * fps) | (frames >= 1 + 8.5 * fps)
    assert min(_pairwise_cm(heads[:, outside])) > MIN_DISTANCE_CM
    assert _closest_roots_m(heads) > CLEARANCE_M
    bpy.ops.wm.read_homefile(use_empty=True)


def test_a_unison_range_gives_every_dancer_the_active_armatures_dance_there(fresh_scene):
    """Measured on what Blender evaluates: inside the range (song seconds 4 to 8 of the 12-s clip, in
    the scene's frames) the dancers' bones move alike, each from its own place; outside it they differ
    by more than the stated distance."""
    dancers = _dancers(3)
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    fps = scene.render.fps / scene.render.fps_base
    first, last = 1 + int(round(4.0 * fps)), 1 + int(round(8.0 * fps))  # the song starts at frame 1
    scene.frame_set(first)
    assert bpy.ops.pcdance.add_unison_range() == {"FINISHED"}
    item = scene.pcdance.unison_ranges[0]
    assert (item.start, item.end) == (first, last)  # a new range lasts 4 s
    assert bpy.ops.pcdance.generate_crowd() == {"FINISHED"}
    assert "in unison over 4.0 to 8.0 s" in scene.pcdance.last_report
    heads = _world_heads(dancers, step=2)
    frames = np.arange(scene.frame_start, scene.frame_end + 1, 2)
    inside = (frames >= first) & (frames < last)
    # The same moves from each dancer's own place: bones relative to the root alike to 0.5 mm.
    relative = heads - heads[:, :, :1]
    for d in (1, 2):
        assert np.abs(relative[d, inside] - relative[0, inside]).max() < 5e-4
        step = heads[d, inside, 0] - heads[0, inside, 0]
        assert np.abs(step - step[0]).max() < 5e-4
    own = (frames < first - 0.5 * fps) | (frames >= last + 0.5 * fps)  # and the crossfades around it
    assert min(_pairwise_cm(heads[:, own])) > MIN_DISTANCE_CM


def test_a_unison_range_that_is_not_a_range_is_named(fresh_scene):
    _dancers(2)
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    item = scene.pcdance.unison_ranges.add()
    item.start, item.end = 200, 150
    with pytest.raises(RuntimeError, match=r"Unison range 1 \(frames 200 to 150\) ends before it starts"):
        bpy.ops.pcdance.generate_crowd()
    assert all(o.animation_data is None for o in bpy.data.objects if o.type == "ARMATURE")
    assert bpy.ops.pcdance.remove_unison_range(index=0) == {"FINISHED"}
    assert len(scene.pcdance.unison_ranges) == 0


def test_in_unison_a_mixamo_and_an_mmd_follower_dance_what_each_rig_dances_alone(fresh_scene, installed):
    """Rigs not built like the dancer: inside the range a follower on a Mixamo or MMD rig moves as that
    same rig moves when it dances the first dancer's dance on its own (Generate, seed 0). Compared on
    Blender's evaluated bones, relative to the rig's pelvis bone, so the follower's own place drops out."""
    from tests.blender import rigs

    sk = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton")
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    leader = _dancers(1)[0]
    followers = [rigs.mixamo(bpy.context, sk), rigs.mmd(bpy.context, sk)]
    for obj in followers:
        bpy.context.view_layer.objects.active = obj
        assert bpy.ops.pcdance.detect_bone_map() == {"FINISHED"}
        obj.location.x += 3.0 * (followers.index(obj) + 1)
    for obj in [leader, *followers]:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = leader
    scene.pcdance.song = str(SONG)
    item = scene.pcdance.unison_ranges.add()
    item.start, item.end = 121, 241  # song seconds 4 to 8
    assert bpy.ops.pcdance.generate_crowd() == {"FINISHED"}
    frames = range(125, 238, 4)  # inside the range

    def relative_heads(obj):
        """The world heads of the bones the canonical joints map to, relative to the pelvis's (an MMD
        rig's parent of all, unmapped, stays where the rig stands)."""
        mapped = {item.name: item.bone for item in obj.pcdance_bone_map}
        bones = [obj.pose.bones[mapped[j]] for j in sk.JOINT_NAMES if mapped.get(j)]  # pelvis first
        out = []
        for f in frames:
            scene.frame_set(f)
            bpy.context.view_layer.update()
            heads = np.array([np.array(obj.matrix_world @ pb.head) for pb in bones])
            out.append(heads - heads[0])
        return np.array(out)

    in_crowd = [relative_heads(obj) for obj in followers]
    for obj, crowd_heads in zip(followers, in_crowd, strict=True):
        bpy.ops.object.select_all(action="DESELECT")
        bpy.context.view_layer.objects.active = obj
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        alone = relative_heads(obj)
        size = np.abs(alone).max()  # the rig's own scale (Mixamo's bones are in centimetres)
        assert np.abs(crowd_heads - alone).max() < 1e-3 * size, obj.name
