# SPDX-License-Identifier: GPL-3.0-or-later
"""A motion on its own skeleton, as a file format gives it, before mapping to the canonical one.

Every loader (BVH, ASF/AMC, Blender actions) produces a :class:`SourceMotion` in one convention:
rest offsets in the rest pose's world axes (all rotations identity at rest), local rotations
relative to that rest pose, parents before children, lengths in the file's own unit.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputFileError
from .skeleton import forward_kinematics, joint_positions, world_rotations


@dataclass
class SourceMotion:
    """One clip on its source skeleton.

    ``local_rot`` is [T, J, 3, 3]; ``root_pos`` [T, 3]; ``offsets`` [J, 3] (the rest); ``unit_to_metres``
    converts the file's length unit to metres. The up axis is y, as in BVH and ASF files.
    """

    path: str
    names: list[str]
    parents: list[int]
    offsets: np.ndarray
    local_rot: np.ndarray
    root_pos: np.ndarray
    fps: float
    unit_to_metres: float = 1.0
    meta: dict = field(default_factory=dict)
    # [T, J, 3] per-frame offsets when joints other than the root translate (BVH position channels
    # on every joint); None when every offset is the rest one.
    frame_offsets: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return int(self.local_rot.shape[0])

    def index(self, name: str) -> int:
        return self.names.index(name)

    def world(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions [T, J, 3] (file units) and world rotations [T, J, 3, 3]."""
        world_rot = world_rotations(self.local_rot, self.parents)
        offsets = self.offsets if self.frame_offsets is None else self.frame_offsets
        return joint_positions(world_rot, self.root_pos, offsets, self.parents), world_rot

    def rest_positions(self) -> np.ndarray:
        """Joint positions [J, 3] in the rest pose, root at the origin."""
        ident = np.broadcast_to(np.eye(3), (1, len(self.names), 3, 3))
        return forward_kinematics(ident, np.zeros((1, 3)), self.offsets, self.parents)[0]

    def check_finite(self) -> None:
        """Raise InputFileError naming the first joint and frame that holds NaN or infinity."""
        for label, arr in (("rotation", self.local_rot), ("root position", self.root_pos)):
            bad = ~np.isfinite(arr.reshape(arr.shape[0], -1))
            if bad.any():
                frame = int(np.nonzero(bad.any(axis=1))[0][0])
                detail = ""
                if label == "rotation":
                    joint = int(np.nonzero(~np.isfinite(arr[frame]).reshape(len(self.names), -1).all(axis=1))[0][0])
                    detail = f", joint '{self.names[joint]}'"
                raise InputFileError(self.path, f"non-finite {label} (NaN or infinity) at frame {frame}{detail}")
        if not np.isfinite(self.offsets).all():
            raise InputFileError(self.path, "non-finite joint offset in the skeleton")
