# SPDX-License-Identifier: GPL-3.0-or-later
"""Anchor poses from the viewport: pose the armature at a frame, press Add Anchor.

An anchor stores every pose bone's rotation (its basis, as the user set it) by bone name and the
frame. Enabled anchors show as timeline markers named ``PC-Dance anchor …``; the markers are
rebuilt from the anchors after every change, so they never drift from the list.
"""

import bpy

from ..scene.anchors import store_pose, sync_markers
from .active_armature import ArmatureOperator, active_armature


class PCDANCE_OT_add_anchor(ArmatureOperator):
    """Store the armature's current pose as an anchor at the current frame (replacing one already there)"""

    bl_idname = "pcdance.add_anchor"
    bl_label = "Add Anchor"

    def execute(self, context):
        obj = active_armature(context)
        frame = context.scene.frame_current
        anchors = obj.pcdance_anchors
        index = next((k for k, a in enumerate(anchors) if a.frame == frame), None)
        if index is None:
            anchor = anchors.add()
            anchor.frame = frame
            index = len(anchors) - 1
        anchor = anchors[index]
        store_pose(anchor, obj)
        obj.pcdance_anchor_index = index
        sync_markers(context.scene, obj)
        self.report({"INFO"}, f"Anchor at frame {frame}: {len(anchor.bones)} bones")
        return {"FINISHED"}


class _IndexedAnchorOperator(ArmatureOperator):
    index: bpy.props.IntProperty(name="Anchor", default=-1, description="Anchor index; -1 for the active one")

    def anchor(self, context):
        obj = active_armature(context)
        index = self.index if self.index >= 0 else obj.pcdance_anchor_index
        if not 0 <= index < len(obj.pcdance_anchors):
            self.report({"ERROR"}, f"'{obj.name}' has no anchor {index + 1}")
            return obj, None, index
        return obj, obj.pcdance_anchors[index], index


class PCDANCE_OT_remove_anchor(_IndexedAnchorOperator):
    """Remove the anchor"""

    bl_idname = "pcdance.remove_anchor"
    bl_label = "Remove Anchor"

    def execute(self, context):
        obj, anchor, index = self.anchor(context)
        if anchor is None:
            return {"CANCELLED"}
        obj.pcdance_anchors.remove(index)
        obj.pcdance_anchor_index = min(index, len(obj.pcdance_anchors) - 1)
        sync_markers(context.scene, obj)
        return {"FINISHED"}


class PCDANCE_OT_jump_to_anchor(_IndexedAnchorOperator):
    """Go to the anchor's frame"""

    bl_idname = "pcdance.jump_to_anchor"
    bl_label = "Jump to Anchor"
    bl_options = {"REGISTER"}

    def execute(self, context):
        _obj, anchor, _index = self.anchor(context)
        if anchor is None:
            return {"CANCELLED"}
        context.scene.frame_set(anchor.frame)
        return {"FINISHED"}


class PCDANCE_OT_update_anchor(_IndexedAnchorOperator):
    """Replace the anchor's pose with the armature's current pose (its frame stays)"""

    bl_idname = "pcdance.update_anchor"
    bl_label = "Update Anchor from Pose"

    def execute(self, context):
        obj, anchor, _index = self.anchor(context)
        if anchor is None:
            return {"CANCELLED"}
        store_pose(anchor, obj)
        return {"FINISHED"}


classes = (PCDANCE_OT_add_anchor, PCDANCE_OT_remove_anchor, PCDANCE_OT_jump_to_anchor, PCDANCE_OT_update_anchor)
