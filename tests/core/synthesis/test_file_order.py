# SPDX-License-Identifier: GPL-3.0-or-later
"""The dance depends on the motion in the database, not on the order its files were read in."""

import copy

import numpy as np

from pcdance_addon.formats.database import UNIT_ARRAYS, save_database
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.settings import SynthesisSettings
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


def _shuffled_sources(db, seed: int):
    """The same database with its sources (and their units, in order) in a random order."""
    order = np.random.default_rng(seed).permutation(len(db.sources))
    units = np.concatenate([np.flatnonzero(db.source_index == s) for s in order])
    out = copy.copy(db)
    for name in UNIT_ARRAYS:
        setattr(out, name, getattr(db, name)[units])
    out.style_embedding, out.rhythm_embedding = db.style_embedding[units], db.rhythm_embedding[units]
    new_source = np.empty(len(order), dtype=np.int64)
    new_source[order] = np.arange(len(order))
    out.source_index = new_source[db.source_index[units]]
    out.sources = [db.sources[s] for s in order]
    return out


def test_shuffled_sources_give_the_same_dance(default_db, tmp_path):
    db = default_db
    shuffled = _shuffled_sources(db, seed=5)
    assert not np.array_equal(shuffled.source_index, db.source_index)
    path = save_database(shuffled, tmp_path / "shuffled.npz")
    for seed in (0, 1):
        settings = SynthesisSettings(seed=seed)
        a, _ = generate(SONG, settings=settings)
        b, _ = generate(SONG, path, settings=settings)
        # The same units, by content, in the same order, and so the same motion.
        assert np.array_equal(db.positions[a.result.path], shuffled.positions[b.result.path])
        assert np.abs(a.result.motion.positions() - b.result.motion.positions()).max() < 1e-9
