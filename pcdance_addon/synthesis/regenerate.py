# SPDX-License-Identifier: GPL-3.0-or-later
"""Regenerate a range: a new dance between two scene frames, the rest of a take key for key.

The new dance is searched for the whole song (so it lands on the song's beats and holds the anchors
as any dance does) and only its frames from ``start`` to ``end`` are used. Each edge crossfades over
``CROSSFADE_FRAMES`` outside the range with a quintic weight (zero slope and curvature at both ends,
as the cut smoothing's, ``rotation.quintic_fade``), so the splice is continuous in value, speed and
acceleration; frames further out keep the take's keys exactly.
"""

import numpy as np

from ..errors import SettingError
from ..motion.rotation import quintic_fade
from ..rig.rig_pose import sign_continuous
from ..timing import UNIT_SECONDS

# Frames on each side of the range that blend the take into the new dance (10 frames: 0.4 s at 24
# fps, about a beat at 150 bpm). The crowd's unison edges blend over 0.5 s (unison.BLEND_SECONDS).
CROSSFADE_FRAMES = 10


def check_range(start: int, end: int, first: int, last: int, fps: float) -> None:
    """Raise SettingError unless frames ``start`` to ``end`` lie in the dance (frames ``first`` to
    ``last``) and span at least one 2-s unit at ``fps``."""
    if start > end:
        raise SettingError("regenerate range", f"frames {start} to {end}: the range ends before it starts")
    if start < first or end > last:
        raise SettingError(
            "regenerate range", f"frames {start} to {end} are outside the dance (frames {first} to {last})"
        )
    shortest = int(np.ceil(UNIT_SECONDS * fps))
    if end - start + 1 < shortest:
        raise SettingError(
            "regenerate range",
            f"frames {start} to {end} are {end - start + 1} frames, shorter than one {UNIT_SECONDS:.0f}-s unit "
            f"({shortest} frames at {fps:g} fps)",
        )


def range_weights(frames, start: int, end: int, width: int = CROSSFADE_FRAMES) -> np.ndarray:
    """The new dance's weight at each of ``frames``: 1 from ``start`` to ``end``, fading to 0 over
    ``width`` frames outside them (0 beyond)."""
    frames = np.asarray(frames, dtype=np.float64)
    distance = np.maximum(start - frames, 0.0) + np.maximum(frames - end, 0.0)
    if width <= 0:
        return (distance == 0).astype(np.float64)
    h0, _ = quintic_fade(distance, width)
    return np.where(distance >= width, 0.0, h0)


def blend_channels(old: np.ndarray, new: np.ndarray, weights: np.ndarray, quaternion: bool = False) -> np.ndarray:
    """``old`` and ``new`` values [frames, channels] mixed by ``weights`` [frames] (the new dance's).
    Quaternions [frames, 4] are mixed spherically on the same hemisphere, so a sign flip between the
    two never sends a bone the long way round."""
    old, new = np.asarray(old, dtype=np.float64), np.asarray(new, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)[:, None]
    if quaternion:
        # Spherical, not normalised linear: the turn then goes at the weight's own pace, however far
        # apart the two poses are (a normalised mix of two headings half a turn apart spins in a frame).
        old = sign_continuous(old / np.maximum(np.linalg.norm(old, axis=1, keepdims=True), 1e-12))
        new = sign_continuous(new / np.maximum(np.linalg.norm(new, axis=1, keepdims=True), 1e-12))
        # One side of the sphere per fade, chosen where the fade is half way: choosing it frame by
        # frame would jump where the two poses are half a turn apart (a spin against a still pose).
        new = new * _fade_signs(old, new, np.asarray(weights, dtype=np.float64))[:, None]
        dot = (old * new).sum(axis=1, keepdims=True)
        angle = np.arccos(np.clip(dot, -1.0, 1.0))
        sin = np.sin(angle)
        near = sin < 1e-6
        a = np.where(near, 1.0 - w, np.sin((1.0 - w) * angle) / np.where(near, 1.0, sin))
        b = np.where(near, w, np.sin(w * angle) / np.where(near, 1.0, sin))
        mixed = a * old + b * new
        return mixed / np.maximum(np.linalg.norm(mixed, axis=1, keepdims=True), 1e-12)
    return (1.0 - w) * old + w * new


def _fade_signs(old: np.ndarray, new: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Per frame, +1 or -1: the sign that puts ``new`` on ``old``'s side of the sphere, one for each
    stretch of frames between whole weights (0 or 1), taken at its frame nearest weight 0.5."""
    signs = np.ones(len(weights))
    partial = (weights > 0) & (weights < 1)
    k = 0
    while k < len(weights):
        if not partial[k]:
            signs[k] = 1.0 if (old[k] * new[k]).sum() >= 0 else -1.0
            k += 1
            continue
        stop = k
        while stop < len(weights) and partial[stop]:
            stop += 1
        middle = k + int(np.argmin(np.abs(weights[k:stop] - 0.5)))
        signs[k:stop] = 1.0 if (old[middle] * new[middle]).sum() >= 0 else -1.0
        k = stop
    return signs
