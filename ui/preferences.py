# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's preferences (Edit > Preferences > Add-ons > PC-Dance): the beat tracker."""

import importlib.util

import bpy

from ..pcdance_addon.music.trackers import DEFAULT_TRACKER, TRACKERS
from ..scene.tracker_choice import PACKAGE

# Each tracker of the core's list (music/trackers.py) in the preferences' words: a tracker added
# there without words here fails at registration.
TRACKER_WORDS = {
    "beatnet": (
        "BeatNet (CC BY 4.0)",
        "BeatNet's network (Heydari et al. 2021), weights CC BY 4.0: commercial use with attribution. "
        "The same on every platform",
    ),
    "madmom": (
        "madmom (non-commercial models)",
        "madmom's networks: their trained models are CC BY-NC-SA 4.0, so not for paid work. Needs the separate "
        "PC-Dance madmom Tracker extension (Linux)",
    ),
    "librosa": ("librosa (no network)", "librosa's dynamic-programming tracker on the onset curve (ISC licence)"),
}
TRACKER_ITEMS = [(name, *TRACKER_WORDS[name]) for name in TRACKERS]


class PCDancePreferences(bpy.types.AddonPreferences):
    bl_idname = PACKAGE

    beat_tracker: bpy.props.EnumProperty(
        name="Beat Tracker",
        description="What finds the song's beats, which the dance is timed to",
        items=TRACKER_ITEMS,
        default=DEFAULT_TRACKER,
    )

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "beat_tracker")
        if self.beat_tracker == "madmom":
            layout.label(text="madmom's trained models are non-commercial (CC BY-NC-SA 4.0)", icon="ERROR")
            if importlib.util.find_spec("madmom") is None:
                layout.label(text="Not installed: install pc_dance_madmom-<version>-linux_x64.zip", icon="BLANK1")
                layout.label(text="(Get Extensions > Install from Disk), or choose BeatNet", icon="BLANK1")


def tracker_label(tracker: str) -> str:
    """The short name and licence of the tracker an analysis names (its first word is the tracker's)."""
    key = tracker.split(" ")[0].lower() if tracker else ""
    return next((name for item, name, _ in TRACKER_ITEMS if item == key), tracker)


classes = (PCDancePreferences,)
