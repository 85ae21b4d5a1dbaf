# SPDX-License-Identifier: GPL-3.0-or-later
"""Panels in the 3D View sidebar, tab "PC-Dance"."""

import bpy

from . import panels, preferences, properties

classes = (*preferences.classes, *panels.classes)


def register():
    properties.register()
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
    properties.unregister()
