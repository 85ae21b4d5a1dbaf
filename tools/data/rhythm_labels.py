# SPDX-License-Identifier: GPL-3.0-or-later
"""Rhythm pseudo-labels (paper eq. 6-9): K-means with P = 13 over the training units' beat features.

The centroids are fitted once on the training set (seeded) and stored with the models; new units
get the label of their nearest centroid.
"""

from pathlib import Path

import numpy as np

from pcdance_addon.errors import InputFileError
from pcdance_addon.music.beats import BEAT_FEATURE_DIM

N_LABELS = 13


def fit_centroids(features: np.ndarray, n_labels: int = N_LABELS, seed: int = 0) -> np.ndarray:
    """K-means centroids [P, D] of beat features [N, D] (scikit-learn, ``n_init`` 10, seeded)."""
    from sklearn.cluster import KMeans

    features = np.asarray(features, dtype=np.float64)
    if len(features) < n_labels:
        raise ValueError(f"{len(features)} units cannot make {n_labels} clusters")
    km = KMeans(n_clusters=n_labels, n_init=10, random_state=seed).fit(features)
    return km.cluster_centers_.astype(np.float32)


def assign_labels(features: np.ndarray, centroids: np.ndarray) -> np.ndarray:
    """Index of the nearest centroid for each unit, [N] int."""
    d = ((np.asarray(features)[:, None, :] - centroids[None]) ** 2).sum(-1)
    return d.argmin(axis=1)


def save_centroids(path, centroids: np.ndarray, info: str) -> None:
    np.savez(path, centroids=centroids, feature_dim=np.array(centroids.shape[1]), info=np.array(info))


def load_centroids(path) -> np.ndarray:
    path = Path(path)
    if not path.exists():
        raise InputFileError(path, "rhythm centroid file not found (run make models)")
    try:
        with np.load(path) as data:
            centroids = data["centroids"]
    except (OSError, ValueError, KeyError) as exc:
        raise InputFileError(path, f"not a rhythm centroid file ({exc})") from None
    if centroids.ndim != 2 or centroids.shape[1] != BEAT_FEATURE_DIM:
        raise InputFileError(path, f"centroids of shape {centroids.shape}, expected [P, {BEAT_FEATURE_DIM}]")
    return centroids
