# SPDX-License-Identifier: GPL-3.0-or-later
"""Every panel's draw code, run against a recording layout: each property it shows exists on the data
it names, each button is a registered operator with the settings it sets, each list and menu is
registered. Headless Blender never draws a panel, so a misspelt name would otherwise show first in
an animator's sidebar, as a Python error."""

import importlib

import bpy

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


class _Button:
    """What ``layout.operator`` returns: only the operator's own properties can be set on it."""

    def __init__(self, idname):
        module, name = idname.split(".")
        self._rna = getattr(getattr(bpy.ops, module), name).get_rna_type()

    def __setattr__(self, key, value):
        if key != "_rna":
            assert key in self._rna.properties, f"{self._rna.identifier} has no property {key}"
        object.__setattr__(self, key, value)


class RecordingLayout:
    def __init__(self, seen):
        self.seen = seen
        self.active = self.enabled = self.use_property_split = self.use_property_decorate = True

    def _nested(self, *args, **kwargs):
        return RecordingLayout(self.seen)

    row = column = box = split = grid_flow = column_flow = _nested

    def prop(self, data, name, **kwargs):
        assert name in data.bl_rna.properties, f"{data.bl_rna.identifier} has no property {name}"
        self.seen.append(("prop", name))

    def prop_search(self, data, name, search_data, search_name, **kwargs):
        assert name in data.bl_rna.properties and hasattr(search_data, search_name), (name, search_name)

    def operator(self, idname, **kwargs):
        self.seen.append(("operator", idname))
        return _Button(idname)

    def template_list(self, list_type, list_id, data, name, active_data, active_name, **kwargs):
        assert hasattr(bpy.types, list_type), f"{list_type} is not registered"
        assert name in data.bl_rna.properties and active_name in active_data.bl_rna.properties
        self.seen.append(("list", list_type))

    def menu(self, name, **kwargs):
        assert hasattr(bpy.types, name), f"menu {name} is not registered"
        self.seen.append(("menu", name))

    def label(self, **kwargs):
        self.seen.append(("label", kwargs.get("text", "")))

    def progress(self, **kwargs):
        self.seen.append(("progress", kwargs.get("text", "")))

    def separator(self, **kwargs):
        pass


def _draw_every_panel(installed):
    panels = importlib.import_module(f"{installed}.ui.panels")
    seen = []
    for cls in panels.classes:
        if issubclass(cls, bpy.types.Panel):
            cls.draw(type("Drawn", (), {"layout": RecordingLayout(seen)})(), bpy.context)
    return seen


def test_every_panel_draws_on_an_empty_scene_and_on_one_with_a_dance_and_takes(fresh_scene, installed):
    empty = _draw_every_panel(installed)
    assert ("operator", "pcdance.create_dancer") in empty
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    settings = bpy.context.scene.pcdance
    settings.song = str(SONG)
    settings.key_reduction = True  # its tolerances show too
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    full = _draw_every_panel(installed)
    for item in (
        ("list", "PCDANCE_UL_takes"),
        ("operator", "pcdance.take_next_seed"),
        ("operator", "pcdance.use_sound_strip"),
        ("prop", "dance_style"),
        ("prop", "beat_grid"),
        ("operator", "pcdance.mark_beats"),
        ("menu", "PCDANCE_MT_presets"),
        ("operator", "pcdance.add_preset"),
        ("prop", "key_angle_tolerance"),
    ):
        assert item in full, item
    assert any(kind == "label" and text.startswith("Style: ") for kind, text in full)
    # The UI lists draw their rows too.
    panels = importlib.import_module(f"{installed}.ui.panels")
    obj = bpy.context.active_object
    seen = []
    for cls, data, items in (
        (panels.PCDANCE_UL_takes, obj, obj.pcdance_takes),
        (panels.PCDANCE_UL_bone_map, obj, obj.pcdance_bone_map),
    ):
        for k, item in enumerate(items):
            cls.draw_item(None, bpy.context, RecordingLayout(seen), data, item, 0, None, "", k)
    assert ("label", obj.pcdance_takes[0].name) in seen
    # A moved beat grid shows the tempo the dance will step to, and a take made on it says so.
    settings.beat_grid = "half"
    assert bpy.ops.pcdance.generate() == {"FINISHED"}
    half = _draw_every_panel(installed)
    assert ("label", f"Danced on Half Time: {settings.song_tempo / 2:.0f} bpm") in half
    seen.clear()
    panels.PCDANCE_UL_takes.draw_item(
        None, bpy.context, RecordingLayout(seen), obj, obj.pcdance_takes[-1], 0, None, "", 1
    )
    assert any(kind == "label" and text.endswith(", half time") for kind, text in seen), seen


def test_the_panels_draw_while_a_dance_is_generated(fresh_scene, installed):
    bpy.context.scene.pcdance.running = True
    seen = _draw_every_panel(installed)
    assert any(kind == "progress" for kind, _ in seen) and ("operator", "pcdance.cancel_generation") in seen
    bpy.context.scene.pcdance.running = False
