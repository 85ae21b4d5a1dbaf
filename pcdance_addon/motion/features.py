# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-frame dance features on the canonical skeleton: the rhythm curves [5, T] and liveness.

The five rhythm curves are the paper's dance rhythm input (section 5.1):
0. kinematic curve: mean joint speed (m/s) over all joints;
1-2. left and right hand trajectory curvature: log(1 + k) with k = |v x a| / max(|v|, 0.1 m/s)^3 of
   the root-relative wrist path (the speed floor keeps a resting hand from dividing by zero);
3-4. left and right foot contact in [0, 1]: near the floor and nearly still (soft, so the curve
   stays differentiable for the encoders).
Liveness (eq. 16's D_h, "limb stretch") is the mean distance of the hands, feet and head from the
pelvis, in metres. Intensity (PC-Dance's own, for the energy term) is the mean joint speed relative
to the joints' centre, in m/s: how much the body moves, whatever its travel over the floor.
"""

import numpy as np

from .skeleton import JOINT_INDEX

_SPEED_FLOOR = 0.1  # m/s
_CONTACT_HEIGHT = 0.08  # m above the floor: no contact higher than this
_CONTACT_SPEED = 0.6  # m/s: no contact faster than this
ANKLE_ABOVE_SOLE = 0.05  # m: the canonical ankle's height when the sole is on the floor
EXTREMITIES = (
    JOINT_INDEX["l_wrist"],
    JOINT_INDEX["r_wrist"],
    JOINT_INDEX["l_foot"],
    JOINT_INDEX["r_foot"],
    JOINT_INDEX["head"],
)


def rhythm_curves(positions: np.ndarray, fps: float) -> np.ndarray:
    """Rhythm curves [5, T] from world joint positions [T, 22, 3] (metres, y up, floor at 0)."""
    vel = np.gradient(positions, 1.0 / fps, axis=0)
    speed = np.linalg.norm(vel, axis=-1)
    kinematic = speed.mean(axis=1)
    rel = positions - positions[:, :1]
    curv = [_curvature(rel[:, JOINT_INDEX[w]], fps) for w in ("l_wrist", "r_wrist")]
    contact = [
        _contact(positions, speed, JOINT_INDEX[a], JOINT_INDEX[t])
        for a, t in (("l_ankle", "l_foot"), ("r_ankle", "r_foot"))
    ]
    return np.stack([kinematic, *curv, *contact]).astype(np.float64)


def _curvature(path: np.ndarray, fps: float) -> np.ndarray:
    v = np.gradient(path, 1.0 / fps, axis=0)
    a = np.gradient(v, 1.0 / fps, axis=0)
    speed = np.maximum(np.linalg.norm(v, axis=-1), _SPEED_FLOOR)
    return np.log1p(np.linalg.norm(np.cross(v, a), axis=-1) / speed**3)


def _contact(positions, speed, ankle, toe):
    height = np.minimum(positions[:, toe, 1], positions[:, ankle, 1] - ANKLE_ABOVE_SOLE)
    still = np.minimum(speed[:, toe], speed[:, ankle])
    near = np.clip(1.0 - np.maximum(height, 0.0) / _CONTACT_HEIGHT, 0.0, 1.0)
    slow = np.clip(1.0 - still / _CONTACT_SPEED, 0.0, 1.0)
    return near * slow


def intensity(positions: np.ndarray, fps: float) -> float:
    """Mean joint speed (m/s) relative to the joints' centre over [..., T, 22, 3] positions: the
    motion's energy with its travel over the floor taken out (a dancer walking is not lively)."""
    centred = positions - positions.mean(axis=-2, keepdims=True)
    return float(np.linalg.norm(np.diff(centred, axis=-3), axis=-1).mean() * fps)


def liveness(positions: np.ndarray) -> float:
    """Mean distance (m) of the hands, feet and head from the pelvis over the frames given."""
    rel = positions[:, list(EXTREMITIES)] - positions[:, :1]
    return float(np.linalg.norm(rel, axis=-1).mean())


def foot_skating(positions: np.ndarray, fps: float) -> np.ndarray:
    """Per frame [T - 1]: horizontal speed (m/s) of the feet while in contact, weighted by contact.

    A foot on the floor should not move; this is how fast the contact feet slide (the sum over both
    feet of contact x floor-plane speed of the lower of ankle and toe).
    """
    vel = np.diff(positions, axis=0) * fps
    speed = np.linalg.norm(vel, axis=-1)
    out = np.zeros(len(vel))
    for ankle, toe in (
        (JOINT_INDEX["l_ankle"], JOINT_INDEX["l_foot"]),
        (JOINT_INDEX["r_ankle"], JOINT_INDEX["r_foot"]),
    ):
        contact = _contact(positions[1:], speed, ankle, toe)
        slide = np.minimum(np.linalg.norm(vel[:, toe, [0, 2]], axis=-1), np.linalg.norm(vel[:, ankle, [0, 2]], axis=-1))
        out += contact * slide
    return out
