# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's operators: thin bpy wrappers that gather context, call the core and report."""

import bpy

from ..scene import song_analysis
from . import (
    anchor_ops,
    bone_map_ops,
    crowd_ops,
    dancer_ops,
    database_ops,
    generate_ops,
    preset_ops,
    regenerate_ops,
    song_ops,
    take_ops,
)

classes = (
    *song_ops.classes,
    *database_ops.classes,
    *dancer_ops.classes,
    *anchor_ops.classes,
    *bone_map_ops.classes,
    *generate_ops.classes,
    *take_ops.classes,
    *preset_ops.classes,
    *regenerate_ops.classes,
    *crowd_ops.classes,
)


@bpy.app.handlers.persistent
def stop_jobs_before_load(*_args):
    """A file is about to load: the workers' scenes go with the old file, so their jobs stop now."""
    generate_ops.stop_running_jobs()


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.app.handlers.load_pre.append(stop_jobs_before_load)


def unregister():
    generate_ops.stop_running_jobs()
    if stop_jobs_before_load in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(stop_jobs_before_load)
    if bpy.app.timers.is_registered(song_analysis.poll_song_analysis):
        bpy.app.timers.unregister(song_analysis.poll_song_analysis)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
