# SPDX-License-Identifier: GPL-3.0-or-later
"""The clock every stage shares: the paper's 2-s units, the dance's 30 fps, where the song starts.

Music and dance are cut into units of ``UNIT_SECONDS`` (paper section 3.1); a dance unit is
``UNIT_FRAMES`` frames at ``TARGET_FPS``. In Blender the song, and so the dance, starts at scene
frame ``SONG_START_FRAME`` unless the scene's Song Start says otherwise (``start``).
"""

UNIT_SECONDS = 2.0
TARGET_FPS = 30.0
UNIT_FRAMES = int(round(UNIT_SECONDS * TARGET_FPS))  # 60
FRAME_SECONDS = 1.0 / TARGET_FPS
SONG_START_FRAME = 1


def song_seconds(scene_frame: float, fps: float, start: int = SONG_START_FRAME) -> float:
    """Song time (s) at a scene frame of a scene at ``fps`` whose song starts at frame ``start``."""
    return (scene_frame - start) / fps


def song_frame(seconds: float, fps: float, start: int = SONG_START_FRAME) -> int:
    """The scene frame nearest to song time ``seconds`` in a scene at ``fps`` whose song starts at
    frame ``start`` (inverse of :func:`song_seconds`)."""
    return start + int(round(seconds * fps))


def dance_frame(seconds: float, n_frames: int | None = None) -> int:
    """The 30-fps dance frame nearest to ``seconds`` (clamped to ``n_frames`` when given)."""
    frame = int(round(seconds * TARGET_FPS))
    return min(frame, n_frames - 1) if n_frames is not None else frame
