# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's operators: thin bpy wrappers that gather context, call the core and report."""

import bpy

from . import anchor_ops, bone_map_ops, dancer_ops, database_ops, generate_ops, song_ops

classes = (
    *song_ops.classes,
    *database_ops.classes,
    *dancer_ops.classes,
    *anchor_ops.classes,
    *bone_map_ops.classes,
    *generate_ops.classes,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
