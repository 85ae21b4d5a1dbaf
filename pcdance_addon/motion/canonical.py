# SPDX-License-Identifier: GPL-3.0-or-later
"""A motion on the canonical skeleton: local rotations, root trajectory, frame rate, provenance."""

from dataclasses import dataclass, field

import numpy as np

from ..timing import TARGET_FPS
from .rotation import resample_linear, resample_rotations
from .skeleton import OFFSETS, forward_kinematics


@dataclass
class CanonicalMotion:
    """Local rotations [T, 22, 3, 3] relative to the canonical T-pose and root positions [T, 3] in metres.

    ``source`` describes where it came from (path, license, style, frame range in source frames).
    """

    local_rot: np.ndarray
    root_pos: np.ndarray
    fps: float
    source: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(self.local_rot.shape[0])

    @property
    def duration(self) -> float:
        return self.n_frames / self.fps

    def positions(self, offsets: np.ndarray = OFFSETS) -> np.ndarray:
        """World joint positions [T, 22, 3] by forward kinematics on ``offsets``."""
        return forward_kinematics(self.local_rot, self.root_pos, offsets)

    def resampled(self, fps: float = TARGET_FPS) -> "CanonicalMotion":
        """The same motion at ``fps``: slerp on rotations, linear on the root."""
        if abs(fps - self.fps) < 1e-9:
            return self
        return CanonicalMotion(
            resample_rotations(self.local_rot, self.fps, fps),
            resample_linear(self.root_pos, self.fps, fps),
            fps,
            dict(self.source),
        )
