# SPDX-License-Identifier: GPL-3.0-or-later
"""The user's own presets (Blender's preset menu) and the Advanced panel in an animator's words."""

import importlib
from pathlib import Path

import bpy
import pytest


def _preset_folder() -> Path:
    return Path(bpy.utils.user_resource("SCRIPTS", path="presets/pc_dance", create=True))


def test_a_saved_preset_brings_the_advanced_settings_back_and_a_taken_name_is_refused(fresh_scene, installed):
    properties = importlib.import_module(f"{installed}.ui.properties")
    settings = bpy.context.scene.pcdance
    settings.lambda_transition, settings.delta, settings.variation, settings.seed = 7.5, 35.0, 0.6, 4
    assert bpy.ops.pcdance.add_preset(name="Loose Cuts") == {"FINISHED"}
    saved = _preset_folder() / "Loose_Cuts.py"
    assert saved.is_file()
    text = saved.read_text()
    assert all(f"settings.{name} = " in text for name in properties.PRESET_SETTINGS)
    assert "settings.seed" not in text  # each take's own choice, not a preset's
    settings.preset = "on-the-beat"  # the built-in preset overwrites the weights ...
    settings.lambda_transition, settings.delta, settings.variation = 2.0, 20.0, 0.25
    assert bpy.ops.script.execute_preset(filepath=str(saved), menu_idname="PCDANCE_MT_presets") == {"FINISHED"}
    assert (settings.lambda_transition, settings.delta) == (7.5, 35.0)  # ... and the saved one brings them back
    assert settings.variation == pytest.approx(0.6) and settings.seed == 4
    # Bad names: one taken, a built-in preset's (give or take case and punctuation).
    with pytest.raises(RuntimeError, match="A preset named 'Loose Cuts' already exists"):
        bpy.ops.pcdance.add_preset(name="Loose Cuts")
    with pytest.raises(RuntimeError, match="'on the beat' is a built-in preset's name"):
        bpy.ops.pcdance.add_preset(name="on the beat")
    assert sorted(p.name for p in _preset_folder().iterdir()) == ["Loose_Cuts.py"]
    assert bpy.ops.pcdance.add_preset(name="Loose Cuts", remove_name=True) == {"FINISHED"}
    assert not saved.exists()


def test_the_advanced_panel_speaks_an_animators_words_with_the_papers_names_in_the_tooltips(fresh_scene, installed):
    properties = importlib.import_module(f"{installed}.ui.properties")
    rna = bpy.context.scene.pcdance.bl_rna.properties
    symbols = ("lambda", "theta", "delta", "alpha", "beta", "(p)", "eq.")
    for name in (*properties.ADVANCED_WEIGHTS, "theta", "general_fraction", "delta"):
        label, tip = rna[name].name, rna[name].description
        assert not any(s in label.lower() for s in symbols), label
        if name.startswith("lambda_") and name not in ("lambda_tempo", "lambda_energy"):
            assert "lambda" in tip and "eq. " in tip and "paper " in tip, (name, tip)  # the paper's own
    for name, symbol in (("theta", "theta (eq. 10"), ("delta", "delta (eq. 2"), ("repetition_alpha", "alpha")):
        assert rna[name].description.startswith(symbol), rna[name].description
