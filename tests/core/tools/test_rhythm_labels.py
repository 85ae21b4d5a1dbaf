# SPDX-License-Identifier: GPL-3.0-or-later
"""tools/data/rhythm_labels.py: the rhythm labels' centroids, seeded and stored."""

import numpy as np
import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.music.beats import BEAT_FEATURE_DIM
from tools.data.rhythm_labels import assign_labels, fit_centroids, load_centroids, save_centroids


def test_rhythm_labels_seeded_and_stored(tmp_path):
    rng = np.random.default_rng(1)
    centres = rng.normal(size=(13, BEAT_FEATURE_DIM)) * 5
    features = np.concatenate([c + 0.1 * rng.normal(size=(20, BEAT_FEATURE_DIM)) for c in centres])
    c1, c2 = fit_centroids(features, seed=3), fit_centroids(features, seed=3)
    assert np.array_equal(c1, c2) and c1.shape == (13, BEAT_FEATURE_DIM)
    labels = assign_labels(features, c1)
    assert len(set(labels)) == 13
    assert all(len(set(labels[k * 20 : (k + 1) * 20])) == 1 for k in range(13))
    save_centroids(tmp_path / "c.npz", c1, "test")
    assert np.array_equal(load_centroids(tmp_path / "c.npz"), c1)
    np.savez(tmp_path / "bad.npz", centroids=np.zeros((13, 5)))
    with pytest.raises(InputFileError, match="expected"):
        load_centroids(tmp_path / "bad.npz")
    with pytest.raises(InputFileError, match="not found"):
        load_centroids(tmp_path / "none.npz")
