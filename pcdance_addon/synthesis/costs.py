# SPDX-License-Identifier: GPL-3.0-or-later
"""The per-(unit, node) terms of eq. 17: consistency (eq. 12), limb stretch (eq. 16), anchors (eq. 11).

The path-dependent terms (transition, range, repetition) live in :mod:`search`.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import SettingError
from ..motion.rotation import yaw_matrix

EPS = 1e-9


@dataclass
class CostWeights:
    """lambda1, lambda2 (eq. 12), lambda5, lambda8, lambda9 (eq. 17) and beta (eq. 16): paper defaults."""

    lambda1: float = 1.0  # style distance
    lambda2: float = 10.0  # rhythm distance
    lambda5: float = 1.0  # consistency
    lambda8: float = 1.0  # limb stretch
    lambda9: float = 100.0  # anchor pose
    beta: float = 100.0  # stretch scale (eq. 16)
    # Beyond the paper (PC-Dance's own): beat sync's tempo compatibility (beat_sync.tempo_cost, 1 at
    # the warp's rate bound). 10 is lambda4: a unit one rate bound off costs as much as one more
    # centimetre of gap at a cut. Not tuned; the README gives what else was tried, and where.
    tempo: float = 10.0


def embedding_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """D of eq. 12: Euclidean plus cosine distance between rows of a [I, k] and b [N, k], [I, N]."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    euclid = np.sqrt(np.maximum(sq, 0.0))
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    cosine = 1.0 - (a @ b.T) / np.maximum(na[:, None] * nb[None, :], EPS)
    return euclid + cosine


def consistency(music_style, music_rhythm, dance_style, dance_rhythm, w: CostWeights) -> np.ndarray:
    """C_cons of eq. 12 for every song unit and graph node, [I, N]."""
    named = {"music style": music_style, "music rhythm": music_rhythm}
    named.update({"dance style": dance_style, "dance rhythm": dance_rhythm})
    for name, arr in named.items():
        if not np.isfinite(arr).all():
            raise SettingError("embeddings", f"{name} embeddings hold NaN or infinity")
    return w.lambda1 * embedding_distance(music_style, dance_style) + w.lambda2 * embedding_distance(
        music_rhythm, dance_rhythm
    )


def stretch(liveness: np.ndarray, w: CostWeights) -> np.ndarray:
    """C_stre of eq. 16 per node, [N]: beta over the liveness (limb stretch, m)."""
    return w.beta / np.maximum(np.asarray(liveness, dtype=np.float64), 1e-3)


def facing_poses(positions: np.ndarray) -> np.ndarray:
    """Root-relative poses [..., 22, 3] turned so the hip line points along +x (facing +z), flattened [..., 66].

    The heading comes from the hips (left minus right), so any frame can be compared with any pose
    whatever way the dancer faced.
    """
    positions = np.asarray(positions, dtype=np.float64)
    rel = positions - positions[..., :1, :]
    hips = rel[..., 1, :] - rel[..., 2, :]
    yaw = np.arctan2(-hips[..., 2], hips[..., 0])  # rotation about +y that took +x onto the hip line
    unturn = yaw_matrix(-yaw)
    out = np.einsum("...ab,...jb->...ja", unturn, rel)
    return out.reshape(*out.shape[:-2], -1)


def anchor_similarity(anchor_pose: np.ndarray, node_frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S_ap of eq. 11: per node the best cosine similarity over its frames, and that frame.

    ``anchor_pose`` is [22, 3] world positions; ``node_frames`` [N, F, 66] from :func:`facing_poses`.
    """
    a = facing_poses(anchor_pose)
    a = a / max(np.linalg.norm(a), EPS)
    norms = np.maximum(np.linalg.norm(node_frames, axis=-1), EPS)
    sims = (node_frames @ a) / norms
    best = sims.argmax(axis=1)
    return sims[np.arange(len(sims)), best], best
