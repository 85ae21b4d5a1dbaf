# SPDX-License-Identifier: GPL-3.0-or-later
"""Splice a new dance into a copy of a take's action between two frames (Regenerate Range).

Blender's own evaluation of both actions gives the values in the window (the take's keys may be
thinned by Key Reduction); the window gets a key on every frame, mixed by the core's crossfade
weights (``synthesis/regenerate.py``), and every key outside it is the take's own, untouched.
"""

import numpy as np

from ..pcdance_addon.synthesis.regenerate import blend_channels, range_weights
from .action_writer import action_fcurves


def splice_range(obj, take_action, new_action, start: int, end: int, width: int, first: int, last: int, name: str):
    """A copy of ``take_action`` named ``name`` whose frames ``start - width`` to ``end + width`` (within
    the dance, ``first`` to ``last``) are crossfaded into ``new_action``'s; returns it.

    The new dance travels and turns its own way: the armature's top bones (those without a parent,
    which carry the travel) are first turned about the vertical and moved over the floor so that the
    new dance faces and stands where the take does at ``start`` and at ``end`` (``align_top_bone``);
    otherwise the crossfade would spin and slide the dancer from one heading and place to the other
    within a few frames."""
    spliced = take_action.copy()
    spliced.name = name
    spliced.use_fake_user = False
    frames = np.arange(max(first, start - width), min(last, end + width) + 1, dtype=np.float64)
    weights = range_weights(frames, start, end, width)
    target = action_fcurves(spliced)
    groups = {}
    for fc in action_fcurves(new_action):
        groups.setdefault(fc.data_path, []).append(fc)
    channels = {}  # data path -> (the take's curves, the take's values, the new dance's values)
    for path, curves in groups.items():
        curves = sorted(curves, key=lambda c: c.array_index)
        old = [target.find(path, index=c.array_index) for c in curves]
        if any(o is None for o in old):
            continue  # a channel only the new dance has (a rig changed since the take): left out
        before = np.array([[o.evaluate(f) for o in old] for f in frames])
        after = np.array([[c.evaluate(f) for c in curves] for f in frames])
        channels[path] = (old, before, after)
    at = (int(np.searchsorted(frames, start)), int(np.searchsorted(frames, end)))
    for bone in obj.data.bones:
        rot, loc = f'pose.bones["{bone.name}"].rotation_quaternion', f'pose.bones["{bone.name}"].location'
        if bone.parent is None and rot in channels and loc in channels:
            q, x = align_top_bone(bone, channels[rot][1], channels[rot][2], channels[loc][1], channels[loc][2], at)
            channels[rot], channels[loc] = (*channels[rot][:2], q), (*channels[loc][:2], x)
    for path, (old, before, after) in channels.items():
        quaternion = path.endswith("rotation_quaternion") and before.shape[1] == 4
        mixed = blend_channels(before, after, weights, quaternion)
        for k, fc in enumerate(old):
            _replace_keys(fc, frames, mixed[:, k])
    return spliced


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion products (w, x, y, z) of [..., 4] arrays."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def _wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def align_top_bone(bone, old_q, new_q, old_loc, new_loc, at: tuple[int, int]):
    """A top bone's new rotations [F, 4] and locations [F, 3] turned about the armature's vertical and
    moved over its floor so that, at the frames ``at`` (the range's first and last), the new dance
    faces and stands where the take does. The turn and the shift at the first frame hold before the
    range, those at the last after it, and both change linearly between."""
    rest = np.array(bone.matrix_local.to_3x3())
    r = np.array(bone.matrix_local.to_3x3().to_quaternion())
    r_inv = r * np.array([1.0, -1.0, -1.0, -1.0])
    head = np.array(bone.head_local)
    s, e = at
    n = len(new_q)

    def yaw(q):  # the world rotation's twist about +Z
        world = _qmul(r, q)
        return 2 * np.arctan2(world[..., 3], world[..., 0])

    gap_s = _wrap(yaw(old_q[s]) - yaw(new_q[s]))
    gap_e = gap_s + _wrap(_wrap(yaw(old_q[e]) - yaw(new_q[e])) - gap_s)
    t = np.clip((np.arange(n) - s) / max(e - s, 1), 0.0, 1.0)
    psi = (1 - t) * gap_s + t * gap_e
    turn = np.stack([np.cos(psi / 2), np.zeros(n), np.zeros(n), np.sin(psi / 2)], axis=1)
    # The basis turned in the world: rest^-1 * turn * rest * basis.
    q = _qmul(_qmul(_qmul(np.broadcast_to(r_inv, (n, 4)), turn), np.broadcast_to(r, (n, 4))), new_q)
    world = head + new_loc @ rest.T
    pivot = world[s]
    c, si = np.cos(psi), np.sin(psi)
    d = world - pivot
    turned = pivot + np.stack([c * d[:, 0] - si * d[:, 1], si * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)
    old_world = head + old_loc @ rest.T
    shift_s, shift_e = old_world[s] - turned[s], old_world[e] - turned[e]
    shift_s[2] = shift_e[2] = 0.0  # over the floor only: the height is the new dance's own
    turned = turned + (1 - t)[:, None] * shift_s + t[:, None] * shift_e
    return q, (turned - head) @ rest


def _replace_keys(fc, frames: np.ndarray, values: np.ndarray) -> None:
    """Keys on ``frames`` with ``values`` (LINEAR), replacing the curve's keys inside their span."""
    lo, hi = frames[0] - 0.5, frames[-1] + 0.5
    points = fc.keyframe_points
    for point in reversed(list(points)):
        if lo <= point.co[0] <= hi:
            points.remove(point, fast=True)
    for frame, value in zip(frames, values, strict=True):
        point = points.insert(float(frame), float(value), options={"FAST"})
        point.interpolation = "LINEAR"
    fc.update()
