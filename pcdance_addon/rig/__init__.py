# SPDX-License-Identifier: GPL-3.0-or-later
"""Skeletons other than the canonical one: mapping them onto it, and the dance back onto them.

In: a source skeleton (``joint_maps`` finds its joints by name) or a Blender rig's rest pose and bone
map. ``canonicalize`` turns a source motion into a canonical one; ``retarget`` turns a canonical
motion into a rig's pose-bone channels; ``motion_files`` reads a motion file (through ``formats``) and
canonicalizes it and a rig pose back into canonical rotations (anchors);
``rig_pose`` holds the axis conventions shared with Blender; ``armature_source`` reads sampled
armature poses as a source motion.
"""
