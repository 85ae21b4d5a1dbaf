# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading written keys back on every Blender version the tier runs (slotted actions or legacy)."""

import importlib

# The installed extension's module (repository user_default). Kept here, not in conftest: importing
# conftest again as a module would run its set-up twice and point Blender at another folder.
ADDON_MODULE = "bl_ext.user_default.pc_dance"


def fcurves(action):
    """The action's F-curves, through the add-on's own reader (channelbag on 4.4+, action.fcurves before)."""
    return importlib.import_module(f"{ADDON_MODULE}.scene.action_writer").action_fcurves(action)
