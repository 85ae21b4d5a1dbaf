# SPDX-License-Identifier: GPL-3.0-or-later
"""The bone map of the active armature: detect it from bone names, save it as a preset, load one."""

import json
from pathlib import Path

import bpy
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..scene.rig_binding import RigError, binding_for, detect_and_store, load_map_file, store_map, stored_map
from .active_armature import ArmatureOperator, active_armature


class PCDANCE_OT_detect_bone_map(ArmatureOperator):
    """Fill the bone map from the armature's bone names (Mixamo, CMU, MMD, Rigify, SMPL and others)"""

    bl_idname = "pcdance.detect_bone_map"
    bl_label = "Detect Bone Map"

    def execute(self, context):
        obj = active_armature(context)
        try:
            family = detect_and_store(obj)
            binding = binding_for(obj)
        except RigError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        unmapped = [item.name for item in obj.pcdance_bone_map if not item.bone]
        extra = f"; no bone for {', '.join(unmapped)}" if unmapped else ""
        self.report({"INFO"}, f"'{obj.name}': {family} rig, {len(binding.mapping)} joints mapped{extra}")
        return {"FINISHED"}


class PCDANCE_OT_check_bone_map(ArmatureOperator):
    """Check the bone map as edited: every bone exists, none is used twice, the chains hang right"""

    bl_idname = "pcdance.check_bone_map"
    bl_label = "Check Bone Map"
    bl_options = {"REGISTER"}

    def execute(self, context):
        obj = active_armature(context)
        try:
            binding = binding_for(obj, stored_map(obj))
        except RigError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Bone map fine: {len(binding.mapping)} joints, leg scale {binding.scale:.2f}")
        return {"FINISHED"}


class PCDANCE_OT_export_bone_map(ArmatureOperator, ExportHelper):
    """Save the bone map as a preset file (JSON: canonical joint -> bone name)"""

    bl_idname = "pcdance.export_bone_map"
    bl_label = "Export Bone Map"
    bl_options = {"REGISTER"}
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        from ..pcdance_addon.errors import OutputFileError
        from ..pcdance_addon.files import atomic_write

        obj = active_armature(context)
        mapping = stored_map(obj)
        if not mapping:
            self.report({"ERROR"}, f"'{obj.name}' has no bone map yet: Detect Bone Map first")
            return {"CANCELLED"}
        try:
            with atomic_write(Path(self.filepath), "w") as handle:
                json.dump(mapping, handle, indent=1, ensure_ascii=False)
        except OutputFileError as exc:
            self.report({"ERROR"}, f"Export Bone Map: {exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Bone map saved to {self.filepath}")
        return {"FINISHED"}


class PCDANCE_OT_import_bone_map(ArmatureOperator, ImportHelper):
    """Load a bone map preset file onto the armature (checked against its bones first)"""

    bl_idname = "pcdance.import_bone_map"
    bl_label = "Import Bone Map"
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        from ..pcdance_addon.errors import PCDanceError

        obj = active_armature(context)
        try:
            mapping = load_map_file(self.filepath, obj)
        except (PCDanceError, RigError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        store_map(obj, mapping)
        self.report({"INFO"}, f"Bone map of {len(mapping)} joints loaded onto '{obj.name}'")
        return {"FINISHED"}


classes = (
    PCDANCE_OT_detect_bone_map,
    PCDANCE_OT_check_bone_map,
    PCDANCE_OT_export_bone_map,
    PCDANCE_OT_import_bone_map,
)
