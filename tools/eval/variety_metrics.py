# SPDX-License-Identifier: GPL-3.0-or-later
"""How varied a dance is, from its joint positions and its path alone (tools.checks.check_variety).

Written here, not taken from the synthesis, so that the figures do not share the search's own view
of what counts as the same unit:

- distinct units: the share of the placed units that are different database units;
- phrase recurrence: the share of 3-unit phrases (in path order) that occur more than once;
- pose recurrence: poses 10 a second, joints relative to the pelvis and turned to face forward (by
  the hip line); the share of them within 3 cm mean joint distance of a pose at least 8 s earlier;
- energy: the mean joint speed relative to the joints' centre (m/s), against the database units' own;
- largest source: the largest share of the placed units that one source clip gives, a clip and its
  mirror image counted as one;
- structure agreement: the Pearson correlation between the song's unit-by-unit self-similarity
  (librosa's chroma and MFCCs, per 2-s unit) and the dance's (its facing poses, per 2 s of the song
  clock), over pairs at least two units apart. Near 0: the dance repeats where the music does not.
"""

import numpy as np

from pcdance_addon.motion.mirror import clip_name

POSE_RATE = 10.0  # poses per second for the recurrence
RECURRENCE_CM = 3.0  # a pose this close (mean joint distance) to an earlier one recurs
RECURRENCE_GAP_S = 8.0  # ... if that pose is at least this much earlier
PHRASE = 3  # units in a phrase
UNIT_S = 2.0


def distinct_share(path) -> float:
    """Distinct units over units placed."""
    path = np.asarray(path)
    return len(np.unique(path)) / max(len(path), 1)


def phrase_recurrence(path, length: int = PHRASE) -> float:
    """The share of the path's ``length``-unit phrases that occur more than once in it."""
    path = [int(u) for u in path]
    phrases = [tuple(path[i : i + length]) for i in range(len(path) - length + 1)]
    if not phrases:
        return 0.0
    counts: dict = {}
    for p in phrases:
        counts[p] = counts.get(p, 0) + 1
    return sum(counts[p] > 1 for p in phrases) / len(phrases)


def forward_poses(positions: np.ndarray) -> np.ndarray:
    """[T, J, 3] positions (y up) -> pelvis-relative poses turned so the hips' left-right line is +x."""
    rel = positions - positions[:, :1, :]
    hips = rel[:, 1, :] - rel[:, 2, :]  # left hip minus right hip
    angle = np.arctan2(hips[:, 2], hips[:, 0])  # turn about +y that takes the hip line onto +x
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    x, z = rel[..., 0], rel[..., 2]
    return np.stack([c * x + s * z, rel[..., 1], -s * x + c * z], axis=-1)


def pose_recurrence(positions: np.ndarray, fps: float) -> float:
    """The share of poses (10 a second) within 3 cm of a pose at least 8 s earlier."""
    step = max(int(round(fps / POSE_RATE)), 1)
    poses = forward_poses(positions[::step])
    gap = int(round(RECURRENCE_GAP_S * POSE_RATE))
    if len(poses) <= gap:
        return 0.0
    recurring = 0
    for i in range(gap, len(poses)):
        distance = np.linalg.norm(poses[: i - gap + 1] - poses[i], axis=-1).mean(axis=-1)
        recurring += bool(distance.min() * 100.0 < RECURRENCE_CM)
    return recurring / (len(poses) - gap)


def joint_speed(positions: np.ndarray, fps: float) -> float:
    """Mean joint speed (m/s) relative to the joints' centre, over [..., T, J, 3] positions."""
    centred = positions - positions.mean(axis=-2, keepdims=True)
    return float(np.linalg.norm(np.diff(centred, axis=-3), axis=-1).mean() * fps)


def source_shares(path, source_index: np.ndarray, sources: list) -> dict:
    """Share of the placed units per source clip, a mirror image counted with its clip."""
    names = [clip_name(s["name"]) for s in sources]
    placed = [names[int(source_index[u])] for u in path]
    shares: dict = {}
    for name in placed:
        shares[name] = shares.get(name, 0.0) + 1.0 / len(placed)
    return dict(sorted(shares.items(), key=lambda kv: -kv[1]))


def music_unit_features(song, n_units: int) -> np.ndarray:
    """Per 2-s unit of ``song``: librosa's chroma (CQT) and 13 MFCCs, each averaged, standardised."""
    import librosa

    y, sr = librosa.load(str(song), sr=22050, mono=True)
    hop = 512
    chroma = librosa.feature.chroma_cqt(y=y, sr=sr, hop_length=hop)
    mfcc = librosa.feature.mfcc(y=y, sr=sr, n_mfcc=13, hop_length=hop)
    frames = np.concatenate([chroma, mfcc], axis=0)
    per_unit = int(round(UNIT_S * sr / hop))
    n = min(n_units, frames.shape[1] // per_unit)
    units = frames[:, : n * per_unit].reshape(frames.shape[0], n, per_unit).mean(axis=2).T
    return (units - units.mean(axis=0)) / (units.std(axis=0) + 1e-9)


def dance_unit_features(positions: np.ndarray, fps: float, n_units: int) -> np.ndarray:
    """Per 2 s of the dance: its forward poses at 5 evenly spaced frames, flattened."""
    per_unit = int(round(UNIT_S * fps))
    n = min(n_units, len(positions) // per_unit)
    poses = forward_poses(positions[: n * per_unit]).reshape(n, per_unit, -1)
    return poses[:, np.linspace(0, per_unit - 1, 5).astype(int)].reshape(n, -1)


def self_similarity(features: np.ndarray) -> np.ndarray:
    """Cosine similarity between every pair of rows."""
    unit = features / (np.linalg.norm(features, axis=1, keepdims=True) + 1e-9)
    return unit @ unit.T


def structure_agreement(music_features: np.ndarray, dance_features: np.ndarray) -> float:
    """Pearson correlation of the two self-similarity matrices over pairs at least 2 units apart."""
    n = min(len(music_features), len(dance_features))
    if n < 4:
        return 0.0
    i, j = np.triu_indices(n, k=2)
    a = self_similarity(music_features[:n])[i, j]
    b = self_similarity(dance_features[:n])[i, j]
    if a.std() == 0 or b.std() == 0:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])
