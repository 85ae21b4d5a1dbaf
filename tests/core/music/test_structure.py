# SPDX-License-Identifier: GPL-3.0-or-later
"""Repetition where the music repeats: a song's repeated section is found, and the dance may come
back there and nowhere else."""

import numpy as np
import pytest

from pcdance_addon.formats.database import mirror_twins
from pcdance_addon.music.decode import FEATURE_SR
from pcdance_addon.music.features import song_frames, unit_features
from pcdance_addon.music.structure import MIN_LAG_UNITS, unit_repeats
from pcdance_addon.synthesis.search.graph import MotionGraph
from pcdance_addon.synthesis.search.viterbi import path_cost, viterbi
from pcdance_addon.synthesis.settings import SearchWeights, SynthesisSettings
from pcdance_addon.synthesis.synthesize import synthesize

UNIT = 2 * FEATURE_SR


def section(kind: int, units: int, rng) -> np.ndarray:
    """``units`` 2-s units of one kind of sound: a chord of its own with a pulse of its own."""
    t = np.arange(units * UNIT) / FEATURE_SR
    chord = sum(np.sin(2 * np.pi * f * t) for f in (220.0 * (kind + 1), 330.0 * (kind + 1), 550.0 + 170 * kind))
    pulse = (np.sin(2 * np.pi * (1.5 + kind) * t) > 0.6).astype(float)
    return 0.2 * chord * (0.3 + pulse) + 0.02 * rng.standard_normal(len(t))


def test_a_repeated_section_is_found_and_nothing_else():
    rng = np.random.default_rng(0)
    a = section(0, 5, rng)
    song = np.concatenate([a, section(1, 5, rng), a, section(2, 5, rng)]).astype(np.float32)
    n = len(song) // UNIT
    logmel, _ = unit_features(song_frames(song, n), n)
    repeats = unit_repeats(logmel)
    first, again = range(0, 5), range(10, 15)
    found = {(int(t), int(s)) for t, s in zip(*np.nonzero(repeats), strict=True)}
    assert found, "the repeated section was not found"
    assert all(t in again and s in first for t, s in found)  # nowhere else
    assert {t for t, _ in found} >= {11, 12, 13}  # the section's inner units, each against its twin
    assert all(repeats[t, t - 10] for t in (11, 12, 13))
    assert not unit_repeats(logmel[:MIN_LAG_UNITS]).any()
    with pytest.raises(ValueError, match="log-mel units have shape"):
        unit_repeats(logmel[:, 0])


def test_the_dance_may_repeat_where_the_music_does_and_nowhere_else(default_db, default_graph):
    """Stand-in embeddings for a song A B A C (8 units each, the second A the first's units again):
    with the music's repeats given, the dance plays its first A's units again in the second A and
    repeats nothing anywhere else; without them it repeats nothing at all."""
    db = default_db
    graph = default_graph
    rng = np.random.default_rng(0)
    dance = db.rhythm.reshape(db.n_units, -1) @ rng.normal(size=(5 * 60, 32))
    picks = rng.choice(db.n_units, 24, replace=False)
    a, b, c = (dance[picks[k * 8 : k * 8 + 8]] for k in range(3))
    music = np.concatenate([a, b, a, c]) + rng.normal(scale=0.01, size=(32, 32))
    repeats = np.zeros((32, 32), dtype=bool)
    repeats[np.arange(16, 24), np.arange(0, 8)] = True
    twins = mirror_twins(db)
    settings = SynthesisSettings(beat_sync=False, theta=0.5)

    def played_before(path):
        material = np.minimum(path, np.where(twins[path] >= 0, twins[path], path))
        return [t for t in range(len(path)) if material[t] in material[:t]]

    free = synthesize(db, graph, music, music, dance, dance, settings=settings, music_repeats=repeats).path
    again = played_before(free)
    assert again and all(16 <= t < 24 for t in again)  # 1 unit of the first A comes back, in the second
    strict = synthesize(db, graph, music, music, dance, dance, settings=settings).path
    assert not played_before(strict)


def test_a_chorus_brings_back_the_cheap_ring_it_was_danced_on():
    """A free 8-unit ring in a graph of dearer units, a 24-unit song whose units 16-23 repeat 0-7:
    the song-wide count lets the ring be danced once, and the chorus brings it back."""
    n, ring = 40, 8
    pairs = {(i, (i + 1) % ring) for i in range(ring)} | {(i, j) for i in range(n) for j in range(n) if i != j}
    pairs = sorted(pairs, key=lambda e: (e[1], e[0]))
    src, dst = np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])
    free_edge = np.array([b == (a + 1) % ring and a < ring and b < ring for a, b in pairs])
    graph = MotionGraph(n, src, dst, np.where(free_edge, 0.0, 10.0), free_edge)
    node_cost = np.tile(np.r_[np.zeros(ring), np.full(n - ring, 30.0)], (24, 1))
    still = np.zeros((n, 2)), np.zeros(n)
    repeats = np.zeros((24, 24), dtype=bool)
    repeats[np.arange(16, 24), np.arange(0, 8)] = True
    weights = SearchWeights(alpha=100.0)
    chorus = viterbi(graph, node_cost, *still, weights, music_repeats=repeats)
    assert (chorus.path[:8] < ring).all() and (chorus.path[8:16] >= ring).all()
    assert np.array_equal(chorus.path[16:], chorus.path[:8])  # the first section's dance, again
    assert chorus.step_costs["repetition"][16:].sum() == 0.0
    exact = path_cost(graph, chorus.path, node_cost, *still, weights, music_repeats=repeats)[0]
    assert chorus.cost == pytest.approx(exact)
    plain = viterbi(graph, node_cost, *still, weights)
    assert np.bincount(plain.path, minlength=ring)[:ring].max() == 1  # without the repeat: once round
