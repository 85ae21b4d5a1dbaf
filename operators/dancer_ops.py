# SPDX-License-Identifier: GPL-3.0-or-later
"""Operator: add an armature of the canonical skeleton for users who have no rig."""

import bpy


class PCDANCE_OT_create_dancer(bpy.types.Operator):
    """Add an armature with PC-Dance's canonical 22-joint skeleton, in T-pose, standing on the floor"""

    bl_idname = "pcdance.create_dancer"
    bl_label = "Create Dancer"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..pcdance_addon import skeleton
        from .action_writer import create_dancer

        if context.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        obj = create_dancer(
            context, skeleton.JOINT_NAMES, skeleton.PARENTS, skeleton.OFFSETS, skeleton.REST_PELVIS_HEIGHT
        )
        self.report({"INFO"}, f"Added '{obj.name}' with {len(obj.data.bones)} bones")
        return {"FINISHED"}


classes = (PCDANCE_OT_create_dancer,)
