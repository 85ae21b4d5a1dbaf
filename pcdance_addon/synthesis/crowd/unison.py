# SPDX-License-Identifier: GPL-3.0-or-later
"""Unison sections of a crowd: over a stretch of the song every dancer dances the first dancer's dance.

Choreographers mix solos and unison; here a crowd's dancers each dance their own dance except inside
the unison ranges, where they dance the leader's (the crowd's first dancer), each from where it
stands: the leader's moves and facing, moved over the floor to the dancer's own place. Around each
range the dancer blends into the leader's pose (``BLEND_SECONDS`` before the range) and back out of
it (``BLEND_SECONDS`` after), and after the range its own dance goes on from where and how the
unison left it (turned and moved as a whole, so nothing jumps). The blends are the cut smoothing's:
the difference between the two poses at the range's edge, faded over the dancer's own motion. A
crossfade between the two moving dances would spin a dancer whose turns run against the leader's
(a pirouette against a step), and flip where their difference passes half a turn. Since the leader's dance is on the
beat, so is everyone's inside a range.
"""

import numpy as np
from scipy.spatial.transform import Rotation

from ...errors import SettingError
from ...motion.canonical import CanonicalMotion
from ...motion.rotation import blend_offsets, raised_cosine, yaw_matrix, yaw_of

# About a beat at 120 bpm: long enough for a dancer to turn into the leader's facing without a
# snap, short enough that the dance leaves the range on the leader's next step.
BLEND_SECONDS = 0.5


def unison_ranges(ranges, song_seconds: float) -> tuple[list[tuple[float, float]], list[str]]:
    """The unison ranges (song s) sorted and merged where they overlap or touch, and warnings.

    Raises SettingError naming the range when one cannot be danced: an end at or before its start, a
    start before the song or past its end. An end past the song's end is cut to it, with a warning.
    """
    out, warnings = [], []
    for start, end in ranges:
        start, end = float(start), float(end)
        label = f"{start:g} to {end:g} s"
        if not (np.isfinite(start) and np.isfinite(end)):
            raise SettingError("unison", f"{label}: the range's start and end must be numbers")
        if end <= start:
            raise SettingError("unison", f"{label}: the range ends before it starts")
        if start < 0:
            raise SettingError("unison", f"{label}: the range starts before the song")
        if start >= song_seconds:
            raise SettingError("unison", f"{label}: the range starts after the song ends ({song_seconds:.1f} s)")
        if end > song_seconds:
            warnings.append(f"unison {label} ends after the song: cut to {song_seconds:.1f} s")
            end = song_seconds
        out.append((start, end))
    merged = []
    for start, end in sorted(out):
        if merged and start <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], end))
        else:
            merged.append((start, end))
    return merged, warnings


def unison_mask(ranges, n_frames: int, fps: float, blends: bool = False) -> np.ndarray:
    """[n_frames] True on the frames inside the unison ranges (song s), and with ``blends`` also on
    the crossfades into and out of them (``BLEND_SECONDS`` each side), where a dancer is partly the
    leader: what is left are the frames each dancer dances all its own."""
    t = np.arange(n_frames) / fps
    margin = BLEND_SECONDS if blends else 0.0
    mask = np.zeros(n_frames, dtype=bool)
    for start, end in ranges:
        mask |= (t >= start - margin) & (t < end + margin)
    return mask


def dance_in_unison(dancer: CanonicalMotion, leader: CanonicalMotion, ranges) -> CanonicalMotion:
    """``dancer``'s motion with the leader's inside ``ranges`` (song s, as :func:`unison_ranges` gives
    them), crossfaded in and out, its own dance after each range carried on from the range's end.
    Both motions are on the song's clock at the same frame rate; the shorter length is kept."""
    if abs(dancer.fps - leader.fps) > 1e-9:
        raise ValueError("the dancer and the leader must have the same frame rate")
    n = min(dancer.n_frames, leader.n_frames)
    local = dancer.local_rot[:n].copy()
    root = dancer.root_pos[:n].copy()
    blend = max(int(round(BLEND_SECONDS * dancer.fps)), 1)
    for start, end in ranges:
        f0 = min(int(np.ceil(start * dancer.fps - 1e-9)), n)
        f1 = min(int(np.ceil(end * dancer.fps - 1e-9)), n)
        if f1 <= f0:
            continue
        e0 = max(f0 - blend, 0)
        # The leader's dance from the dancer's own place: moved over the floor so that the two stand
        # at the same spot where the crossfade in begins.
        unison_root = leader.root_pos[:n].copy()
        unison_root[:, [0, 2]] += root[e0, [0, 2]] - leader.root_pos[e0, [0, 2]]
        if f1 < n:
            _carry_on(local, root, f1, leader.local_rot[f1, 0], unison_root[f1])
        ramp_in = np.arange(e0, f0)
        _blend_towards(local, root, ramp_in, f0 - ramp_in, f0, leader.local_rot[f0], unison_root[f0], blend)
        ramp_out = np.arange(f1, min(f1 + blend, n))
        if len(ramp_out):
            last = f1 - 1  # the range's last frame, which the dancer leaves from
            _blend_towards(local, root, ramp_out, ramp_out - last, f1, leader.local_rot[f1], unison_root[f1], blend)
        local[f0:f1] = leader.local_rot[f0:f1]
        root[f0:f1] = unison_root[f0:f1]
    source = dict(dancer.source)
    source["unison"] = [list(r) for r in ranges]
    return CanonicalMotion(local, root, dancer.fps, source)


def _carry_on(local: np.ndarray, root: np.ndarray, frame: int, to_rot: np.ndarray, to_root: np.ndarray) -> None:
    """Turn and move the dance from ``frame`` on, as a whole about the vertical, so that at ``frame``
    its root faces as ``to_rot`` does and stands over ``to_root`` (in place)."""
    turn = yaw_matrix(yaw_of(to_rot) - yaw_of(local[frame, 0]))
    local[frame:, 0] = turn @ local[frame:, 0]
    floor = [0, 2]
    offset = root[frame:][:, floor] - root[frame, floor]
    root[frame:, 0] = to_root[0] + turn[0, 0] * offset[:, 0] + turn[0, 2] * offset[:, 1]
    root[frame:, 2] = to_root[2] + turn[2, 0] * offset[:, 0] + turn[2, 2] * offset[:, 1]


def _blend_towards(local, root, frames, distances, at: int, to_local, to_root, width: int) -> None:
    """Turn ``local[frames]`` and move ``root[frames]`` by a share of how far frame ``at`` is from
    ``to_local`` [J, 3, 3] and ``to_root`` [3]: all of it at distance 0, nothing from ``width`` on
    (the cut smoothing's raised cosine), in place."""
    if len(frames) == 0:
        return
    offsets = Rotation.from_matrix(np.swapaxes(local[at], -1, -2) @ to_local).as_rotvec()
    blend_offsets(local, frames, distances, offsets, width)
    root[frames] += raised_cosine(distances, width)[:, None] * (to_root - root[at])
