# SPDX-License-Identifier: GPL-3.0-or-later
"""Cut canonical motions into the 2-s units (60 frames at 30 fps) the motion graph is made of."""

from dataclasses import dataclass

import numpy as np

from ..errors import InputFileError
from ..timing import TARGET_FPS, UNIT_FRAMES
from .beats import BEAT_KINDS, clip_beats, unit_beats
from .canonical import CanonicalMotion
from .features import intensity, liveness, rhythm_curves
from .rotation import matrix_to_6d, yaw_matrix, yaw_of


@dataclass
class UnitArrays:
    """The per-unit arrays of one clip (N units), in the layout of the database file."""

    rot6d: np.ndarray  # [N, 6, 22, 60] local rotations, the dance style encoder's input
    root_pos: np.ndarray  # [N, 60, 3] metres, world as in the source
    positions: np.ndarray  # [N, 60, 22, 3] metres, forward kinematics on the canonical skeleton
    rhythm: np.ndarray  # [N, 5, 60] the dance rhythm curves
    liveness: np.ndarray  # [N]
    intensity: np.ndarray  # [N] mean joint speed relative to the joints' centre, m/s (features.intensity)
    first_pose: np.ndarray  # [N, 22, 3] first frame, pelvis at the origin of the floor, facing +z
    last_pose: np.ndarray  # [N, 22, 3] last frame, likewise
    first_vel: np.ndarray  # [N, 22, 3] m/s in the same frame as first_pose
    last_vel: np.ndarray  # [N, 22, 3]
    frame_start: np.ndarray  # [N] first source frame (in the source's own frame rate)
    frame_end: np.ndarray  # [N] one past the last source frame
    beat_times: np.ndarray  # [N, 16] motion beats, seconds from the unit's start; -1 where there is none
    beat_confidence: np.ndarray  # [N, 16] in [0, 1]; 0 where there is no beat
    beat_interval: np.ndarray  # [N] seconds between the clip's strong beats around the unit; 0: no pulse
    beat_kind: np.ndarray  # [N] index into motion.beats.BEAT_KINDS: which detector found the clip's beats


def cut_units(motion: CanonicalMotion, hop: int = UNIT_FRAMES, name: str = "") -> UnitArrays:
    """Resample ``motion`` to 30 fps and cut it into units of 60 frames every ``hop`` frames."""
    if hop < 1:
        raise ValueError("hop must be at least one frame")
    m30 = motion.resampled(TARGET_FPS)
    if m30.n_frames < UNIT_FRAMES:
        raise InputFileError(
            name or motion.source.get("path", "motion"),
            f"{m30.duration:.2f} s long, shorter than one {UNIT_FRAMES / TARGET_FPS:.0f}-s unit",
        )
    pos = m30.positions()
    rhythm = rhythm_curves(pos, TARGET_FPS)
    vel = np.gradient(pos, 1.0 / TARGET_FPS, axis=0)
    starts = np.arange(0, m30.n_frames - UNIT_FRAMES + 1, hop)
    # Beats are found on the whole clip, so a unit's first and last beats are not cut off by its edges.
    times, confidence, kind = clip_beats(pos, TARGET_FPS)
    beat_times, beat_confidence, beat_interval = unit_beats(times, confidence, starts, UNIT_FRAMES, TARGET_FPS)
    windows = starts[:, None] + np.arange(UNIT_FRAMES)[None, :]
    rot6d = matrix_to_6d(m30.local_rot[windows])  # [N, 60, 22, 6]
    first, last = starts, starts + UNIT_FRAMES - 1
    src_ratio = motion.fps / TARGET_FPS
    offset = motion.source.get("frames", [0, 0])[0]
    return UnitArrays(
        rot6d=np.transpose(rot6d, (0, 3, 2, 1)).astype(np.float32),
        root_pos=m30.root_pos[windows].astype(np.float32),
        positions=pos[windows].astype(np.float32),
        rhythm=np.transpose(rhythm[:, windows], (1, 0, 2)).astype(np.float32),
        liveness=np.array([liveness(pos[w]) for w in windows], dtype=np.float32),
        intensity=np.array([intensity(pos[w], TARGET_FPS) for w in windows], dtype=np.float32),
        first_pose=_facing_frame(pos[first], m30.local_rot[first, 0]).astype(np.float32),
        last_pose=_facing_frame(pos[last], m30.local_rot[last, 0]).astype(np.float32),
        first_vel=_facing_frame(vel[first], m30.local_rot[first, 0], translate=False).astype(np.float32),
        last_vel=_facing_frame(vel[last], m30.local_rot[last, 0], translate=False).astype(np.float32),
        frame_start=(offset + np.round(starts * src_ratio)).astype(np.int64),
        frame_end=(offset + np.round((starts + UNIT_FRAMES) * src_ratio)).astype(np.int64),
        beat_times=beat_times,
        beat_confidence=beat_confidence,
        beat_interval=beat_interval,
        beat_kind=np.full(len(starts), BEAT_KINDS.index(kind), dtype=np.int8),
    )


def _facing_frame(points: np.ndarray, root_rot: np.ndarray, translate: bool = True) -> np.ndarray:
    """Express [N, 22, 3] points in each pose's own floor frame: pelvis above the origin, facing +z.

    Transition gaps are measured there, since composition re-places every unit at the position and
    heading where the previous one ended.
    """
    out = points.copy()
    if translate:
        out[..., [0, 2]] -= points[:, :1, [0, 2]]
    unturn = yaw_matrix(-yaw_of(root_rot))
    return np.einsum("nab,njb->nja", unturn, out)
