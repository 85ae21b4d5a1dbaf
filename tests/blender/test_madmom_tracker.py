# SPDX-License-Identifier: GPL-3.0-or-later
"""The opt-in madmom tracker: refused with how to install it (and its licence) while absent, then
working once its own zip (pc_dance_madmom, never part of PC-Dance's zips) is installed as a user
installs it. Runs after the tests that use the main zip alone: its wheels stay for the session."""

import importlib
import io
import os
from contextlib import redirect_stderr
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.blender.keys import fcurves
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _madmom_zip() -> Path:
    given = os.environ.get("PCDANCE_MADMOM_ZIP")
    if not given:
        pytest.skip("PCDANCE_MADMOM_ZIP is not set (make test-blender builds it)")
    return Path(given)


def _preferences(installed):
    # Looked up each time: reading the home file replaces the preferences' Python objects.
    return bpy.context.preferences.addons[installed].preferences


def test_madmom_is_refused_until_its_zip_is_installed_then_dances(fresh_scene, installed, tmp_path):
    beats = importlib.import_module(f"{installed}.pcdance_addon.music.trackers")
    music = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    batch = importlib.import_module(f"{installed}.batch")
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    dancer = bpy.context.active_object
    bpy.context.scene.pcdance.song = str(SONG)
    _preferences(installed).beat_tracker = "madmom"
    try:
        # bpy 5.0.1's environment holds every package of the core, madmom among them; the bare tiers
        # (5.3, 4.5, 4.2) hold only what the zips install, as a user's Blender does.
        if importlib.util.find_spec("madmom") is None:
            with pytest.raises(RuntimeError) as refused:
                bpy.ops.pcdance.generate()
            message = str(refused.value)
            assert "madmom is not installed" in message and "CC BY-NC-SA 4.0" in message
            assert "pc_dance_madmom-" in message and "Install from Disk" in message
            assert "Traceback" not in message and dancer.animation_data is None
            err = io.StringIO()
            with redirect_stderr(err):
                code = batch.run(["--audio", str(SONG), "--beat-tracker", "madmom", "--bvh", str(tmp_path / "x.bvh")])
            assert code == 2 and "madmom is not installed" in err.getvalue() and "Traceback" not in err.getvalue()
            assert not list(tmp_path.iterdir())
            bpy.ops.wm.read_homefile(use_empty=True)  # batch mode works on a scene of its own
            assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
            dancer = bpy.context.active_object
            bpy.context.scene.pcdance.song = str(SONG)
            assert _preferences(installed).beat_tracker == "madmom"  # the preferences outlive the scene

        # The documented step: install the madmom zip from disk, enabled.
        result = bpy.ops.extensions.package_install_files(
            filepath=str(_madmom_zip()), repo="user_default", enable_on_install=True
        )
        assert result == {"FINISHED"}
        importlib.invalidate_caches()
        assert beats.madmom_available()
        madmom = importlib.import_module("madmom")
        if bpy.app.version < (5, 0, 0) or bpy.app.version >= (5, 1, 0):
            assert Path(madmom.__file__).is_relative_to(os.environ["BLENDER_USER_RESOURCES"]), madmom.__file__

        found = music.analyze(SONG, "madmom")
        assert found.tracker == beats.MADMOM and "non-commercial" in found.tracker
        default = music.analyze(SONG, "beatnet")
        # BeatNet hears this clip at half madmom's tempo: every BeatNet beat is one of madmom's.
        near = np.abs(default.beats[:, None] - found.beats[None, :]).min(axis=1)
        assert np.mean(near <= 0.07) >= 0.9
        assert bpy.ops.pcdance.generate() == {"FINISHED"}
        action = dancer.animation_data.action
        scene = bpy.context.scene
        assert len(fcurves(action)) == 22 * 4 + 3
        assert len(fcurves(action)[0].keyframe_points) == scene.frame_end - scene.frame_start + 1  # a key a frame
    finally:
        _preferences(installed).beat_tracker = "beatnet"
