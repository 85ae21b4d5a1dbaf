# SPDX-License-Identifier: GPL-3.0-or-later
"""All of the add-on's scene settings in one PropertyGroup (Rigify's pattern), at ``scene.pcdance``."""

import bpy


class PCDanceSettings(bpy.types.PropertyGroup):
    song: bpy.props.StringProperty(
        name="Song",
        description="The music to dance to (WAV, FLAC, Ogg Vorbis or MP3)",
        subtype="FILE_PATH",
        default="",
    )
    database: bpy.props.StringProperty(
        name="Database",
        description="Motion database (.npz); empty for the one that ships with the add-on",
        subtype="FILE_PATH",
        default="",
    )
    seed: bpy.props.IntProperty(
        name="Seed",
        description="Another seed breaks near-ties differently and gives another dance for the same song",
        default=0,
        min=0,
    )


classes = (PCDanceSettings,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.pcdance = bpy.props.PointerProperty(type=PCDanceSettings)


def unregister():
    del bpy.types.Scene.pcdance
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
