# SPDX-License-Identifier: GPL-3.0-or-later
"""A database from FBX and glTF libraries headless: files that Blender's own exporters write from a
known motion, read back by Blender's own importers in batch mode's --build-db."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.conftest import FIXTURES


def _dancer_with_salsa(installed):
    aw = importlib.import_module(f"{installed}.scene.action_writer")
    loaders = importlib.import_module(f"{installed}.pcdance_addon.rig.motion_files")
    rig_binding = importlib.import_module(f"{installed}.scene.rig_binding")
    motion = loaders.load_clip(FIXTURES / "cmu_60_01_trim.bvh").motion.resampled(30.0)  # 2.5 s at 30 fps
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    obj = bpy.context.active_object
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    aw.write_action(obj, motion, 30.0, "salsa", rig_binding.binding_for(obj))
    scene.frame_start, scene.frame_end = 1, motion.n_frames  # what the exporters bake
    return obj, motion


def test_batch_builds_a_database_from_fbx_and_gltf_and_lists_the_file_it_could_not_read(
    fresh_scene, installed, tmp_path
):
    obj, motion = _dancer_with_salsa(installed)
    fbx, glb = tmp_path / "salsa.fbx", tmp_path / "salsa.glb"
    assert bpy.ops.export_scene.fbx(filepath=str(fbx), use_selection=True, bake_anim=True, add_leaf_bones=False) == {
        "FINISHED"
    }
    assert bpy.ops.export_scene.gltf(filepath=str(glb), export_format="GLB", use_selection=True) == {"FINISHED"}
    broken = tmp_path / "broken.fbx"
    broken.write_bytes(b"Kaydara FBX Binary  \x00 not really")
    out = tmp_path / "library.npz"
    folder = Path(sys.modules[installed].__file__).parent
    run = subprocess.run(
        [sys.executable, "-m", "batch", "--build-db", str(out), str(fbx), str(glb), str(broken)],
        cwd=folder, env=dict(os.environ), capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    assert "1 file(s) left out" in run.stderr and "broken.fbx: Blender's FBX importer could not read it" in run.stderr
    assert "import   [####################] 100.0%" in run.stderr
    database = importlib.import_module(f"{installed}.pcdance_addon.formats.database")
    db = database.load_database(out)
    assert sorted(Path(s["name"]).name for s in db.sources) == ["salsa.fbx", "salsa.glb"]
    per_clip = motion.n_frames // 60
    assert db.n_units == 2 * per_clip
    # Each file's units are those of the motion that was exported (joint positions within 2 cm).
    want = database.build_database([motion]).positions
    for unit in (0, per_clip):
        got = db.positions[unit : unit + per_clip]
        assert np.abs(got - want).max() < 0.02, db.sources[int(db.source_index[unit])]["name"]


def test_build_db_with_nothing_readable_writes_nothing(installed, tmp_path):
    folder = Path(sys.modules[installed].__file__).parent
    (tmp_path / "a.fbx").write_bytes(b"nope")
    (tmp_path / "c.txt").write_text("not motion")
    out = tmp_path / "never.npz"
    run = subprocess.run(
        [sys.executable, "-m", "batch", "--build-db", str(out), str(tmp_path / "a.fbx"), str(tmp_path / "b.bvh"),
         str(tmp_path / "c.txt")],
        cwd=folder, env=dict(os.environ), capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 2 and "no file could be read" in run.stderr, run.stderr[-2000:]
    assert "b.bvh: file not found" in run.stderr and "c.txt: not a motion file" in run.stderr
    assert not out.exists() and "Traceback" not in run.stderr


def _has_operator(group: str, name: str) -> bool:
    try:
        getattr(getattr(bpy.ops, group), name).get_rna_type()
    except KeyError:
        return False
    return True


def test_collada_builds_where_blender_has_it_and_is_named_where_it_does_not(fresh_scene, installed, tmp_path):
    """Blender 5.0 dropped COLLADA; 4.2 and 4.5 still read and write it."""
    sampling = importlib.import_module(f"{installed}.scene.armature_sampling")
    obj, motion = _dancer_with_salsa(installed)
    dae = tmp_path / "salsa.dae"
    if not _has_operator("wm", "collada_export"):
        dae.write_text("<COLLADA/>")
        refused = pytest.raises(ValueError, match=r"salsa\.dae: Blender .* has no COLLADA importer")
        with refused, sampling.imported_motion(str(dae)):
            pass
        return
    assert bpy.ops.wm.collada_export(filepath=str(dae), selected=True, include_animations=True) == {"FINISHED"}
    before = len(bpy.data.objects)
    with sampling.imported_motion(str(dae)) as (rig, action, fps):
        assert rig.type == "ARMATURE" and action.frame_range[1] - action.frame_range[0] >= motion.n_frames - 2
    assert len(bpy.data.objects) == before  # what the import added is gone again
