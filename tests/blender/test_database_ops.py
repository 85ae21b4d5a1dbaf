# SPDX-License-Identifier: GPL-3.0-or-later
"""Build Database: from the selected armatures' actions and from BVH files via Blender's importer."""

import importlib

import bpy
import numpy as np
import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
BVH = FIXTURES / "cmu_60_01_trim.bvh"


def _relative(positions):
    return positions - positions[:, :1]


def test_build_from_the_selected_armatures_action(fresh_scene, installed, tmp_path):
    database = importlib.import_module(f"{installed}.pcdance_addon.formats.database")
    scene = bpy.context.scene
    scene.render.fps = 30
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    obj = bpy.context.active_object
    action = obj.animation_data.action
    out = tmp_path / "mine.npz"
    scene.pcdance.database_out = str(out)
    scene.frame_set(17)
    assert bpy.ops.pcdance.build_database_from_actions() == {"FINISHED"}
    assert scene.frame_current == 17 and obj.animation_data.action == action  # put back
    db = database.load_database(out)
    assert db.n_units == 6 and db.style_embedding.shape == (6, 32)
    assert scene.pcdance.database == str(out)
    # The units are the dance itself, root-relative, to well under a centimetre.
    generate = importlib.import_module(f"{installed}.pcdance_addon.synthesis.generate")
    dance, _ = generate.generate(SONG, settings=scene.pcdance.synthesis_settings())
    want = _relative(dance.result.motion.positions()[:60])
    assert 100 * np.abs(_relative(db.positions[0]) - want).max() < 0.5
    # The new database dances.
    assert bpy.ops.pcdance.generate() == {"FINISHED"}


def test_build_from_bvh_files_matches_the_cores_own_reader(fresh_scene, installed, tmp_path):
    database = importlib.import_module(f"{installed}.pcdance_addon.formats.database")
    loaders = importlib.import_module(f"{installed}.pcdance_addon.rig.motion_files")
    scene = bpy.context.scene
    scene.render.fps = 30
    objects_before = set(bpy.data.objects.keys())
    out = tmp_path / "bvh.npz"
    scene.pcdance.database_out = str(out)
    result = bpy.ops.pcdance.build_database_from_bvh(directory=str(FIXTURES), files=[{"name": BVH.name}])
    assert result == {"FINISHED"}
    assert set(bpy.data.objects.keys()) == objects_before and len(bpy.data.actions) == 0  # importer's rig removed
    db = database.load_database(out)
    core = loaders.load_clip(BVH).motion.resampled(30.0)
    assert db.n_units == core.n_frames // 60
    diff = _relative(db.positions[0]) - _relative(core.positions()[:60])
    per_joint = 100 * np.linalg.norm(diff, axis=-1).max(axis=0)
    assert per_joint.max() < 0.2, per_joint  # cm: about 0.07 at the toes, 0.05 at the wrists
    # Add Mirrored: the same clip and its left-right mirror image, each unit with its motion beats.
    mirror = importlib.import_module(f"{installed}.pcdance_addon.motion.mirror")
    scene.pcdance.database_mirror = True
    scene.pcdance.database_out = str(tmp_path / "mirrored.npz")
    assert bpy.ops.pcdance.build_database_from_bvh(directory=str(FIXTURES), files=[{"name": BVH.name}]) == {"FINISHED"}
    both = database.load_database(tmp_path / "mirrored.npz")
    assert both.n_units == 2 * db.n_units and both.sources[1]["mirrored"] is True
    original, image = both.positions[both.source_index == 0], both.positions[both.source_index == 1]
    assert np.abs(image - original[:, :, mirror.TWIN] @ mirror.REFLECT).max() < 1e-6
    assert (both.beat_times >= 0).any(axis=1).all()


def test_bad_inputs_build_nothing(fresh_scene, tmp_path):
    scene = bpy.context.scene
    out = tmp_path / "never.npz"
    scene.pcdance.database_out = str(out)
    with pytest.raises(RuntimeError, match="Select one or more armatures"):
        bpy.ops.pcdance.build_database_from_actions()
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    with pytest.raises(RuntimeError, match="have no action"):
        bpy.ops.pcdance.build_database_from_actions()
    with pytest.raises(RuntimeError, match="missing.bvh: file not found"):
        bpy.ops.pcdance.build_database_from_bvh(directory=str(tmp_path), files=[{"name": "missing.bvh"}])
    garbage = tmp_path / "garbage.bvh"
    garbage.write_text("HIERARCHY\nROOT oops {\n")
    with pytest.raises(RuntimeError, match="garbage.bvh"):
        bpy.ops.pcdance.build_database_from_bvh(directory=str(tmp_path), files=[{"name": "garbage.bvh"}])
    scene.pcdance.database_out = str(tmp_path / "no" / "such" / "folder.npz")
    with pytest.raises(RuntimeError, match="does not exist"):
        bpy.ops.pcdance.build_database_from_bvh(directory=str(FIXTURES), files=[{"name": BVH.name}])
    # The default "//..." path of an unsaved blend file would land in Blender's working directory.
    assert not bpy.data.filepath
    scene.pcdance.database_out = "//pcdance_motion_db.npz"
    with pytest.raises(RuntimeError, match="relative to the blend file, which is not saved yet"):
        bpy.ops.pcdance.build_database_from_bvh(directory=str(FIXTURES), files=[{"name": BVH.name}])
    assert not out.exists() and not list(tmp_path.glob("*.npz"))


def test_a_build_from_the_ui_runs_on_the_worker_and_esc_leaves_nothing(fresh_scene, installed, tmp_path):
    """The modal path (GenerationRun, as the button's invoke starts it): the core's build on a worker
    while Blender stays live, the file saved at the end; cancelled, nothing is written."""
    import time

    ops = importlib.import_module(f"{installed}.operators.generate_ops")
    db_ops = importlib.import_module(f"{installed}.operators.database_ops")
    scene = bpy.context.scene
    scene.render.fps = 30
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    scene.pcdance.song = str(SONG)
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    rigs = db_ops.PCDANCE_OT_build_database_from_actions.inputs(None, bpy.context)
    sources = db_ops.PCDANCE_OT_build_database_from_actions.collect(None, bpy.context, rigs)
    out = tmp_path / "worker.npz"
    run = ops.GenerationRun(
        db_ops.BuildRequest(sources, str(out), False), work=db_ops.build_core, finish=db_ops.finish_build
    )
    run.start(bpy.context)
    assert scene.pcdance.running and not bpy.ops.pcdance.generate.poll()  # one job at a time
    while (ended := run.tick(bpy.context)) is None:
        time.sleep(0.05)
    assert ended[0] == "INFO" and "Built worker.npz" in ended[1], ended
    assert out.is_file() and scene.pcdance.database == str(out) and not scene.pcdance.running
    cancelled = tmp_path / "cancelled.npz"
    run = ops.GenerationRun(
        db_ops.BuildRequest(sources, str(cancelled), False), work=db_ops.build_core, finish=db_ops.finish_build
    )
    run.start(bpy.context)
    run.job.cancel()
    while (ended := run.tick(bpy.context)) is None:
        time.sleep(0.05)
    assert ended == ("WARNING", "Database build cancelled: nothing was written")
    assert not cancelled.exists() and scene.pcdance.database == str(out)
