# SPDX-License-Identifier: GPL-3.0-or-later
"""The per-(unit, node) terms of eq. 17: consistency (eq. 12), limb stretch (eq. 16), anchors (eq. 11).

The path-dependent terms (transition, range, repetition) live in :mod:`search`.

A departure from the paper: the synthesis divides every term that has a unit of its own (the two
embedding distances of eq. 12, the stretch of eq. 16, the transition gap of eq. 13, the range of
eq. 14) by its spread before the lambdas weigh it (:func:`spread`; node terms also start from their
lowest value, :func:`in_spreads`), so that lambda1 = 1 against
lambda2 = 10 means what it says. Without that, the stretch term moved the node cost four times as
much as the consistency term on the demo song, and 32 of 347 units passed theta. The anchor term
(a cosine distance), the repetition count and beat sync's tempo term (in rate bounds) are already
unitless and are used as they are. beta scales the stretch before its spread is taken out, so it
cancels; it stays for eq. 16's form.
"""

import numpy as np

from ..errors import SettingError
from ..motion.rotation import yaw_matrix
from ..music.features import fractional_ranks
from .settings import CostWeights

EPS = 1e-9


def embedding_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """D of eq. 12: Euclidean plus cosine distance between rows of a [I, k] and b [N, k], [I, N]."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    euclid = np.sqrt(np.maximum(sq, 0.0))
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    cosine = 1.0 - (a @ b.T) / np.maximum(na[:, None] * nb[None, :], EPS)
    return euclid + cosine


def spread(values: np.ndarray) -> float:
    """The standard deviation of the finite values, or 1 where there is none (a constant term)."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    sd = float(finite.std()) if finite.size else 0.0
    return sd if sd > 1e-12 else 1.0


def consistency_distances(music_style, music_rhythm, dance_style, dance_rhythm) -> tuple[np.ndarray, np.ndarray]:
    """D_s and D_r of eq. 12 for every song unit and graph node, each [I, N]."""
    named = {"music style": music_style, "music rhythm": music_rhythm}
    named.update({"dance style": dance_style, "dance rhythm": dance_rhythm})
    for name, arr in named.items():
        if not np.isfinite(arr).all():
            raise SettingError("embeddings", f"{name} embeddings hold NaN or infinity")
    return embedding_distance(music_style, dance_style), embedding_distance(music_rhythm, dance_rhythm)


def in_spreads(values: np.ndarray) -> np.ndarray:
    """A node term measured from its lowest value in units of its spread. The offset changes no
    choice (every path has one node per step); taking it out lets the shares of the total cost
    show what moved the choice rather than a constant."""
    values = np.asarray(values, dtype=np.float64)
    finite = values[np.isfinite(values)]
    return (values - (finite.min() if finite.size else 0.0)) / spread(values)


def consistency(style_distance: np.ndarray, rhythm_distance: np.ndarray, w: CostWeights) -> np.ndarray:
    """C_cons of eq. 12 from D_s and D_r, each in spreads first (:func:`in_spreads`), [I, N]."""
    return w.lambda1 * in_spreads(style_distance) + w.lambda2 * in_spreads(rhythm_distance)


def stretch(liveness: np.ndarray, w: CostWeights) -> np.ndarray:
    """C_stre of eq. 16 per node, [N]: beta over the liveness (limb stretch, m), in spreads."""
    return in_spreads(w.beta / np.maximum(np.asarray(liveness, dtype=np.float64), 1e-3))


def energy(music_intensity: np.ndarray, motion_intensity: np.ndarray) -> np.ndarray:
    """The energy term [I, N] (PC-Dance's own, not the paper's), in spreads (:func:`in_spreads`):
    how far apart a song unit's loudness rank (``music_intensity``, music.features.unit_intensity)
    and a unit's motion intensity rank among the ``motion_intensity`` [N] given (the search's
    nodes) are. Ranks against ranks: the loudest passage asks for the liveliest material the search
    can use and the quietest for the calmest, so the dance moves as much as its material over the
    song, whatever the song's loudness or the database's speeds."""
    music = np.asarray(music_intensity, dtype=np.float64)
    if music.ndim != 1 or not np.isfinite(music).all() or music.min(initial=0) < 0 or music.max(initial=0) > 1:
        raise SettingError("music intensity", "must be one rank in [0, 1] per song unit")
    motion = np.asarray(motion_intensity, dtype=np.float64)
    if not np.isfinite(motion).all():
        raise SettingError("motion intensity", "the database's unit intensities hold NaN or infinity")
    return in_spreads(np.abs(music[:, None] - fractional_ranks(motion)[None, :]))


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
