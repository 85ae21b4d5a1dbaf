# SPDX-License-Identifier: GPL-3.0-or-later
"""Anchor poses (eq. 11): the poses the dance must pass through, the node term that picks units
holding them, and the pull that puts the composed dance exactly onto them."""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import SettingError
from ..motion.canonical import CanonicalMotion
from ..motion.rotation import blend_offsets, yaw_matrix, yaw_of
from ..motion.skeleton import forward_kinematics
from ..timing import UNIT_FRAMES, dance_frame
from .costs import anchor_similarity, facing_poses


@dataclass
class Anchor:
    """A pose the dance must pass through: a time in the song (s) and canonical local rotations [22, 3, 3]."""

    time: float
    local_rot: np.ndarray
    label: str = ""  # how the user knows it, e.g. "frame 120", for error messages


def check_anchors(anchors, song_seconds: float) -> None:
    """Raise SettingError naming the first anchor outside the song (0 to ``song_seconds``)."""
    for a in anchors:
        if not 0.0 <= a.time < song_seconds:
            where = f"{a.label} ({a.time:.2f} s)" if a.label else f"at {a.time:.2f} s"
            raise SettingError("anchor", f"{where} is outside the song (0 to {song_seconds:.2f} s)")


def anchor_term(anchors, positions: np.ndarray, n_units: int, lambda9: float) -> np.ndarray:
    """The anchor term of eq. 17 [song units, nodes]: lambda9 times one minus the similarity of each
    node's pose at the anchor's frame (``positions`` [nodes, 60, 22, 3]) to the anchor's pose, at the
    song unit that holds it."""
    term = np.zeros((n_units, len(positions)))
    for a in anchors:
        # The unit and frame that will sit at the anchor's time (beat sync keeps it there), with the
        # rounding the pull uses.
        unit, frame = divmod(dance_frame(a.time), UNIT_FRAMES)
        pose = forward_kinematics(a.local_rot[None], np.zeros((1, 3)))[0]
        sim, _ = anchor_similarity(pose, facing_poses(positions[:, frame : frame + 1]))
        term[min(unit, n_units - 1)] += lambda9 * (1.0 - sim)
    return term


def anchor_frames(seconds: float, n_frames: int, fps: float) -> tuple[int, ...]:
    """The frames of a ``fps`` motion that hold an anchor at ``seconds``: its own frame when the time
    is on the grid, else the two around it, so that any time between them (a 24-fps scene frame
    between two 30-fps ones) interpolates between two copies of the pose, which is the pose."""
    x = seconds * fps
    if abs(x - round(x)) < 1e-6 or n_frames < 2:
        return (min(int(round(x)), n_frames - 1),)
    first = min(int(np.floor(x)), n_frames - 2)
    return first, first + 1


def pull_to_anchors(motion: CanonicalMotion, anchors, width: int) -> list:
    """Pull ``motion`` exactly onto every anchor at its time; (before, after) error in cm per anchor
    (before: at the anchor's nearest frame; after: the worst of the frames holding it)."""
    errors = []
    for a in anchors:
        held = anchor_frames(a.time, motion.n_frames, motion.fps)
        before = anchor_error_cm(motion, dance_frame(a.time, motion.n_frames), a)
        pull_to_pose(motion.local_rot, held[0], a.local_rot, width, hold=len(held))
        errors.append((before, max(anchor_error_cm(motion, f, a) for f in held)))
    return errors


def pull_to_pose(local: np.ndarray, frame: int, target: np.ndarray, width: int, hold: int = 1) -> None:
    """Put frames ``frame .. frame + hold - 1`` exactly onto ``target`` local rotations, and blend
    ``width`` frames on each side towards it (each side from its own end of the hold).

    The pelvis keeps the dance's heading at ``frame`` and takes the anchor's tilt, so the anchor
    sets the body's pose and the dance keeps travelling where it was going.
    """
    target = target.copy()
    target[0] = yaw_matrix(yaw_of(local[frame, 0]) - yaw_of(target[0])) @ target[0]
    last = frame + hold - 1

    def offsets_at(f):
        return np.array(
            [
                (Rotation.from_matrix(local[f, j]).inv() * Rotation.from_matrix(target[j])).as_rotvec()
                for j in range(local.shape[1])
            ]
        )

    before, after = offsets_at(frame), offsets_at(last)  # both from the dance as it was
    left = np.arange(max(0, frame - width), frame + 1)
    blend_offsets(local, left, frame - left, before, width + 1)
    right = np.arange(frame + 1 if hold == 1 else last, min(len(local), last + width + 1))
    blend_offsets(local, right, right - last, after, width + 1)


def anchor_error_cm(motion: CanonicalMotion, frame: int, anchor: Anchor) -> float:
    """Mean joint distance (cm) between the dance and the anchor pose at ``frame``, both facing +z."""
    pose = forward_kinematics(motion.local_rot[frame : frame + 1], np.zeros((1, 3)))[0]
    want = forward_kinematics(anchor.local_rot[None], np.zeros((1, 3)))[0]
    a, b = facing_poses(pose).reshape(-1, 3), facing_poses(want).reshape(-1, 3)
    return float(100.0 * np.linalg.norm(a - b, axis=1).mean())
