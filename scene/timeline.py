# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene's clock: its frame rate, the frame a song of some length ends on, and whether Generate
may set the scene's frame range and sync mode."""

from ..pcdance_addon.timing import SONG_START_FRAME


def scene_fps(scene) -> float:
    """Frames per second of ``scene`` (its rate over its base, as Blender plays it)."""
    return scene.render.fps / scene.render.fps_base


def song_start(scene) -> int:
    """The scene frame the song, and so the dance, starts at (the Song panel's Song Start)."""
    return int(scene.pcdance.song_start_frame)


def song_end_frame(fps: float, duration: float, start: int = SONG_START_FRAME) -> int:
    """The last scene frame at ``fps`` that ``duration`` seconds from the song's start (``start``) reach."""
    return start + max(int(round(duration * fps)) - 1, 0)


# Where a scene keeps the frame range PC-Dance last set on it: a range still equal to it, or to a new
# scene's, is PC-Dance's to change; any other the user set.
RANGE_PROPERTY = "pcdance_frame_range"
NEW_SCENE_RANGE = (1, 250)


def fit_timing(scene, mode: str, end_frame: int, start: int = SONG_START_FRAME) -> bool:
    """Set the scene's frame range to the dance (``start`` to ``end_frame``) and its sync
    mode to audio sync, as Scene Timing (``mode``) says: ALWAYS, NEVER, or AUTO, where a range the user
    set (neither a new scene's 1 to 250 nor the one PC-Dance set last) is kept. Returns whether it was
    set."""
    current = (scene.frame_start, scene.frame_end)
    ours = tuple(scene.get(RANGE_PROPERTY, ())) or None
    if mode == "NEVER" or (mode == "AUTO" and current not in (NEW_SCENE_RANGE, ours)):
        return False
    scene.frame_start, scene.frame_end = start, end_frame
    scene[RANGE_PROPERTY] = (start, end_frame)
    scene.sync_mode = "AUDIO_SYNC"
    return True
