# SPDX-License-Identifier: GPL-3.0-or-later
"""Reader for Dance with Melody (Tang et al., ACM MM 2018) skeleton files, fitted onto the canonical skeleton.

Each dance folder holds ``skeletons.json`` (23 joint positions per frame relative to ``center``,
about centimetres, y up, 25 fps) and ``config.json`` (where the dance starts in the song).

Which point is which, as checked on the data (tools/checks/check_dance_with_melody.py prints the figures):
- 10-11 and 19-20 are heel-toe pairs: the ankle projects at 60-77 % of the way from 11 to 10, so
  10 and 19 are heels, 11 and 20 toes.
- With toes forward and y up in a right-handed frame, 7 (with arm 3-6 and foot 10-11) is the
  right side. The frame is taken as right-handed because the dancers' net turning is then mostly
  to the right (natural turns), as ballroom repertoire is; a left-handed frame would make it left.
- 0-1 is the ear-to-ear line of the head (it runs along the shoulder line: |cos| 0.5 to 0.9),
  0 the right ear.
- Arms are shoulder, elbow, wrist, hand as the authors' drawing code says: 3-4-5-6 and 12-13-14-15.
  The hand segment bends at the wrist by 25-75 degrees on average, as a hand on a partner's back
  does. 21 and 22 lie 4 to 6 units from 14 (a wrist) and 6 (a hand); what they mark is not known,
  so they are not used.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcdance_addon.errors import InputFileError
from pcdance_addon.files import read_json
from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.motion.skeleton import JOINT_INDEX, N_JOINTS, OFFSETS
from pcdance_addon.rig.canonicalize import on_canonical_skeleton

from .position_fit import PositionFit, fit_rotations

FPS = 25.0
N_POINTS = 23
# The set's clock correction and per-dance offsets, measured by tools/checks/check_dance_alignment.py.
ALIGNMENT_FILE = Path(__file__).with_name("dance_with_melody_alignment.json")
# canonical joint -> Dance with Melody point (see the module docstring).
POINT_OF = {
    "pelvis": 2,
    "r_hip": 7,
    "r_knee": 8,
    "r_ankle": 9,
    "r_foot": 11,
    "l_hip": 16,
    "l_knee": 17,
    "l_ankle": 18,
    "l_foot": 20,
    "r_shoulder": 3,
    "r_elbow": 4,
    "r_wrist": 5,
    "l_shoulder": 12,
    "l_elbow": 13,
    "l_wrist": 14,
}
RIGHT_EAR, LEFT_EAR = 0, 1
HAND_OF = {"r_wrist": 6, "l_wrist": 15}
STYLES = {"C": "cha-cha", "R": "rumba", "T": "tango", "W": "waltz"}


@dataclass
class DanceWithMelodyClip:
    motion: CanonicalMotion
    fit: PositionFit
    positions: np.ndarray  # [T, 22, 3] the canonical joint positions placed from the points, cm
    start_position: int | None  # music frame (25 fps) of skeleton frame 0, from config.json
    style: str


def read_points(path) -> np.ndarray:
    """World point positions [T, 23, 3] (centre + skeleton) from a ``skeletons.json``."""
    path = Path(path)
    data = read_json(path, "skeleton file")
    if not isinstance(data, dict) or "skeletons" not in data or "center" not in data:
        raise InputFileError(path, "not a Dance with Melody skeleton file: needs 'skeletons' and 'center'")
    try:
        skel = np.asarray(data["skeletons"], dtype=np.float64)
        centre = np.asarray(data["center"], dtype=np.float64)
    except (TypeError, ValueError):
        raise InputFileError(path, "'skeletons' or 'center' is not a regular array of numbers") from None
    if skel.ndim != 3 or skel.shape[1:] != (N_POINTS, 3):
        raise InputFileError(path, f"'skeletons' has shape {skel.shape}, expected [frames, {N_POINTS}, 3]")
    if centre.shape != (skel.shape[0], 3):
        raise InputFileError(path, f"'center' has shape {centre.shape}, expected [{skel.shape[0]}, 3]")
    pts = skel + centre[:, None, :]
    if not np.isfinite(pts).all():
        frame = int(np.nonzero(~np.isfinite(pts).reshape(len(pts), -1).all(axis=1))[0][0])
        raise InputFileError(path, f"non-finite position (NaN or infinity) at frame {frame}")
    return pts


def canonical_positions(points: np.ndarray) -> np.ndarray:
    """Canonical joint positions [T, 22, 3] placed from the 23 points (spine and collars interpolated)."""
    out = np.zeros((points.shape[0], N_JOINTS, 3))
    for name, k in POINT_OF.items():
        out[:, JOINT_INDEX[name]] = points[:, k]
    neck_point = 0.5 * (points[:, 3] + points[:, 12])
    pelvis = out[:, JOINT_INDEX["pelvis"]]
    # Spine joints on the pelvis-to-neck line at the canonical skeleton's length ratios.
    spine = [JOINT_INDEX["spine1"], JOINT_INDEX["spine2"], JOINT_INDEX["spine3"], JOINT_INDEX["neck"]]
    lengths = np.cumsum([np.linalg.norm(OFFSETS[j]) for j in spine])
    for j, length in zip(spine, lengths, strict=True):
        out[:, j] = pelvis + (length / lengths[-1]) * (neck_point - pelvis)
    for collar, shoulder in (("l_collar", "l_shoulder"), ("r_collar", "r_shoulder")):
        c, s = JOINT_INDEX[collar], JOINT_INDEX[shoulder]
        frac = np.linalg.norm(OFFSETS[c]) / (np.linalg.norm(OFFSETS[c]) + np.linalg.norm(OFFSETS[s]))
        base = out[:, JOINT_INDEX["spine3"]]
        out[:, c] = base + frac * (out[:, s] - base)
    out[:, JOINT_INDEX["head"]] = 0.5 * (points[:, RIGHT_EAR] + points[:, LEFT_EAR])
    return out


def load_dance(folder, centimetres_to_metres: float = 0.01) -> DanceWithMelodyClip:
    """Read one ``DANCE_<S>_<n>`` folder and fit it onto the canonical skeleton (25 fps, not resampled)."""
    folder = Path(folder)
    points = read_points(folder / "skeletons.json")
    if len(points) < 2:
        raise InputFileError(folder / "skeletons.json", f"only {len(points)} frame(s)")
    start = None
    config = folder / "config.json"
    if config.exists():
        try:
            start = int(json.loads(config.read_text())["start_position"])
        except (KeyError, ValueError, TypeError, json.JSONDecodeError):
            raise InputFileError(config, "needs an integer 'start_position'") from None
    pos = canonical_positions(points)
    ears = points[:, LEFT_EAR] - points[:, RIGHT_EAR]
    up = pos[:, JOINT_INDEX["head"]] - pos[:, JOINT_INDEX["neck"]]
    rest_up = OFFSETS[JOINT_INDEX["head"]]
    leaves = {JOINT_INDEX["head"]: (ears, np.array([1.0, 0.0, 0.0]), up, rest_up)}
    for wrist, hand in HAND_OF.items():
        # The hand continues the forearm at rest; its twist follows the forearm's.
        rest_dir = OFFSETS[JOINT_INDEX[wrist]] / np.linalg.norm(OFFSETS[JOINT_INDEX[wrist]])
        leaves[JOINT_INDEX[wrist]] = (
            points[:, hand] - pos[:, JOINT_INDEX[wrist]],
            rest_dir,
            None,
            np.array([0.0, 0.0, 1.0]),
        )
    fit = fit_rotations(pos, leaf_frames=leaves)
    style_code = folder.name.split("_")[1] if folder.name.count("_") >= 2 else "?"
    info = {
        "path": str(folder),
        "fps": FPS,
        "frames": [0, len(points)],
        "rig": "dance_with_melody",
        "style": STYLES.get(style_code, style_code),
        "license": "Dance with Melody (Tang et al. 2018): research use, may not ship",
    }
    motion, _ = on_canonical_skeleton(fit.local_rot, fit.root_pos, fit.offsets, centimetres_to_metres, FPS, info)
    return DanceWithMelodyClip(motion, fit, pos, start, info["style"])


def clock_alignment(path: Path = ALIGNMENT_FILE) -> tuple[float, dict]:
    """The set's clock scale (skeleton frame i plays at start + scale * i / 25 s) and the per-dance
    offsets in seconds; (1.0, {}) when the alignment has not been measured."""
    if not path.exists():
        return 1.0, {}
    data = json.loads(path.read_text())
    return float(data["time_scale"]), data.get("offsets", {})


def on_song_clock(motion: CanonicalMotion, scale: float, t0: float, fps: float) -> tuple[CanonicalMotion, float]:
    """``motion`` (recorded at 25 fps) resampled to ``fps`` on the song's clock, where it starts at song
    time ``t0`` and lasts ``scale`` times longer; a part before the song's first sample is dropped.
    Returns the motion and its start time."""
    # On the song's clock the dance lasts scale times longer: resample it as if recorded at 25 / scale.
    real = CanonicalMotion(motion.local_rot, motion.root_pos, FPS / scale, dict(motion.source)).resampled(fps)
    if t0 < 0:
        skip = int(np.ceil(-t0 * fps))
        real = CanonicalMotion(real.local_rot[skip:], real.root_pos[skip:], fps, real.source)
        t0 += skip / fps
    return real, t0
