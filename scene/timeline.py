# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene's clock: its frame rate, and the frame a song of some length ends on."""

from ..pcdance_addon.timing import SONG_START_FRAME


def scene_fps(scene) -> float:
    """Frames per second of ``scene`` (its rate over its base, as Blender plays it)."""
    return scene.render.fps / scene.render.fps_base


def song_end_frame(fps: float, duration: float) -> int:
    """The last scene frame at ``fps`` that ``duration`` seconds from the song's start reach."""
    return SONG_START_FRAME + max(int(round(duration * fps)) - 1, 0)
