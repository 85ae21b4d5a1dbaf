# SPDX-License-Identifier: GPL-3.0-or-later
"""The user's own presets of the Advanced settings, with Blender's preset machinery (``AddPresetBase``):
each is a small Python file in the user's ``scripts/presets/pc_dance`` that sets the scene's settings."""

import re

import bpy
from bl_operators.presets import AddPresetBase

from ..ui.properties import PRESET_SETTINGS, PRESET_SUBDIR


def _plain(name: str) -> str:
    """A name without its parenthesis, case, spaces or punctuation: "On the Beat (not validated)" is "onthebeat"."""
    return re.sub(r"[^a-z0-9]", "", name.split("(")[0].lower())


def is_builtin_preset_name(name: str) -> bool:
    """Whether ``name`` is, give or take case and punctuation, a built-in weight preset's key or name."""
    from ..pcdance_addon.synthesis.presets import PRESETS

    taken = {_plain(key) for key in PRESETS} | {_plain(entry["label"]) for entry in PRESETS.values()}
    return _plain(name) in taken


class PCDANCE_OT_add_preset(AddPresetBase, bpy.types.Operator):
    """Save the Advanced settings (weights, variation and material) as a preset of your own, or remove the active one"""

    bl_idname = "pcdance.add_preset"
    bl_label = "Add PC-Dance Preset"
    preset_menu = "PCDANCE_MT_presets"
    preset_subdir = PRESET_SUBDIR
    preset_defines = ["settings = bpy.context.scene.pcdance"]
    preset_values = [f"settings.{name}" for name in PRESET_SETTINGS]

    def execute(self, context):
        adding = not (self.remove_name or self.remove_active)
        if adding:
            if is_builtin_preset_name(self.name):
                self.report({"ERROR"}, f"'{self.name.strip()}' is a built-in preset's name: choose another")
                return {"CANCELLED"}
            if bpy.utils.preset_find(self.as_filename(self.name), self.preset_subdir):
                self.report({"ERROR"}, f"A preset named '{self.name.strip()}' already exists: choose another name")
                return {"CANCELLED"}
        return super().execute(context)


classes = (PCDANCE_OT_add_preset,)
