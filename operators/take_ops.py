# SPDX-License-Identifier: GPL-3.0-or-later
"""The Takes list's buttons: play a take, keep one and delete the others, delete one, and the next seed."""

import bpy

from ..scene.takes import delete_take, keep_take, play_take
from .active_armature import active_armature


def _selected_take(context):
    """(armature, index of its selected take), or (armature or None, None) when there is none."""
    obj = active_armature(context)
    if obj is None or not len(obj.pcdance_takes):
        return obj, None
    return obj, min(max(obj.pcdance_take_index, 0), len(obj.pcdance_takes) - 1)


class _TakeOperator:
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj, index = _selected_take(context)
        if index is None:
            cls.poll_message_set("No takes yet: each Generate on the active armature makes one")
            return False
        return True


class PCDANCE_OT_take_play(_TakeOperator, bpy.types.Operator):
    """Play the selected take: make its action the armature's"""

    bl_idname = "pcdance.take_play"
    bl_label = "Play Take"

    def execute(self, context):
        obj, index = _selected_take(context)
        take = obj.pcdance_takes[index]
        if take.action is None:
            self.report({"ERROR"}, f"Take '{take.name}' has no action any more (it was deleted): delete the take")
            return {"CANCELLED"}
        play_take(obj, index)
        self.report({"INFO"}, f"Playing take '{take.name}'")
        return {"FINISHED"}


class PCDANCE_OT_take_keep(_TakeOperator, bpy.types.Operator):
    """Keep the selected take and delete every other take on this armature, with their actions"""

    bl_idname = "pcdance.take_keep"
    bl_label = "Keep Only This Take"

    def execute(self, context):
        obj, index = _selected_take(context)
        if obj.pcdance_takes[index].action is None:
            self.report({"ERROR"}, f"Take '{obj.pcdance_takes[index].name}' has no action any more: nothing to keep")
            return {"CANCELLED"}
        self.report({"INFO"}, keep_take(obj, index).capitalize())
        return {"FINISHED"}


class PCDANCE_OT_take_delete(_TakeOperator, bpy.types.Operator):
    """Delete the selected take and its action (an action an NLA strip or another object uses stays)"""

    bl_idname = "pcdance.take_delete"
    bl_label = "Delete Take"

    def execute(self, context):
        obj, index = _selected_take(context)
        self.report({"INFO"}, delete_take(obj, index).capitalize())
        return {"FINISHED"}


class PCDANCE_OT_take_next_seed(_TakeOperator, bpy.types.Operator):
    """Generate the next variation: the selected take's seed plus one, with its preset and dance style"""

    bl_idname = "pcdance.take_next_seed"
    bl_label = "Next Seed"
    bl_options = {"UNDO"}  # Generate's own: not REGISTER, so Repeat Last never reruns a generation

    def execute(self, context):
        return self._next(context, "EXEC_DEFAULT")

    def invoke(self, context, event):
        return self._next(context, "INVOKE_DEFAULT")

    def _next(self, context, mode):
        obj, index = _selected_take(context)
        take, settings = obj.pcdance_takes[index], context.scene.pcdance
        settings.seed = take.seed + 1
        if take.preset:
            try:
                settings.preset = take.preset
            except TypeError:
                self.report({"WARNING"}, f"Preset '{take.preset}' no longer exists: the current weights are used")
        if take.style:
            settings.dance_style = take.style
        if take.beat_grid:
            settings.beat_grid = take.beat_grid
        if not bpy.ops.pcdance.generate.poll():
            self.report({"ERROR"}, "Generate cannot run now (a dance is being generated, or no song is chosen)")
            return {"CANCELLED"}
        return bpy.ops.pcdance.generate(mode)


classes = (PCDANCE_OT_take_play, PCDANCE_OT_take_keep, PCDANCE_OT_take_delete, PCDANCE_OT_take_next_seed)
