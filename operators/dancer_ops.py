# SPDX-License-Identifier: GPL-3.0-or-later
"""Operator: add an armature of the canonical skeleton, with a simple body, for users who have no rig."""

import bpy


class PCDANCE_OT_create_dancer(bpy.types.Operator):
    """Add an armature with PC-Dance's canonical 22-joint skeleton and a simple body, in T-pose, on the floor"""

    bl_idname = "pcdance.create_dancer"
    bl_label = "Create Dancer"
    bl_options = {"REGISTER", "UNDO"}

    with_body: bpy.props.BoolProperty(
        name="Body", description="Add a simple mesh body skinned to the bones, so renders show the dancer", default=True
    )

    def execute(self, context):
        from ..pcdance_addon.motion import skeleton
        from ..scene.action_writer import create_dancer
        from ..scene.dancer_body import add_body
        from ..scene.rig_binding import store_map

        if context.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        obj = create_dancer(
            context, skeleton.JOINT_NAMES, skeleton.PARENTS, skeleton.OFFSETS, skeleton.REST_PELVIS_HEIGHT
        )
        store_map(obj, {name: name for name in skeleton.JOINT_NAMES})
        if self.with_body:
            add_body(context, obj)
        self.report({"INFO"}, f"Added '{obj.name}' with {len(obj.data.bones)} bones")
        return {"FINISHED"}


classes = (PCDANCE_OT_create_dancer,)
