# SPDX-License-Identifier: GPL-3.0-or-later
"""The PC-Dance sidebar panels (3D View, tab "PC-Dance"), in workflow order: dancer, bone map, song,
anchors, generate, takes, crowd, database, advanced."""

import bpy

from ..pcdance_addon.music.beat_grid import AS_TRACKED, BEAT_GRIDS, TEMPO_FACTOR
from .preferences import tracker_label
from .properties import ADVANCED_WEIGHTS, PRESET_SUBDIR


class _PCDancePanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "PC-Dance"


class PCDANCE_PT_main(_PCDancePanel, bpy.types.Panel):
    """The PC-Dance tab: its sub-panels in workflow order (Dancer, Bone Map, Song, Anchor Poses,
    Generate, Takes, Crowd, Motion Database, Advanced), and a running generation's progress on top."""

    bl_label = "PC-Dance"
    bl_idname = "PCDANCE_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.pcdance
        obj = context.active_object
        target = obj.name if obj is not None and obj.type == "ARMATURE" else "none: select an armature"
        layout.label(text=f"Dancer: {target}", icon="OUTLINER_OB_ARMATURE")
        if settings.running:
            row = layout.row()
            text = f"{settings.running_stage or 'Generating'} {100 * settings.running_progress:.0f}%"
            if hasattr(row, "progress"):  # UILayout.progress: Blender 4.0 and later
                row.progress(factor=settings.running_progress, type="BAR", text=text)
            else:
                row.label(text=text, icon="SORTTIME")
            row.operator("pcdance.cancel_generation", icon="CANCEL", text="")


class PCDANCE_PT_generate(_PCDancePanel, bpy.types.Panel):
    bl_label = "Generate"
    bl_parent_id = "PCDANCE_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.pcdance
        if not settings.running:
            row = layout.row()
            row.prop(settings, "beat_sync")
            row.prop(settings, "foot_lock")
            if settings.song_analysing:
                layout.label(text="Generate waits for the song's analysis", icon="SORTTIME")
            elif not settings.song:
                layout.label(text="Choose a song (Song, above) to generate", icon="INFO")
            layout.operator("pcdance.generate", icon="PLAY")
            col = layout.column(heading="After Generate", align=True)
            col.prop(settings, "song_to_sequencer")
            col.prop(settings, "scene_timing")
            col.prop(settings, "beat_markers")
            col.prop(settings, "push_to_nla")
            col.prop(settings, "root_motion")
            col.prop(settings, "rig_controls")
            col.prop(settings, "key_reduction")
            if settings.key_reduction:
                row = col.row(align=True)
                row.prop(settings, "key_angle_tolerance", text="Angle")
                row.prop(settings, "key_distance_tolerance", text="cm")
        if settings.last_report:
            # One short line per clause: the sidebar cuts a long label off at its edge.
            col = layout.column(align=True)
            for k, part in enumerate(settings.last_report.split("; ")):
                col.label(text=part, icon="INFO" if k == 0 else "BLANK1")


class PCDANCE_UL_takes(bpy.types.UIList):
    """Takes: the action, and what it was made with."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        ad = data.animation_data
        playing = ad is not None and item.action is not None and ad.action == item.action
        row = layout.row(align=True)
        row.label(text=item.name, icon="PLAY" if playing else ("ERROR" if item.action is None else "ACTION"))
        style = "" if item.style in ("", "music") else f", {item.style}"
        grid = "" if item.beat_grid in ("", AS_TRACKED) else f", {BEAT_GRIDS[item.beat_grid][0].lower()}"
        row.label(text=f"seed {item.seed}, {item.preset}{style}{grid}")


class PCDANCE_PT_takes(_PCDancePanel, bpy.types.Panel):
    bl_label = "Takes"
    bl_parent_id = "PCDANCE_PT_main"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        if obj is None or obj.type != "ARMATURE":
            layout.label(text="Select an armature")
            return
        if not len(obj.pcdance_takes):
            layout.label(text="Each Generate makes a take here")
            return
        row = layout.row()
        row.template_list("PCDANCE_UL_takes", "", obj, "pcdance_takes", obj, "pcdance_take_index", rows=3)
        col = row.column(align=True)
        col.operator("pcdance.take_play", text="", icon="PLAY")
        col.operator("pcdance.take_delete", text="", icon="REMOVE")
        take = obj.pcdance_takes[min(obj.pcdance_take_index, len(obj.pcdance_takes) - 1)]
        layout.label(text=f"{take.song}, {take.made}")
        row = layout.row(align=True)
        row.operator("pcdance.take_keep", icon="CHECKMARK")
        row.operator("pcdance.take_next_seed", icon="FILE_REFRESH")
        col = layout.column(heading="Regenerate", align=True)
        settings = context.scene.pcdance
        col.prop(settings, "regenerate_use_preview")
        row = col.row(align=True)
        row.active = not (settings.regenerate_use_preview and context.scene.use_preview_range)
        row.prop(settings, "regenerate_start")
        row.prop(settings, "regenerate_end")
        col.operator("pcdance.regenerate_range", icon="FILE_REFRESH")


class PCDANCE_PT_crowd(_PCDancePanel, bpy.types.Panel):
    bl_label = "Crowd"
    bl_parent_id = "PCDANCE_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.pcdance
        row = layout.row(align=True)
        row.operator("pcdance.generate_crowd", icon="COMMUNITY")
        row.prop(settings, "crowd_anchors", text="")
        layout.label(text="Unison ranges (frames): every dancer dances the first dancer's dance")
        for k, item in enumerate(settings.unison_ranges):
            row = layout.row(align=True)
            row.prop(item, "enabled", text="")
            row.prop(item, "start")
            row.prop(item, "end")
            row.operator("pcdance.remove_unison_range", text="", icon="X").index = k
        layout.operator("pcdance.add_unison_range", icon="ADD")


class PCDANCE_PT_song(_PCDancePanel, bpy.types.Panel):
    bl_label = "Song"
    bl_parent_id = "PCDANCE_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.pcdance
        layout.prop(settings, "song", text="")
        if settings.song_strip:
            layout.label(text=f"From sound strip '{settings.song_strip}'", icon="SEQUENCE")
        layout.operator("pcdance.use_sound_strip", icon="SOUND")
        layout.prop(settings, "song_start_frame")
        if settings.song_analysing:
            row = layout.row()
            row.label(text="Analysing...", icon="SORTTIME")
            row.prop(settings, "song_progress", text="", slider=True, emboss=False)
        elif settings.song_error:
            layout.label(text=settings.song_error, icon="ERROR")
        elif settings.song_duration > 0:
            col = layout.column(align=True)
            col.label(text=f"Duration: {settings.song_duration:.1f} s")
            bars = f", {settings.song_beats_per_bar} a bar" if settings.song_beats_per_bar else ""
            col.label(text=f"Tempo: {settings.song_tempo:.0f} bpm, {settings.song_beats} beats{bars}")
            if settings.beat_grid != AS_TRACKED:
                tempo = settings.song_tempo * TEMPO_FACTOR.get(settings.beat_grid, 1.0)
                col.label(text=f"Danced on {BEAT_GRIDS[settings.beat_grid][0]}: {tempo:.0f} bpm")
            col.label(text=f"Beats by {tracker_label(settings.song_tracker)}")
            if settings.song_style:
                col.label(text=settings.song_style)
                col.label(text="(of the training data's 4 ballroom styles)")
        layout.prop(settings, "dance_style")
        row = layout.row(align=True)
        row.prop(settings, "beat_grid")
        row.operator("pcdance.mark_beats", text="", icon="MARKER_HLT")
        row = layout.row(align=True)
        row.operator("pcdance.analyse_song", icon="FILE_REFRESH")
        row.operator("pcdance.add_song_to_scene", icon="SEQUENCE")


class PCDANCE_PT_database(_PCDancePanel, bpy.types.Panel):
    bl_label = "Motion Database"
    bl_parent_id = "PCDANCE_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.pcdance
        layout.prop(settings, "database", text="")
        layout.prop(settings, "leave_out")
        layout.operator("pcdance.database_summary", icon="INFO")
        box = layout.box()
        box.label(text="Build a database")
        box.prop(settings, "database_out", text="")
        box.prop(settings, "database_mirror")
        box.operator("pcdance.build_database_from_actions", icon="ACTION")
        box.operator("pcdance.build_database_from_bvh", icon="FILE_FOLDER")


class PCDANCE_PT_dancer(_PCDancePanel, bpy.types.Panel):
    bl_label = "Dancer"
    bl_parent_id = "PCDANCE_PT_main"

    def draw(self, context):
        self.layout.operator("pcdance.create_dancer", icon="ADD")


class PCDANCE_UL_bone_map(bpy.types.UIList):
    """Bone map: canonical joint, and the armature's bone picked from its bones."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.label(text=item.name)
        row.prop_search(item, "bone", data.data, "bones", text="")


class PCDANCE_PT_bone_map(_PCDancePanel, bpy.types.Panel):
    bl_label = "Bone Map"
    bl_parent_id = "PCDANCE_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        if obj is None or obj.type != "ARMATURE":
            layout.label(text="Select an armature")
            return
        row = layout.row(align=True)
        row.operator("pcdance.detect_bone_map", icon="VIEWZOOM")
        row.operator("pcdance.check_bone_map", icon="CHECKMARK")
        layout.template_list("PCDANCE_UL_bone_map", "", obj, "pcdance_bone_map", obj, "pcdance_bone_map_index", rows=6)
        row = layout.row(align=True)
        row.operator("pcdance.import_bone_map", icon="IMPORT")
        row.operator("pcdance.export_bone_map", icon="EXPORT")


class PCDANCE_UL_anchors(bpy.types.UIList):
    """Anchors: frame, enabled, jump to it."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.prop(item, "frame", text="Frame", emboss=False)
        row.operator("pcdance.jump_to_anchor", text="", icon="TIME").index = index


class PCDANCE_PT_anchors(_PCDancePanel, bpy.types.Panel):
    bl_label = "Anchor Poses"
    bl_parent_id = "PCDANCE_PT_main"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        if obj is None or obj.type != "ARMATURE":
            layout.label(text="Select an armature")
            return
        layout.label(text="Pose the armature, then Add Anchor at the current frame")
        row = layout.row()
        row.template_list("PCDANCE_UL_anchors", "", obj, "pcdance_anchors", obj, "pcdance_anchor_index", rows=3)
        col = row.column(align=True)
        col.operator("pcdance.add_anchor", text="", icon="ADD")
        col.operator("pcdance.remove_anchor", text="", icon="REMOVE")
        col.operator("pcdance.update_anchor", text="", icon="FILE_REFRESH")


class PCDANCE_MT_presets(bpy.types.Menu):
    """The user's own presets of the Advanced settings (Blender's preset files, scripts/presets/pc_dance)."""

    bl_label = "My Presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"
    draw = bpy.types.Menu.draw_preset


class PCDANCE_PT_advanced(_PCDancePanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "PCDANCE_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.pcdance
        # First: the presets set everything below. The built-in weight presets, then the user's own.
        layout.prop(settings, "preset")
        row = layout.row(align=True)
        row.menu("PCDANCE_MT_presets", text=PCDANCE_MT_presets.bl_label)
        row.operator("pcdance.add_preset", text="", icon="ADD")
        row.operator("pcdance.add_preset", text="", icon="REMOVE").remove_active = True
        col = layout.column(heading="Variations", align=True)
        for name in ("seed", "variation", "alternative"):
            col.prop(settings, name)
        col = layout.column(heading="Material", align=True)
        for name in ("theta", "general_fraction", "delta", "blend_frames"):
            col.prop(settings, name)
        row = col.row()
        row.active = settings.beat_sync  # it shapes the warp only
        row.prop(settings, "speed_range")
        col = layout.column(heading="The Search Favours", align=True)
        for name in ADVANCED_WEIGHTS:
            col.prop(settings, name)


# Registered in the order the sub-panels show: the workflow's.
classes = (
    PCDANCE_PT_main,
    PCDANCE_PT_dancer,
    PCDANCE_PT_bone_map,
    PCDANCE_PT_song,
    PCDANCE_PT_anchors,
    PCDANCE_PT_generate,
    PCDANCE_PT_takes,
    PCDANCE_PT_crowd,
    PCDANCE_PT_database,
    PCDANCE_PT_advanced,
    PCDANCE_UL_anchors,
    PCDANCE_UL_bone_map,
    PCDANCE_UL_takes,
    PCDANCE_MT_presets,
)
