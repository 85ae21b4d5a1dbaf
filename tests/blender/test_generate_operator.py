# SPDX-License-Identifier: GPL-3.0-or-later
"""The Generate Dance operator end to end inside Blender: song -> dance in a new action on the dancer."""

import importlib
from dataclasses import asdict

import bpy
import numpy as np
import pytest

from tests.blender.keys import fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _dancer():
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    return bpy.context.active_object


def test_generate_writes_the_dance_and_sets_the_frame_range(fresh_scene):
    obj = _dancer()
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    action = obj.animation_data.action
    assert action.name.startswith("Dance xmoto_madeirastew_trim")
    assert len(fcurves(action)) == 22 * 4 + 3
    assert len(fcurves(action)[0].keyframe_points) == 288  # 12 s resampled to 24 fps: a key on every frame
    assert scene.frame_end == 1 + round(359 * 24 / 30)
    # The motion graph is cached in the extension's own user folder, where Blender can clean it up.
    from pathlib import Path

    graphs = Path(bpy.utils.extension_path_user("bl_ext.user_default.pc_dance", path="graphs"))
    assert list(graphs.glob("*_d20_k64_v*.npz"))


def test_generate_refuses_bad_settings_and_adds_nothing(fresh_scene, tmp_path):
    obj = _dancer()
    before = set(bpy.data.actions.keys())
    bpy.context.scene.pcdance.song = ""
    with pytest.raises(RuntimeError, match="Choose a song"):
        bpy.ops.pcdance.generate()
    bpy.context.scene.pcdance.song = str(tmp_path / "missing.ogg")
    with pytest.raises(RuntimeError, match="missing.ogg: audio file not found"):
        bpy.ops.pcdance.generate()
    assert set(bpy.data.actions.keys()) == before and obj.animation_data is None
    other = bpy.data.objects.new("rig", bpy.data.armatures.new("rig"))
    bpy.context.collection.objects.link(other)
    bpy.context.view_layer.objects.active = other
    bpy.context.scene.pcdance.song = str(SONG)
    with pytest.raises(RuntimeError, match="'rig': no joint names this add-on knows"):
        bpy.ops.pcdance.generate()


def _rest(obj, names):
    return np.array([np.array(obj.data.bones[n].matrix_local.to_3x3()) for n in names])


def test_the_keyframes_are_the_cores_motion(fresh_scene, installed):
    """Every F-curve holds exactly the pose-bone values of the core's dance for the same settings."""
    generate = importlib.import_module(f"{installed}.pcdance_addon.synthesis.generate")
    rig_pose = importlib.import_module(f"{installed}.pcdance_addon.rig.rig_pose")
    sk = importlib.import_module(f"{installed}.pcdance_addon.motion.skeleton")
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    scene.pcdance.seed = 3
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    dance, _db = generate.generate(SONG, settings=scene.pcdance.synthesis_settings())
    motion = dance.result.motion.resampled(scene.render.fps / scene.render.fps_base)
    quats, loc = rig_pose.canonical_to_basis(
        motion.local_rot, motion.root_pos, _rest(obj, sk.JOINT_NAMES), np.array(obj.data.bones[0].head_local)
    )
    action = obj.animation_data.action
    for j, name in enumerate(sk.JOINT_NAMES):
        for i in range(4):
            fc = fcurves(action).find(f'pose.bones["{name}"].rotation_quaternion', index=i)
            values = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
            fc.keyframe_points.foreach_get("co", values)
            assert np.abs(values[1::2] - quats[:, j, i]).max() < 1e-6
        assert fc.group.name == name
    fc = fcurves(action).find('pose.bones["pelvis"].location', index=2)
    values = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
    fc.keyframe_points.foreach_get("co", values)
    assert np.abs(values[1::2] - loc[:, 2]).max() < 1e-6


def test_undo_restores_the_previous_action(fresh_scene):
    """Generate is one undo step. In background mode Blender pushes no undo step after an operator
    (the UI does, for operators with UNDO), so the test pushes the steps the UI would push."""
    assert "UNDO" in bpy.types.PCDANCE_OT_generate.bl_options
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    first = obj.animation_data.action.name
    bpy.ops.ed.undo_push(message="before the second dance")
    scene.pcdance.seed = 7
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    second = bpy.data.objects["PC-Dance Dancer"].animation_data.action.name
    bpy.ops.ed.undo_push(message="Generate Dance")
    # Kept and reachable: its take holds it (a user Blender counts), with no fake user piling up.
    takes = [t.action.name for t in bpy.data.objects["PC-Dance Dancer"].pcdance_takes]
    assert second != first and takes == [first, second] and not bpy.data.actions[first].use_fake_user
    bpy.ops.ed.undo()
    obj = bpy.data.objects["PC-Dance Dancer"]
    assert obj.animation_data.action.name == first
    assert second not in bpy.data.actions


def test_a_cancelled_generation_changes_nothing(fresh_scene, installed):
    """The modal path's ending: a cancelled worker leaves the scene and the armature as they were."""
    ops = importlib.import_module(f"{installed}.operators.generate_ops")
    jobs = importlib.import_module(f"{installed}.pcdance_addon.jobs")
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    frame_end = scene.frame_end
    request = ops.gather(bpy.context)
    job = jobs.BackgroundJob(ops.run_core, request)
    job.cancel()  # before it starts: it stops at the first progress report
    assert job.start().wait(60)
    level, message = ops.finish_generation(bpy.context, request, job, 0.0)
    assert level == "WARNING" and "cancelled" in message
    assert not bpy.ops.pcdance.cancel_generation.poll()  # nothing running: the Cancel button is off
    assert obj.animation_data is None and len(bpy.data.actions) == 0 and scene.frame_end == frame_end
    # The same ending with a job that ran to the end writes the dance.
    job = jobs.BackgroundJob(ops.run_core, request).start()
    assert job.wait(60)
    level, message = ops.finish_generation(bpy.context, request, job, 0.0)
    assert level == "INFO" and obj.animation_data.action is not None


def test_advanced_settings_reach_the_search(fresh_scene):
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    best = np.array([fc.keyframe_points[30].co[1] for fc in fcurves(obj.animation_data.action)])
    scene.pcdance.alternative = 1
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    other = np.array([fc.keyframe_points[30].co[1] for fc in fcurves(obj.animation_data.action)])
    assert np.abs(best - other).max() > 1e-3


def test_beat_sync_setting_changes_the_keys(fresh_scene):
    """Beat Sync is on by default; off writes the plain units, whose keys differ from the warped ones."""
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert scene.pcdance.beat_sync is True
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    action = obj.animation_data.action
    synced = np.array([[k.co[1] for k in fc.keyframe_points] for fc in fcurves(action)])
    scene.pcdance.beat_sync = False
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    action = obj.animation_data.action
    plain = np.array([[k.co[1] for k in fc.keyframe_points] for fc in fcurves(action)])
    assert synced.shape == plain.shape
    assert np.abs(synced - plain).max() > 0.05


def test_foot_lock_moves_the_legs_only_and_the_report_says_so(fresh_scene):
    """Foot Lock is on by default and reported; off leaves the same dance with the legs as the
    material has them: every key of a bone above the hips is the same, the legs' keys differ."""
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert scene.pcdance.foot_lock is True

    def keys():
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        curves = fcurves(obj.animation_data.action)
        return {(fc.data_path, fc.array_index): np.array([k.co[1] for k in fc.keyframe_points]) for fc in curves}

    locked = keys()
    assert "feet planted" in scene.pcdance.last_report
    scene.pcdance.foot_lock = False
    free = keys()
    assert "feet planted" not in scene.pcdance.last_report
    legs = ("hip", "knee", "ankle")
    leg_keys = [k for k in locked if any(f'"{side}_{part}"' in k[0] for side in "lr" for part in legs)]
    other = [k for k in locked if k not in leg_keys and "rotation" in k[0]]
    assert leg_keys and other
    assert max(np.abs(locked[k] - free[k]).max() for k in leg_keys) > 0.01
    assert max(np.abs(locked[k] - free[k]).max() for k in other) < 1e-6


def test_speed_range_bounds_how_fast_the_dance_is_played_and_the_report_says_so(fresh_scene):
    """Speed Range 1.1 keeps the warp's clock within 1/1.1 to 1.1 of the capture's speed; the default
    (sqrt 2) uses more of its range on this song. The report gives the clock's slowest and fastest rate."""
    import re

    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert scene.pcdance.speed_range == pytest.approx(2**0.5)

    def dance():
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        keys = np.array([[k.co[1] for k in fc.keyframe_points] for fc in fcurves(obj.animation_data.action)])
        found = re.search(r"played at ([\d.]+) to ([\d.]+) times its speed", scene.pcdance.last_report)
        assert found, scene.pcdance.last_report
        return keys, float(found[1]), float(found[2])

    wide, wide_slowest, wide_fastest = dance()
    scene.pcdance.speed_range = 1.1
    narrow, slowest, fastest = dance()
    assert 1 / 1.1 - 0.005 <= slowest <= fastest <= 1.1 + 0.005
    assert wide_fastest > 1.2 or wide_slowest < 1 / 1.2  # the default range is used beyond 1.1 here
    assert np.abs(wide - narrow).max() > 0.05  # and the keys written differ


def test_no_armature_and_a_database_from_other_encoders_are_refused(fresh_scene, installed, tmp_path):
    core = importlib.import_module(f"{installed}.pcdance_addon")
    database = importlib.import_module(f"{installed}.pcdance_addon.formats.database")
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert not bpy.ops.pcdance.generate.poll()  # nothing selected: the button is greyed out
    obj = _dancer()
    db = database.load_database(core.DEFAULT_DATABASE)
    db.encoder_sha256 = "0" * 64
    database.save_database(db, tmp_path / "other.npz")
    scene.pcdance.database = str(tmp_path / "other.npz")
    with pytest.raises(RuntimeError, match="other.npz: its embeddings come from other encoder files"):
        bpy.ops.pcdance.generate()
    assert obj.animation_data is None


def test_a_database_from_before_motion_beats_is_refused_with_how_to_rebuild(fresh_scene, installed, tmp_path):
    core = importlib.import_module(f"{installed}.pcdance_addon")
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    obj = _dancer()
    with np.load(core.DEFAULT_DATABASE) as data:
        content = {k: data[k] for k in data.files if not k.startswith("beat_")}
    content["schema_version"] = np.array(2)
    np.savez(tmp_path / "old.npz", **content)
    scene.pcdance.database = str(tmp_path / "old.npz")
    with pytest.raises(RuntimeError, match="old.npz: database schema version 2 was built before units carried"):
        bpy.ops.pcdance.generate()
    assert obj.animation_data is None


def test_seeds_change_the_dance_and_the_report_says_by_how_much(fresh_scene):
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    frames = range(1, 361, 12)  # every 0.4 s of the 12-s song

    def dance(seed):
        """The joints' armature-space positions, relative to the pelvis, at ``frames`` [F, J, 3] (m)."""
        scene.pcdance.seed = seed
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        out = []
        for f in frames:
            scene.frame_set(f)
            bpy.context.view_layer.update()
            heads = np.array([np.array(b.head) for b in obj.pose.bones])
            out.append(heads - heads[:1])
        return np.array(out), scene.pcdance.last_report

    # Seed 5: with the retrained encoders and the warp's rate limit of sqrt(2), seeds 1 and 2 land 2.5
    # and 5.5 cm from the best dance on this song and seed 5 16.4 cm (measured in the core, 2026-12-15;
    # at the limit of 1.25 seed 2 was 15.6 cm); tests/core/synthesis/test_variation.py checks how many seeds land
    # far, this test that a seed set in Blender changes the dance written.
    best, report_best = dance(0)
    varied, report_varied = dance(5)
    again, _ = dance(5)
    distance_cm = 100 * np.linalg.norm(best - varied, axis=-1).mean()
    assert distance_cm > 10.0, distance_cm  # another dance
    assert np.array_equal(varied, again)  # the same seed, the same dance
    assert "variation" not in report_best and "% cost against the best" in report_varied


def test_a_preset_sets_the_weights_and_the_dance_follows(fresh_scene, installed):
    generate = importlib.import_module(f"{installed}.pcdance_addon.synthesis.generate")
    settings = bpy.context.scene.pcdance
    assert settings.preset == "default" and settings.lambda_tempo == 10.0 and settings.lambda_transition == 2.0
    settings.preset = "on-the-beat"
    assert settings.lambda_tempo == 100.0 and settings.synthesis_settings().cost.tempo == 100.0
    tuned, _ = generate.generate(SONG, settings=settings.synthesis_settings())
    settings.preset = "default"
    assert settings.lambda_tempo == 10.0
    plain, _ = generate.generate(SONG, settings=settings.synthesis_settings())
    assert not np.array_equal(tuned.result.path, plain.result.path)


def test_blender_cancelling_the_modal_generate_frees_the_button_and_stops_the_worker(fresh_scene, installed):
    """What Blender calls when it drops the modal handler (a file loaded, the window closed)."""
    import types

    ops = importlib.import_module(f"{installed}.operators.generate_ops")
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    run = ops.GenerationRun(ops.gather(bpy.context))
    run.start(bpy.context)
    assert not bpy.ops.pcdance.generate.poll()  # greyed out while the job runs
    ops.PCDANCE_OT_generate.cancel(types.SimpleNamespace(_run=run), bpy.context)
    assert run.job.wait(60) and run.job.cancelled and run.job.result is None  # stopped at a progress report
    assert ops._running["job"] is None and not scene.pcdance.running
    assert bpy.ops.pcdance.generate.poll() and obj.animation_data is None


def test_the_panels_dance_styles_are_the_cores_and_reach_the_search(fresh_scene, installed):
    style_choice = importlib.import_module(f"{installed}.pcdance_addon.synthesis.style_choice")
    props = bpy.context.scene.pcdance
    items = [item.identifier for item in props.bl_rna.properties["dance_style"].enum_items]
    assert tuple(items) == style_choice.STYLE_CHOICES
    for name in items:
        props.dance_style = name
        assert props.synthesis_settings().style == name
    props.dance_style = "music"


def test_the_panels_beat_grids_are_the_cores_and_reach_the_settings(fresh_scene, installed):
    beat_grid = importlib.import_module(f"{installed}.pcdance_addon.music.beat_grid")
    props = bpy.context.scene.pcdance
    items = [item.identifier for item in props.bl_rna.properties["beat_grid"].enum_items]
    assert tuple(items) == tuple(beat_grid.BEAT_GRIDS)
    for name in items:
        props.beat_grid = name
        assert props.synthesis_settings().beat_grid == name
    props.beat_grid = beat_grid.AS_TRACKED


def test_the_panels_defaults_and_bounds_are_the_cores(fresh_scene, installed):
    """A fresh scene's settings are SynthesisSettings' defaults, field by field (a default restated in
    ui/properties.py that drifts from the core fails here), and each bounded setting's limits in the
    panel are where the core's check starts refusing."""
    core = importlib.import_module(f"{installed}.pcdance_addon.synthesis.settings")
    errors = importlib.import_module(f"{installed}.pcdance_addon.errors")
    props = bpy.context.scene.pcdance
    panel, defaults = asdict(props.synthesis_settings()), asdict(core.SynthesisSettings())
    flat = {}
    for group in ("cost", "search"):
        flat |= {f"{group}.{k}": (v, defaults[group][k]) for k, v in panel.pop(group).items()}
        defaults.pop(group)
    flat |= {k: (v, defaults[k]) for k, v in panel.items()}
    for name, (shown, core_default) in flat.items():
        if isinstance(core_default, float):
            # Blender keeps a FloatProperty in 32 bits.
            assert shown == pytest.approx(core_default, rel=1e-6), name
        else:
            assert shown == core_default, name
    key_reduction = importlib.import_module(f"{installed}.pcdance_addon.rig.key_reduction")
    assert props.key_tolerance() is None  # Key Reduction is off by default ...
    props.key_reduction = True  # ... and its tolerances are the core's
    assert asdict(props.key_tolerance()) == pytest.approx(asdict(key_reduction.KeyTolerance()), rel=1e-6)
    props.key_reduction = False
    rna = props.bl_rna.properties
    # Every bounded core setting is a property with the core's limits (anchor_blend_frames is the
    # core's alone: the panel has no control for it), and no property limits more or less.
    properties = importlib.import_module(f"{installed}.ui.properties").PROPERTY_SETTINGS
    assert set(core.BOUNDS) - set(properties.values()) == {"anchor_blend_frames"}
    for name, path in properties.items():
        bound = core.BOUNDS[path]
        assert rna[name].hard_min == pytest.approx(bound.low, rel=1e-6), name
        if bound.high == float("inf"):
            assert rna[name].hard_max >= 3e38 or rna[name].hard_max == 2**31 - 1, name  # Blender's own ceiling
        else:
            assert rna[name].hard_max == pytest.approx(bound.high, rel=1e-6), name
    for name, field in (("speed_range", "rate_limit"), ("variation", "variation"), ("general_fraction", None)):
        field = field or name
        low, high = rna[name].hard_min, rna[name].hard_max
        for value in (low, high):
            setattr(props, name, value)
            props.synthesis_settings().check()  # the panel's limits are accepted ...
        for value in (low - 0.01, high + 0.01):  # ... and just beyond them the core refuses
            settings = props.synthesis_settings()
            setattr(settings, field, value)
            with pytest.raises(errors.SettingError):
                settings.check()
        setattr(props, name, rna[name].default)


def test_key_reduction_keeps_the_dance_within_its_tolerance_on_fewer_bezier_keys(fresh_scene, installed):
    """On the demo song: Key Reduction (off by default) writes at least 3 times fewer keys, Bezier
    with auto-clamped handles; every curve has a key on every beat's frame and the anchor's; as
    Blender plays them, every bone stays within the angle of the dense dance and the root within the
    distance; and the report gives the key count. A tighter angle (1 degree against the default 4)
    keeps more keys."""
    analysis = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    obj = _dancer()
    scene = bpy.context.scene
    settings = scene.pcdance
    settings.song = str(SONG)
    scene.frame_set(100)
    assert bpy.ops.pcdance.add_anchor() == {"FINISHED"}
    assert settings.key_reduction is False

    def generated():
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        return {(fc.data_path, fc.array_index): fc for fc in fcurves(obj.animation_data.action)}

    dense = generated()
    frames = [k.co[0] for k in next(iter(dense.values())).keyframe_points]
    played = {key: np.array([fc.evaluate(f) for f in frames]) for key, fc in dense.items()}
    n_dense = sum(len(fc.keyframe_points) for fc in dense.values())
    settings.key_reduction = True
    assert (settings.key_angle_tolerance, settings.key_distance_tolerance) == (4.0, 1.0)
    thin = generated()
    n_thin = sum(len(fc.keyframe_points) for fc in thin.values())
    assert n_dense >= 3 * n_thin, (n_dense, n_thin)
    assert f"{n_thin:,} keys" in settings.last_report
    beats = analysis.analyze_cached(str(SONG)).beats
    fps = scene.render.fps / scene.render.fps_base
    must = {1 + round(b * fps) for b in beats if 1 + round(b * fps) <= frames[-1]} | {100}
    for fc in thin.values():
        keyed = {round(k.co[0]) for k in fc.keyframe_points}
        assert must <= keyed, sorted(must - keyed)
        assert {k.interpolation for k in fc.keyframe_points} == {"BEZIER"}
        assert {k.handle_left_type for k in fc.keyframe_points} == {"AUTO_CLAMPED"}
    for key in thin:
        if not key[0].endswith("rotation_quaternion") or key[1]:
            continue
        path = key[0]
        want = np.stack([played[(path, i)] for i in range(4)], axis=1)
        got = np.stack([[thin[(path, i)].evaluate(f) for f in frames] for i in range(4)], axis=1)
        got /= np.linalg.norm(got, axis=1, keepdims=True)
        want /= np.linalg.norm(want, axis=1, keepdims=True)
        angle = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(got * want, axis=1)), 0, 1)))
        assert angle.max() <= 4.0 + 1e-3, (path, angle.max())
    location = [key for key in thin if key[0].endswith("location")]
    assert len(location) == 3
    got = np.stack([[thin[k].evaluate(f) for f in frames] for k in sorted(location)], axis=1)
    want = np.stack([played[k] for k in sorted(location)], axis=1)
    assert np.linalg.norm(got - want, axis=1).max() <= 0.01 + 1e-5
    settings.key_angle_tolerance = 1.0
    assert sum(len(fc.keyframe_points) for fc in generated().values()) > n_thin


def test_in_place_keeps_the_pelvis_on_one_spot_of_the_floor_facing_one_way(fresh_scene):
    """Root Motion In Place: the pelvis's ground position stays as on the first frame while its height
    moves, and the hips' line keeps its direction over the floor (up to the pelvis's tilt); Travel (the
    default) leaves the dance travelling and turning. The report says so."""
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    assert scene.pcdance.root_motion == "TRAVEL"

    def pelvis_path():
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        spots, heading = [], []
        for frame in range(1, scene.frame_end, 7):
            scene.frame_set(frame)
            bones = obj.pose.bones
            spots.append(np.array(obj.matrix_world @ bones["pelvis"].head))
            hips = np.array(obj.matrix_world @ bones["l_hip"].head) - np.array(obj.matrix_world @ bones["r_hip"].head)
            heading.append(np.arctan2(hips[1], hips[0]))
        turned = np.abs(np.angle(np.exp(1j * (np.array(heading) - heading[0]))))
        return np.array(spots), turned

    travel, turned = pelvis_path()
    assert np.linalg.norm(travel[:, :2] - travel[0, :2], axis=1).max() > 0.1 and turned.max() > 0.5
    scene.pcdance.root_motion = "IN_PLACE"
    still, still_turned = pelvis_path()
    assert "in place" in scene.pcdance.last_report
    assert np.abs(still[:, :2] - still[0, :2]).max() < 1e-4
    assert np.ptp(still[:, 2]) > 0.005  # the pelvis still rises and falls
    assert still_turned.max() < 0.1


def _add_root_bone(obj):
    """Parent the dancer's pelvis to a new bone 'root' on the floor (as UE5's and Rigify's rigs have)."""
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    bones = obj.data.edit_bones
    root = bones.new("root")
    root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.3, 0.0)
    bones["pelvis"].parent = root
    bpy.ops.object.mode_set(mode="OBJECT")


def test_root_bone_carries_the_travel_and_the_dance_ends_where_it_travelled(fresh_scene):
    """Root Motion Root Bone: the root bone's keys move it over the floor and turn it, the pelvis stays
    on its spot relative to it, and every bone is where the travelling dance puts it. A rig whose pelvis
    has no parent bone is refused by name, with nothing written."""
    obj = _dancer()
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    scene.pcdance.root_motion = "ROOT_BONE"
    before = obj.animation_data.action if obj.animation_data else None
    with pytest.raises(RuntimeError, match="no bone above its pelvis bone 'pelvis'"):
        bpy.ops.pcdance.generate()
    assert (obj.animation_data.action if obj.animation_data else None) == before
    _add_root_bone(obj)
    names = [b.name for b in obj.pose.bones if b.name != "root"]
    frames = range(1, 300, 23)

    def heads():
        out = []
        for frame in frames:
            scene.frame_set(frame)
            out.append([np.array(obj.matrix_world @ obj.pose.bones[n].head) for n in names])
        return np.array(out)

    scene.pcdance.root_motion = "TRAVEL"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    travelled = heads()
    scene.pcdance.root_motion = "ROOT_BONE"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    assert "on the root bone 'root'" in scene.pcdance.last_report
    assert np.abs(heads() - travelled).max() < 1e-3
    curves = {(fc.data_path, fc.array_index): fc for fc in fcurves(obj.animation_data.action)}
    root_x = np.array([k.co[1] for k in curves[('pose.bones["root"].location', 0)].keyframe_points])
    root_z = np.array([k.co[1] for k in curves[('pose.bones["root"].location', 2)].keyframe_points])
    assert max(np.ptp(root_x), np.ptp(root_z)) > 0.1  # the root bone travels (its rest frame: y up the bone)
    pelvis_x = np.array([k.co[1] for k in curves[('pose.bones["pelvis"].location', 0)].keyframe_points])
    assert np.ptp(pelvis_x) < 1e-4  # ... and the pelvis does not, sideways
