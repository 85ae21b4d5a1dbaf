# SPDX-License-Identifier: GPL-3.0-or-later
"""Dance quality metrics, written here after their published definitions (positions in metres, y up).

- Kinetic features (AIST++ / Bailando "k"): per joint, the mean horizontal and vertical kinetic
  energy (squared speed of a velocity averaged over a sliding window of 2 frames each side) and the
  mean energy expenditure (magnitude of the windowed acceleration): 3 x 22 = 66 values.
- Geometric features (AIST++ / Bailando "g"): the 32 boolean relational features of Müller et al.
  as AIST++ lists them (a hand moving forward, a foot raised, a knee bent, ...), averaged over the
  frames. AIST++ measures velocities with a fixed 1/120 s frame time whatever the data; here the
  real frame time is used. Its thresholds scale with the humerus length, shoulder and hip width,
  taken here from the canonical skeleton.
- FID between two sets of feature vectors, both normalised by the reference (real) set's mean and
  standard deviation; diversity as the mean pairwise Euclidean distance inside a set (same
  normalisation).
- KID (Binkowski et al. 2018, "Demystifying MMD GANs"): the unbiased estimate of the squared maximum
  mean discrepancy with the cubic polynomial kernel k(x, y) = (x.y / d + 1)^3, on the same normalised
  features. Unlike FID its estimate has no bias from the set sizes, so it can be compared between rows
  of different sizes and under resampling.
- Beat F-measure: the music beats against the motion beats, matched one to one within 70 ms
  (mir_eval's matching, as its beat F-measure): precision (motion beats on a music beat), recall
  (music beats that got a motion beat) and their harmonic mean.
- PFC (EDGE's physical foot contact score): the mean over frames of (slower horizontal speed of the
  left ankle/toe) x (the same on the right) x (root acceleration, up component clamped at zero,
  divided by its maximum), times 10^4. Lower is better.
- Jerk: the magnitude of the third derivative of the joint positions (m/s^3), averaged over joints.
"""

import numpy as np
from scipy import linalg

from pcdance_addon.motion.skeleton import JOINT_INDEX, OFFSETS

WINDOW = 2  # frames each side, as AIST++'s kinetic features
# AIST++ names -> canonical joints (SMPL order, the same skeleton)
AIST_NAMES = {
    "root": "pelvis", "lhip": "l_hip", "rhip": "r_hip", "belly": "spine1", "lknee": "l_knee",
    "rknee": "r_knee", "spine": "spine2", "lankle": "l_ankle", "rankle": "r_ankle", "chest": "spine3",
    "ltoes": "l_foot", "rtoes": "r_foot", "neck": "neck", "linshoulder": "l_collar",
    "rinshoulder": "r_collar", "head": "head", "lshoulder": "l_shoulder", "rshoulder": "r_shoulder",
    "lelbow": "l_elbow", "relbow": "r_elbow", "lwrist": "l_wrist", "rwrist": "r_wrist",
}  # fmt: skip


def _windowed(values: np.ndarray, width: int) -> np.ndarray:
    """Mean of values[t - width .. t + width] per frame, over the frames that exist."""
    kernel = np.ones(2 * width + 1)
    shape = values.shape
    flat = values.reshape(len(values), -1)
    total = np.apply_along_axis(lambda c: np.convolve(c, kernel, mode="same"), 0, flat)
    count = np.convolve(np.ones(len(values)), kernel, mode="same")[:, None]
    return (total / count).reshape(shape)


def kinetic_features(positions: np.ndarray, fps: float) -> np.ndarray:
    """66 kinetic values of positions [T, 22, 3] (see the module docstring)."""
    vel = np.diff(positions, axis=0) * fps  # [T-1, J, 3]
    acc = np.diff(vel, axis=0) * fps  # [T-2, J, 3]
    v = _windowed(vel, WINDOW)
    a = _windowed(acc, WINDOW)
    horizontal = (v[..., 0] ** 2 + v[..., 2] ** 2).mean(axis=0)
    vertical = (v[..., 1] ** 2).mean(axis=0)
    expenditure = np.linalg.norm(a, axis=-1).mean(axis=0)
    return np.stack([horizontal, vertical, expenditure], axis=1).reshape(-1)


class _Geometry:
    """The vectorised relational features over all frames of one motion."""

    def __init__(self, positions: np.ndarray, fps: float):
        self.p = positions
        self.fps = fps
        hl = np.linalg.norm(OFFSETS[JOINT_INDEX["l_elbow"]])  # humerus
        self.hl = hl
        self.sw = 2 * abs(OFFSETS[JOINT_INDEX["l_collar"]][0] + OFFSETS[JOINT_INDEX["l_shoulder"]][0])  # shoulder width
        self.hw = 2 * abs(OFFSETS[JOINT_INDEX["l_hip"]][0])  # hip width

    def at(self, name: str, prev: bool = False) -> np.ndarray:
        frames = self.p[:-1] if prev else self.p[1:]
        if name == "zero":
            return np.zeros((len(frames), 3))
        if name in ("y_unit", "minus_y_unit"):
            return np.tile([0.0, 1.0 if name == "y_unit" else -1.0, 0.0], (len(frames), 1))
        if name == "y_min":
            out = np.zeros((len(frames), 3))
            out[:, 1] = frames[:, :, 1].min(axis=1)
            return out
        return frames[:, JOINT_INDEX[AIST_NAMES[name]]]

    @staticmethod
    def _unit(v):
        return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)

    def move(self, j1, j2, j3, threshold):
        """Velocity of j3 relative to j1 along j1 -> j2 above threshold."""
        vel = (self.at(j3) - self.at(j1) - (self.at(j3, True) - self.at(j1, True))) * self.fps
        return np.sum(vel * self._unit(self.at(j2) - self.at(j1)), axis=-1) > threshold

    def nmove(self, j1, j2, j3, j4, threshold):
        """Velocity of j4 relative to j1 along the normal of the plane (j1, j2, j3) above threshold."""
        vel = (self.at(j4) - self.at(j1) - (self.at(j4, True) - self.at(j1, True))) * self.fps
        normal = np.cross(self.at(j3) - self.at(j1), self.at(j2) - self.at(j1))
        return np.sum(vel * self._unit(normal), axis=-1) > threshold

    def plane(self, j1, j2, j3, j4, threshold):
        """j4 above the plane through j1, j2, j3 by more than threshold."""
        a = self.at(j1)
        normal = np.cross(self.at(j3) - a, self.at(j2) - a)
        return np.sum(self._unit(normal) * (self.at(j4) - a), axis=-1) > threshold

    def nplane(self, n1, n2, j3, j4, threshold):
        """j4 beyond the plane with normal n1 -> n2 through j3 by more than threshold."""
        normal = self._unit(self.at(n2) - self.at(n1))
        return np.sum(normal * (self.at(j4) - self.at(j3)), axis=-1) > threshold

    def angle(self, j1, j2, k1, k2, low, high):
        u, v = self._unit(self.at(j2) - self.at(j1)), self._unit(self.at(k2) - self.at(k1))
        deg = np.degrees(np.arccos(np.clip(np.sum(u * v, axis=-1), -1.0, 1.0)))
        return (deg > low) & (deg < high)

    def fast(self, j, threshold):
        return np.linalg.norm(self.at(j) - self.at(j, True), axis=-1) * self.fps > threshold


def geometric_features(positions: np.ndarray, fps: float) -> np.ndarray:
    """The 32 relational features of positions [T, 22, 3], each the share of frames where it holds."""
    g = _Geometry(positions, fps)
    hl, sw, hw = g.hl, g.sw, g.hw
    feats = [
        g.nmove("neck", "rhip", "lhip", "rwrist", 1.8 * hl),
        g.nmove("neck", "lhip", "rhip", "lwrist", 1.8 * hl),
        g.nplane("chest", "neck", "neck", "rwrist", 0.2 * hl),
        g.nplane("chest", "neck", "neck", "lwrist", 0.2 * hl),
        g.move("belly", "chest", "chest", 1.8 * hl),  # as AIST++ has it: its f_move reads its third joint
        g.move("belly", "chest", "chest", 1.8 * hl),
        g.angle("relbow", "rshoulder", "relbow", "rwrist", 0, 110),
        g.angle("lelbow", "lshoulder", "lelbow", "lwrist", 0, 110),
        g.nplane("lshoulder", "rshoulder", "lwrist", "rwrist", 2.5 * sw),
        g.move("lwrist", "rwrist", "rwrist", 1.4 * hl),
        g.move("rwrist", "root", "lwrist", 1.4 * hl),
        g.move("lwrist", "root", "rwrist", 1.4 * hl),
        g.fast("rwrist", 2.5 * hl),
        g.fast("lwrist", 2.5 * hl),
        g.plane("root", "lhip", "ltoes", "rankle", 0.38 * hl),
        g.plane("root", "rhip", "rtoes", "lankle", 0.38 * hl),
        g.nplane("zero", "y_unit", "y_min", "rankle", 1.2 * hl),
        g.nplane("zero", "y_unit", "y_min", "lankle", 1.2 * hl),
        g.nplane("lhip", "rhip", "lankle", "rankle", 2.1 * hw),
        g.angle("rknee", "rhip", "rknee", "rankle", 0, 110),
        g.angle("lknee", "lhip", "lknee", "lankle", 0, 110),
        g.fast("rankle", 2.5 * hl),
        g.fast("lankle", 2.5 * hl),
        g.angle("neck", "root", "rshoulder", "relbow", 25, 180),
        g.angle("neck", "root", "lshoulder", "lelbow", 25, 180),
        g.angle("neck", "root", "rhip", "rknee", 50, 180),
        g.angle("neck", "root", "lhip", "lknee", 50, 180),
        g.plane("rankle", "neck", "lankle", "root", 0.5 * hl),
        g.angle("neck", "root", "zero", "y_unit", 70, 110),
        g.nplane("zero", "minus_y_unit", "y_min", "rwrist", -1.2 * hl),
        g.nplane("zero", "minus_y_unit", "y_min", "lwrist", -1.2 * hl),
        g.fast("root", 2.3 * hl),
    ]
    return np.array([f.mean() for f in feats])


def normalise(reference: np.ndarray, *others: np.ndarray):
    """Reference and other sets scaled by the reference's per-dimension mean and std."""
    mean, std = reference.mean(axis=0), reference.std(axis=0)
    scale = np.where(std > 1e-10, std, 1.0)
    return [(x - mean) / scale for x in (reference, *others)]


def frechet_distance(a: np.ndarray, b: np.ndarray) -> float:
    """FID between feature sets a [N, D] and b [M, D] (Gaussian fits, scipy's matrix square root)."""
    mu_a, mu_b = a.mean(axis=0), b.mean(axis=0)
    # A tiny ridge keeps the square root defined when a set has fewer samples than dimensions.
    ridge = 1e-6 * np.eye(a.shape[1])
    cov_a, cov_b = np.cov(a, rowvar=False) + ridge, np.cov(b, rowvar=False) + ridge
    root = np.real(linalg.sqrtm(cov_a @ cov_b))
    return float(np.sum((mu_a - mu_b) ** 2) + np.trace(cov_a + cov_b - 2.0 * root))


def polynomial_kernel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """KID's kernel between the rows of a [N, D] and b [M, D]: (a.b / D + 1)^3, [N, M]."""
    return (a @ b.T / a.shape[1] + 1.0) ** 3


def kernel_distance(a: np.ndarray, b: np.ndarray, within_a: float | None = None) -> float:
    """KID between feature sets a [N, D] and b [M, D]: the unbiased squared MMD (both sets need two
    rows or more). ``within_a``: a's own mean off-diagonal kernel value, when a is the same reference
    set for many calls (it is the costly third of the sum)."""
    n, m = len(a), len(b)
    if n < 2 or m < 2:
        return float("nan")
    if within_a is None:
        within_a = reference_kernel_mean(a)
    kbb = polynomial_kernel(b, b)
    within_b = (kbb.sum() - np.trace(kbb)) / (m * (m - 1))
    return float(within_a + within_b - 2.0 * polynomial_kernel(a, b).mean())


def reference_kernel_mean(a: np.ndarray) -> float:
    """The mean kernel value over the distinct pairs of a's rows (KID's term of the reference set)."""
    kaa = polynomial_kernel(a, a)
    return float((kaa.sum() - np.trace(kaa)) / (len(a) * (len(a) - 1)))


def beat_f_measure(music_beats, motion_beats, window: float = 0.07) -> dict:
    """Precision, recall and F of ``motion_beats`` against ``music_beats`` (s), matched one to one
    within ``window`` s (mir_eval.util.match_events). NaN where either has no beat."""
    import mir_eval

    music, motion = np.asarray(music_beats, dtype=float), np.asarray(motion_beats, dtype=float)
    if len(music) == 0 or len(motion) == 0:
        return {"precision": float("nan"), "recall": float("nan"), "f": float("nan")}
    hits = len(mir_eval.util.match_events(music, motion, window))
    precision, recall = hits / len(motion), hits / len(music)
    f = 0.0 if hits == 0 else 2 * precision * recall / (precision + recall)
    return {"precision": precision, "recall": recall, "f": f}


def diversity(x: np.ndarray) -> float:
    """Mean Euclidean distance over all pairs of rows of x."""
    if len(x) < 2:
        return 0.0
    from scipy.spatial.distance import pdist

    return float(pdist(x).mean())


def pfc(positions: np.ndarray, fps: float) -> float:
    """EDGE's physical foot contact score of positions [T, 22, 3] (lower is better)."""
    root_v = np.diff(positions[:, 0], axis=0) * fps
    root_a = np.diff(root_v, axis=0) * fps
    root_a[:, 1] = np.maximum(root_a[:, 1], 0.0)
    root_a = np.linalg.norm(root_a, axis=-1)
    root_a = root_a / max(root_a.max(), 1e-12)
    feet = positions[:, [JOINT_INDEX[n] for n in ("l_ankle", "l_foot", "r_ankle", "r_foot")]]
    foot_v = np.linalg.norm(feet[2:, :, [0, 2]] - feet[1:-1, :, [0, 2]], axis=-1)
    left, right = np.minimum(foot_v[:, 0], foot_v[:, 1]), np.minimum(foot_v[:, 2], foot_v[:, 3])
    return float((left * right * root_a).mean() * 1e4)


def jerk(positions: np.ndarray, fps: float) -> np.ndarray:
    """Mean joint jerk per frame (m/s^3), [T - 3]."""
    third = np.diff(positions, n=3, axis=0) * fps**3
    return np.linalg.norm(third, axis=-1).mean(axis=1)
