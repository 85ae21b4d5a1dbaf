# SPDX-License-Identifier: GPL-3.0-or-later
"""Rotation helpers on numpy arrays: 6D representation, two-vector alignment, resampling.

Rotation matrices act on column vectors (v_world = R @ v_local). Quaternions are scipy's
(x, y, z, w) order.
"""

import numpy as np
from scipy.spatial.transform import Rotation


def matrix_to_6d(rot: np.ndarray) -> np.ndarray:
    """The 6D representation of Zhou et al. (CVPR 2019): the first two columns, [..., 6].

    Element order is (R00, R10, R20, R01, R11, R21): column 0 then column 1.
    """
    rot = np.asarray(rot)
    return np.concatenate([rot[..., :, 0], rot[..., :, 1]], axis=-1)


def sixd_to_matrix(sixd: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] from 6D vectors, by Gram-Schmidt as in Zhou et al."""
    sixd = np.asarray(sixd, dtype=np.float64)
    a, b = sixd[..., 0:3], sixd[..., 3:6]
    c0 = _normalize(a)
    c1 = _normalize(b - np.sum(c0 * b, axis=-1, keepdims=True) * c0)
    c2 = np.cross(c0, c1)
    return np.stack([c0, c1, c2], axis=-1)


def _normalize(v: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), eps)


def triad(primary_rest, secondary_rest, primary_obs, secondary_obs) -> np.ndarray:
    """Rotations [..., 3, 3] that map ``primary_rest`` exactly onto the direction of ``primary_obs``
    and turn ``secondary_rest`` as close as possible to ``secondary_obs`` (the TRIAD method).

    Vectorised over leading dimensions; the secondary vectors only fix the twist about the primary.
    """

    def frame(p, s):
        e1 = _normalize(np.asarray(p, dtype=np.float64))
        s = np.asarray(s, dtype=np.float64)
        e2 = _normalize(s - np.sum(s * e1, axis=-1, keepdims=True) * e1)
        e3 = np.cross(e1, e2)
        return np.stack([e1, e2, e3], axis=-1)

    f_rest = frame(primary_rest, secondary_rest)
    f_obs = frame(primary_obs, secondary_obs)
    return f_obs @ np.swapaxes(f_rest, -1, -2)


def swing_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotations [..., 3, 3] turning the directions of ``a`` onto those of ``b``."""
    a = _normalize(np.asarray(a, dtype=np.float64))
    b = _normalize(np.asarray(b, dtype=np.float64))
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1)
    cos = np.sum(a * b, axis=-1)
    angle = np.arctan2(sin, cos)
    # Antiparallel vectors: any axis perpendicular to a will do.
    fallback = np.cross(a, np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    axis = np.where(sin[..., None] > 1e-9, axis, fallback)
    rotvec = _normalize(axis) * angle[..., None]
    shape = rotvec.shape[:-1]
    return Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix().reshape(*shape, 3, 3)


def raised_cosine(distance, width: float) -> np.ndarray:
    """1 at distance 0, falling smoothly to 0 at ``width`` and beyond: the weight of every blend."""
    distance = np.minimum(np.abs(np.asarray(distance, dtype=np.float64)), width)
    return 0.5 * (1.0 + np.cos(np.pi * distance / width))


def quintic_fade(distance, width: float) -> tuple[np.ndarray, np.ndarray]:
    """The two quintic Hermite weights (h0, h1) of a fade from distance 0 to ``width``.

    ``h0 * p + width * h1 * v`` is an offset that is ``p`` with slope ``v`` (per frame) at distance
    0 and reaches 0 at ``width`` with zero slope and zero curvature, so what it is added to keeps
    its own velocity and acceleration there: cut smoothing spreads a jump in pose and in velocity
    this way.
    """
    s = np.minimum(np.abs(np.asarray(distance, dtype=np.float64)) / width, 1.0)
    h0 = 1.0 - 10.0 * s**3 + 15.0 * s**4 - 6.0 * s**5
    h1 = s - 6.0 * s**3 + 8.0 * s**4 - 3.0 * s**5
    return h0, h1


def blend_offsets(local: np.ndarray, frames, distances, offsets: np.ndarray, width: float) -> None:
    """Turn ``local[frames]`` [F, J, 3, 3] by a share of ``offsets`` [J, 3] (rotation vectors), in place.

    Frame ``frames[k]`` takes ``raised_cosine(distances[k], width)`` of each joint's offset, applied on
    the right (in the joint's own frame), so the full offset lands at distance 0 and nothing beyond
    ``width``. Cut smoothing and anchor poses both spread a correction this way.
    """
    frames = np.asarray(frames, dtype=int)
    if frames.size == 0:
        return
    weights = raised_cosine(distances, width)
    rotvecs = weights[:, None, None] * np.asarray(offsets)[None]
    turn = Rotation.from_rotvec(rotvecs.reshape(-1, 3)).as_matrix().reshape(len(frames), -1, 3, 3)
    local[frames] = local[frames] @ turn


RESAMPLE_PIECE = 4096  # output frames resampled at a time (2 min 16 s at 30 fps)


def resample_rotations(rot: np.ndarray, src_fps: float, dst_fps: float) -> np.ndarray:
    """Resample local rotation matrices [T, J, 3, 3] from ``src_fps`` to ``dst_fps`` by slerp.

    The output covers the same time span: frames at k / dst_fps for k = 0 .. floor(duration * dst_fps).
    """
    return resample_rotations_at(rot, src_fps, resample_times(rot.shape[0], src_fps, dst_fps))


def resample_rotations_at(rot: np.ndarray, src_fps: float, times: np.ndarray) -> np.ndarray:
    """Local rotation matrices [T, J, 3, 3] at ``src_fps`` sampled by slerp at ``times`` (s, within the clip).

    Slerp between frames i and i + 1 at fraction u is R_i exp(u log(R_i^T R_(i+1))), as scipy's Slerp
    computes it, here for every joint and time in one call rather than one Slerp per joint."""
    n_src = rot.shape[0]
    times = np.asarray(times, dtype=np.float64)
    if n_src < 2:
        raise ValueError("slerp needs at least two frames")
    if len(times) and (times.min() < 0.0 or times.max() > (n_src - 1) / src_fps):
        raise ValueError(f"resampling times must lie within the clip's {(n_src - 1) / src_fps:.3f} s")
    position = times * src_fps
    first = np.clip(np.floor(position).astype(int), 0, n_src - 2)
    fraction = position - first
    out = np.empty((len(times), *rot.shape[1:]), dtype=np.float64)
    # In pieces of the output: each time is slerped on its own, and the temporaries of a whole
    # 1-hour dance (six arrays the size of the output) were 1.2 GB of its peak memory.
    for lo in range(0, len(times), RESAMPLE_PIECE):
        hi = min(lo + RESAMPLE_PIECE, len(times))
        a, b = rot[first[lo:hi]], rot[first[lo:hi] + 1]  # [T, J, 3, 3]
        step = Rotation.from_matrix(np.swapaxes(a, -1, -2) @ b).as_rotvec()  # [T, J, 3]
        out[lo:hi] = a @ Rotation.from_rotvec(fraction[lo:hi, None, None] * step).as_matrix()
    return out


def resample_times(n_src: int, src_fps: float, dst_fps: float) -> np.ndarray:
    """Sample times (s) of the resampled frames for a clip of ``n_src`` frames at ``src_fps``."""
    duration = (n_src - 1) / src_fps
    n_dst = int(np.floor(duration * dst_fps + 1e-6)) + 1
    return np.arange(n_dst) / dst_fps


def resample_linear(values: np.ndarray, src_fps: float, dst_fps: float) -> np.ndarray:
    """Resample [T, ...] values linearly in time (root positions)."""
    return resample_linear_at(values, src_fps, resample_times(values.shape[0], src_fps, dst_fps))


def resample_linear_at(values: np.ndarray, src_fps: float, times: np.ndarray) -> np.ndarray:
    """[T, ...] values at ``src_fps`` interpolated linearly at ``times`` (s)."""
    n_src = values.shape[0]
    src_t = np.arange(n_src) / src_fps
    flat = values.reshape(n_src, -1)
    out = np.stack([np.interp(times, src_t, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape((len(times),) + values.shape[1:])


def yaw_of(rot: np.ndarray) -> np.ndarray:
    """Heading angle (rad, about +y) of rotations [..., 3, 3]: where their local +z points in the floor plane."""
    forward = rot[..., :, 2]
    return np.arctan2(forward[..., 0], forward[..., 2])


def yaw_matrix(angle: np.ndarray) -> np.ndarray:
    """Rotations [..., 3, 3] about +y by ``angle`` (rad)."""
    angle = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    zero, one = np.zeros_like(angle), np.ones_like(angle)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        axis=-2,
    )
