# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators on motion databases."""

import bpy


def _core():
    # The core is imported on use so that registering the add-on stays cheap.
    from .. import pcdance_addon
    from ..pcdance_addon import database, errors

    return pcdance_addon, database, errors


class PCDANCE_OT_database_summary(bpy.types.Operator):
    """Read the motion database and report its units, minutes and sources"""

    bl_idname = "pcdance.database_summary"
    bl_label = "Database Summary"
    bl_options = {"REGISTER"}

    filepath: bpy.props.StringProperty(
        name="Database",
        description="Motion database file (.npz); empty for the one that ships with the add-on",
        subtype="FILE_PATH",
        default="",
    )

    def execute(self, context):
        core, database, errors = _core()
        path = bpy.path.abspath(self.filepath) if self.filepath else str(core.DEFAULT_DATABASE)
        try:
            summary = database.load_database(path).summary()
        except errors.PCDanceError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        styles = sorted({s["style"] for s in summary["sources"]})
        self.report(
            {"INFO"},
            f"{summary['units']} units, {summary['minutes']:.1f} min from {len(summary['sources'])} clips "
            f"({', '.join(styles)})",
        )
        return {"FINISHED"}


classes = (PCDANCE_OT_database_summary,)
