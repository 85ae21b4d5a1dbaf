# SPDX-License-Identifier: GPL-3.0-or-later
"""Root motion for game pipelines: the dance in place (Unreal's and Unity's in-place convention).

A game engine moves the character itself and plays an in-place animation on it: the pelvis keeps
its height and its sway about its own place, but no ground travel and no turning. Applied to the
finished dance (after the foot lock and the anchors), so a planted foot slides back as the body
would have travelled: as on a treadmill, which is what an engine's own locomotion expects.
"""

import numpy as np

from .canonical import CanonicalMotion
from .rotation import yaw_matrix, yaw_of

TRAVEL, IN_PLACE = "travel", "in place"
ROOT_MOTIONS = (TRAVEL, IN_PLACE)


def in_place(motion: CanonicalMotion) -> CanonicalMotion:
    """``motion`` with the pelvis's ground travel and turning taken out: its floor position stays at
    the first frame's, and its heading at the first frame's; its height, and every joint's pose about
    the pelvis, are as they were."""
    local = motion.local_rot.copy()
    root = np.asarray(motion.root_pos, dtype=np.float64).copy()
    heading = yaw_of(local[:, 0])
    local[:, 0] = yaw_matrix(heading[0] - heading) @ local[:, 0]
    root[:, [0, 2]] = root[0, [0, 2]]
    return CanonicalMotion(local, root, motion.fps, {**motion.source, "root_motion": IN_PLACE})
