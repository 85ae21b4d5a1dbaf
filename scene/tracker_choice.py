# SPDX-License-Identifier: GPL-3.0-or-later
"""Which beat tracker this process uses: batch mode's ``--beat-tracker`` for the session, else the one
chosen in the add-on's preferences (``ui/preferences.py`` draws them), else the default."""

import bpy

# The core's list, which imports neither numpy nor numba, so the preferences can draw it at registration.
from ..pcdance_addon.music.trackers import DEFAULT_TRACKER

PACKAGE = __package__.rpartition(".")[0]  # the extension's own package, e.g. bl_ext.user_default.pc_dance


_session = {"tracker": None}  # batch.py --beat-tracker: this process only, the user's preferences untouched


def use_tracker_for_session(name: str | None) -> None:
    """Use tracker ``name`` in this process whatever the preferences say (None: the preferences again)."""
    _session["tracker"] = name


def beat_tracker(context=None) -> str:
    """The tracker for this process (batch's --beat-tracker), else the one chosen in the preferences;
    the default when the add-on runs as a plain package, which has no preferences."""
    if _session["tracker"]:
        return _session["tracker"]
    addon = (context or bpy.context).preferences.addons.get(PACKAGE)
    if addon is None or addon.preferences is None:
        return DEFAULT_TRACKER
    return addon.preferences.beat_tracker
