# SPDX-License-Identifier: GPL-3.0-or-later
"""The synthesis core on the shipped database, with stand-in embeddings (the encoders are a later stage)."""

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.synthesis.anchors import Anchor
from pcdance_addon.synthesis.compose import unit_rotations
from pcdance_addon.synthesis.costs import embedding_distance, facing_poses
from pcdance_addon.synthesis.search.graph import adaptive_nodes, general_set, subgraph
from pcdance_addon.synthesis.settings import CostWeights, SynthesisSettings
from pcdance_addon.synthesis.synthesize import synthesize


@pytest.fixture(scope="module")
def setup(default_db, default_graph):
    db = default_db
    graph = default_graph
    rng = np.random.default_rng(0)
    # Stand-in dance embeddings: a fixed random projection of each unit's rhythm curves.
    proj = rng.normal(size=(5 * 60, 32))
    dance = db.rhythm.reshape(db.n_units, -1) @ proj
    music = dance[rng.choice(db.n_units, 10)] + rng.normal(scale=0.1, size=(10, 32))
    return db, graph, dance, music


def test_embedding_distance_known_values():
    a = np.array([[1.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0]])
    assert np.allclose(embedding_distance(a, b), [[0.0, np.sqrt(5) + 1.0, 2.0 + 2.0]])


def test_facing_poses_ignore_heading_and_place():
    from pcdance_addon.motion.rotation import yaw_matrix
    from pcdance_addon.motion.skeleton import forward_kinematics

    rng = np.random.default_rng(2)
    rot = np.broadcast_to(np.eye(3), (1, 22, 3, 3)).copy()
    rot[0, 4] = yaw_matrix(0.7) @ rot[0, 4]
    pose = forward_kinematics(rot, np.zeros((1, 3)))[0]
    moved = pose @ yaw_matrix(1.9).T + rng.normal(size=3)
    assert np.allclose(facing_poses(pose), facing_poses(moved), atol=1e-9)


def test_dance_is_as_long_as_the_song_and_follows_the_graph(setup):
    db, graph, dance, music = setup
    result = synthesize(db, graph, music, music, dance, dance)
    assert len(result.path) == 10 and result.motion.n_frames == 600
    edges = set(zip(graph.src.tolist(), graph.dst.tolist(), strict=True))
    assert all((int(a), int(b)) in edges for a, b in zip(result.path[:-1], result.path[1:], strict=True))
    assert 0 < result.kept_nodes <= db.n_units and result.kept_edges > 0
    assert np.isfinite(result.motion.positions()).all()
    assert set(result.terms) == {"transition", "node", "range", "repetition"}
    # Deterministic: the same inputs give the same dance.
    again = synthesize(db, graph, music, music, dance, dance)
    assert np.array_equal(again.path, result.path)


def test_anchor_is_hit_exactly(setup):
    db, graph, dance, music = setup
    pose = unit_rotations(db, 123)[30]
    result = synthesize(db, graph, music, music, dance, dance, anchors=[Anchor(7.0, pose)])
    ((before, after),) = result.anchor_error_cm
    assert after < 1e-6 and before >= after
    print(f"anchor error at its frame: {before:.2f} cm before the blend, {after:.2e} cm after")


def test_the_anchor_term_steers_the_search(setup):
    db, graph, dance, music = setup
    pose = unit_rotations(db, 200)[10]
    settings = SynthesisSettings(cost=CostWeights(lambda9=1e6))
    result = synthesize(db, graph, music, music, dance, dance, anchors=[Anchor(4.5, pose)], settings=settings)
    before, _ = result.anchor_error_cm[0]
    plain = synthesize(db, graph, music, music, dance, dance)
    from pcdance_addon.synthesis.anchors import anchor_error_cm
    from pcdance_addon.synthesis.compose import compose

    plain_error = anchor_error_cm(compose(db, plain.path).motion, 135, Anchor(4.5, pose))
    assert before < plain_error


def test_adaptive_graph_keeps_a_connected_core(setup):
    db, graph, dance, music = setup
    general = general_set(graph, 0.1)
    assert general.sum() == int(np.ceil(0.1 * db.n_units))
    nothing_similar = adaptive_nodes(graph, np.zeros(db.n_units), 0.95, general)
    assert 2 <= nothing_similar.sum() <= general.sum()
    sub, _ = subgraph(graph, nothing_similar)
    assert (np.bincount(sub.src, minlength=sub.n_nodes) > 0).all()  # every kept node can be left
    everything = adaptive_nodes(graph, np.ones(db.n_units), 0.95, general)
    assert everything.sum() >= nothing_similar.sum()


def test_bad_inputs(setup):
    db, graph, dance, music = setup
    with pytest.raises(SettingError, match="outside the song"):
        synthesize(db, graph, music, music, dance, dance, anchors=[Anchor(25.0, np.tile(np.eye(3), (22, 1, 1)))])
    with pytest.raises(SettingError, match="outside the song"):
        synthesize(db, graph, music, music, dance, dance, anchors=[Anchor(-1.0, np.tile(np.eye(3), (22, 1, 1)))])
    bad = music.copy()
    bad[3, 5] = np.nan
    with pytest.raises(SettingError, match="NaN"):
        synthesize(db, graph, bad, music, dance, dance)
    with pytest.raises(SettingError, match="no units"):
        synthesize(db, graph, music[:0], music[:0], dance, dance)
    for weights in (CostWeights(beta=np.inf), CostWeights(lambda1=-1.0), CostWeights(tempo=np.nan)):
        with pytest.raises(SettingError, match="must be finite and zero or positive"):
            synthesize(db, graph, music, music, dance, dance, settings=SynthesisSettings(cost=weights))
    for variation in (-0.1, 2.5, np.nan):
        with pytest.raises(SettingError, match="variation"):
            synthesize(db, graph, music, music, dance, dance, settings=SynthesisSettings(seed=1, variation=variation))


def test_feet_slide_no_more_at_cuts_than_inside_units(setup):
    """The cut smoothing adds no sliding of its own (without the foot lock, which hides it), and the
    lock then takes most of what there is away, near cuts as inside units."""
    db, graph, dance, _ = setup
    rng = np.random.default_rng(5)
    music = dance[rng.choice(db.n_units, 30)] + rng.normal(scale=0.1, size=(30, 32))
    result = synthesize(db, graph, music, music, dance, dance, settings=SynthesisSettings(foot_lock=False))
    assert len(result.cuts) > 10
    sk = result.skating
    print(f"foot sliding: {sk['near_cuts']:.3f} m/s near cuts, {sk['inside_units']:.3f} m/s inside units")
    assert 0.0 < sk["inside_units"] < 0.5
    assert sk["near_cuts"] <= 1.25 * sk["inside_units"]
    held = synthesize(db, graph, music, music, dance, dance).skating
    assert held["near_cuts"] < 0.5 * sk["near_cuts"] and held["inside_units"] < 0.5 * sk["inside_units"]


def test_foot_skating_of_planted_and_sliding_feet():
    from pcdance_addon.motion.features import foot_skating
    from pcdance_addon.motion.skeleton import forward_kinematics

    rest = forward_kinematics(np.broadcast_to(np.eye(3), (40, 22, 3, 3)), np.zeros((40, 3)))
    rest[..., 1] -= rest[..., 1].min()  # toes on the floor
    assert np.allclose(foot_skating(rest, 30.0), 0.0)
    sliding = rest.copy()
    sliding[..., 0] += np.arange(40)[:, None] * 0.005  # the whole body glides at 0.15 m/s
    assert np.allclose(foot_skating(sliding, 30.0), 2 * 0.15 * (1 - 0.15 / 0.6), atol=1e-6)
