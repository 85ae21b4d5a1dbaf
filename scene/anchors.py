# SPDX-License-Identifier: GPL-3.0-or-later
"""Anchor poses on the armature: the pose stored as it is seen, and the anchors' timeline markers.

An anchor stores every pose bone's rotation (its basis, as the user set it) by bone name and the
frame. Enabled anchors show as timeline markers named ``PC-Dance anchor …``; the markers are
rebuilt from the anchors after every change, so they never drift from the list.
"""

import bpy

MARKER_PREFIX = "PC-Dance anchor"


def store_pose(anchor, obj) -> None:
    """Copy the armature's pose as it is seen (every bone's rotation, as a quaternion) into ``anchor``.

    The evaluated (visual) pose, not the bones' own channels: on a constrained rig (an IK leg, a
    copy-rotation) the anchor stores where the bone is drawn, which is what the animator posed.
    """
    bpy.context.view_layer.update()  # constraints evaluated for the pose as it stands now
    anchor.bones.clear()
    for pose_bone in obj.pose.bones:
        item = anchor.bones.add()
        item.name = pose_bone.name
        visual = obj.convert_space(pose_bone=pose_bone, matrix=pose_bone.matrix, from_space="POSE", to_space="LOCAL")
        item.rotation = visual.to_quaternion()


def sync_markers(scene, obj) -> None:
    """Timeline markers for the enabled anchors of ``obj`` (the active armature); others removed."""
    for marker in [m for m in scene.timeline_markers if m.name.startswith(MARKER_PREFIX)]:
        scene.timeline_markers.remove(marker)
    if obj is None or obj.type != "ARMATURE":
        return
    for k, anchor in enumerate(obj.pcdance_anchors):
        if anchor.enabled:
            scene.timeline_markers.new(f"{MARKER_PREFIX} {k + 1}", frame=anchor.frame)
