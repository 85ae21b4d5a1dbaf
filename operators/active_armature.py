# SPDX-License-Identifier: GPL-3.0-or-later
"""The active armature, and a base for the operators that work on it."""

import bpy


def active_armature(context):
    """The active object when it is an armature, else None."""
    obj = context.active_object
    return obj if obj is not None and obj.type == "ARMATURE" else None


class ArmatureOperator(bpy.types.Operator):
    """Base of the operators on the active armature: greyed out without one, one undo step each."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return active_armature(context) is not None
