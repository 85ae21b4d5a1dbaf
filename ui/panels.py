# SPDX-License-Identifier: GPL-3.0-or-later
"""The PC-Dance sidebar panels."""

import bpy


class PCDANCE_PT_main(bpy.types.Panel):
    bl_label = "PC-Dance"
    bl_idname = "PCDANCE_PT_main"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "PC-Dance"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.pcdance
        box = layout.box()
        box.label(text="Song", icon="SOUND")
        box.prop(settings, "song", text="")
        box.prop(settings, "seed")
        box.operator("pcdance.generate", icon="PLAY")
        box = layout.box()
        box.label(text="Motion database", icon="ARMATURE_DATA")
        box.prop(settings, "database", text="")
        box.operator("pcdance.database_summary", text="Default Database Summary", icon="INFO")
        box = layout.box()
        box.label(text="Dancer", icon="OUTLINER_OB_ARMATURE")
        box.operator("pcdance.create_dancer", icon="ADD")


classes = (PCDANCE_PT_main,)
