# SPDX-License-Identifier: GPL-3.0-or-later
"""Key reduction: which frames of a densely keyed channel group to keep (Key Reduction option).

The dance is first keyed on every frame. A channel group (one bone's quaternion, or the root's
location) keeps only the frames that linear interpolation between kept frames cannot stand in for
within the tolerance, by the Ramer-Douglas-Peucker split: a segment between two kept frames keeps
its frame of largest error and is split there, until no frame of any segment is off by more than
the tolerance: the angle between the rotations, or the distance between the locations. Frames the
caller must keep (the song's beats, the anchors) split the channel first, so they are always keys.

The keys are then written with Bezier interpolation, whose curve between two keys is not the
straight line: the bpy layer evaluates the written curves and adds a key wherever the curve strays
beyond the tolerance (scene/action_writer.py).
"""

from dataclasses import dataclass

import numpy as np

from ..errors import SettingError


@dataclass(frozen=True)
class KeyTolerance:
    """How far the reduced keys may stray from the dance (Key Reduction's two settings)."""

    # A bone's rotation. 4 is the narrowest whole degree at which the demo's keys fall to a third (the
    # issue "Animator-ready keys" asks that much; its 12-s song at the scene's 24 fps, 2026-12-20):
    # 3 cut them 2.8 times, 4 3.3 times, 5 3.7 times. Chosen on the demo, not tuned further.
    angle_degrees: float = 4.0
    distance_cm: float = 1.0  # the root's location; PC-Dance's own default, not tuned

    def check(self) -> None:
        """Raise SettingError naming a tolerance that is negative or not a number."""
        for name, value in (("key reduction angle", self.angle_degrees), ("key reduction distance", self.distance_cm)):
            if not (np.isfinite(value) and value >= 0.0):
                raise SettingError(name, f"{value}: a tolerance is a finite number of 0 or more (0 keeps every frame)")

    def angle_radians(self) -> float:
        return float(np.radians(self.angle_degrees))

    def location_metres(self) -> float:
        return self.distance_cm / 100.0


def kept_frames(values: np.ndarray, tolerance, keep=(), kind: str = "components") -> np.ndarray:
    """Sorted indices of the frames of ``values`` [T, C] to key, so that linear interpolation between
    them stays within ``tolerance`` of every frame; the first and last frames and every index in
    ``keep`` are always among them. How far a frame is, by ``kind``:

    - "components": each channel's difference, against its own tolerance (a number, or one per channel);
    - "rotation": unit quaternions [T, 4], the angle (radians) between the frame's rotation and the
      interpolated one, normalised as Blender normalises a pose bone's quaternion;
    - "distance": the Euclidean distance between the frame's and the interpolated vectors.

    A tolerance of 0 keeps every frame at which the values bend at all."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]
    n = len(values)
    if n == 0:
        return np.zeros(0, dtype=int)
    if kind not in ("components", "rotation", "distance"):
        raise ValueError(f"kind {kind!r}: components, rotation or distance")
    scale = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), (values.shape[1],))
    if (scale < 0).any() or not np.isfinite(scale).all():
        raise ValueError(f"tolerance {tolerance}: it must be finite and 0 or more")
    keep = np.asarray(sorted({int(k) for k in keep if 0 <= int(k) < n} | {0, n - 1}), dtype=int)
    chosen = [keep]
    # A segment whose frames all lie within 1e-9 of the line needs no key, whatever the tolerance.
    limit = np.maximum(scale, 1e-9)
    stack = list(zip(keep[:-1], keep[1:], strict=True))
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        inner = np.arange(a + 1, b)
        share = ((inner - a) / (b - a))[:, None]
        line = values[a] + share * (values[b] - values[a])
        error = _off_by(values[inner], line, kind) / (limit if kind == "components" else limit[0])
        if error.ndim > 1:
            error = error.max(axis=1)
        worst = int(error.argmax())
        if error[worst] > 1.0:
            split = int(inner[worst])
            chosen.append(np.array([split]))
            stack += [(a, split), (split, b)]
    return np.unique(np.concatenate(chosen))


def _off_by(values: np.ndarray, line: np.ndarray, kind: str) -> np.ndarray:
    if kind == "components":
        return np.abs(values - line)
    if kind == "distance":
        return np.linalg.norm(values - line, axis=1)
    return quaternion_angle(values, line)


def quaternion_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (radians) between the rotations of quaternions a and b [..., 4], either normalised."""
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-12)
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-12)
    return 2.0 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0.0, 1.0))
