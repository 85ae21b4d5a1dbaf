# SPDX-License-Identifier: GPL-3.0-or-later
"""The Viterbi search against exhaustive search on graphs small enough to enumerate."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from pcdance_addon.synthesis.search.graph import MotionGraph, build_graph
from pcdance_addon.synthesis.search.viterbi import STATES_PER_NODE, path_cost, viterbi
from pcdance_addon.synthesis.settings import SearchWeights


def random_graph(rng, n_nodes, density):
    pairs = [(i, j) for i in range(n_nodes) for j in range(n_nodes) if i != j and rng.random() < density]
    pairs += [(i, (i + 1) % n_nodes) for i in range(n_nodes)]  # a ring keeps every length reachable
    pairs = sorted(set(pairs), key=lambda e: (e[1], e[0]))
    src = np.array([a for a, _ in pairs])
    dst = np.array([b for _, b in pairs])
    return MotionGraph(n_nodes, src, dst, rng.uniform(0, 20, len(pairs)), np.zeros(len(pairs), bool))


def exhaustive(graph, node_cost, displacement, turn, weights):
    edges = set(zip(graph.src.tolist(), graph.dst.tolist(), strict=True))
    best = (np.inf, None)
    for path in itertools.product(range(graph.n_nodes), repeat=len(node_cost)):
        if all((a, b) in edges for a, b in itertools.pairwise(path)):
            cost, _ = path_cost(graph, np.array(path), node_cost, displacement, turn, weights)
            best = min(best, (cost, path), key=lambda x: x[0])
    return best


def case(seed, n_nodes=5, steps=5):
    rng = np.random.default_rng(seed)
    graph = random_graph(rng, n_nodes, 0.5)
    node_cost = rng.uniform(0, 50, (steps, n_nodes))
    displacement = rng.normal(0, 1.0, (n_nodes, 2))
    turn = rng.uniform(-np.pi, np.pi, n_nodes)
    return graph, node_cost, displacement, turn


@pytest.mark.parametrize("seed", range(8))
def test_exact_when_the_cost_is_first_order(seed):
    graph, node_cost, disp, turn = case(seed)
    weights = SearchWeights(lambda6=0.0, lambda7=0.0)
    result = viterbi(graph, node_cost, disp, turn, weights)
    best_cost, _ = exhaustive(graph, node_cost, disp, turn, weights)
    assert result.cost == pytest.approx(best_cost)


def test_gap_to_the_exact_optimum_with_path_terms_is_small():
    gaps = []
    for seed in range(30):
        graph, node_cost, disp, turn = case(100 + seed)
        weights = SearchWeights(lambda6=10.0, lambda7=1.0, alpha=20.0, window=3)
        result = viterbi(graph, node_cost, disp, turn, weights)
        best_cost, _ = exhaustive(graph, node_cost, disp, turn, weights)
        assert result.cost >= best_cost - 1e-9  # never better than the optimum: the cost is recomputed
        gaps.append(result.cost / best_cost - 1.0)
    gaps = np.array(gaps)
    print(f"relative gap to the exact optimum: mean {gaps.mean():.3%}, max {gaps.max():.3%}")
    assert np.mean(gaps == 0) >= 0.5
    assert gaps.mean() < 0.05 and gaps.max() < 0.25


def gaps_at_the_paper_weights(states_per_node):
    gaps = []
    for seed in range(30):
        graph, node_cost, disp, turn = case(100 + seed)
        result = viterbi(graph, node_cost, disp, turn, states_per_node=states_per_node)
        best_cost, _ = exhaustive(graph, node_cost, disp, turn, SearchWeights())
        assert result.cost >= best_cost - 1e-9
        gaps.append(result.cost / best_cost - 1.0)
    return np.array(gaps)


def test_gap_at_the_shipped_weights_meets_the_same_thresholds():
    """At the paper's weights, with the shipped number of states per node. Measured 2026-12-15: exact
    in all 30 cases with 4 states; with 1 (the plain Viterbi shipped before) 50 % exact, mean 5.3 %,
    worst 34.6 %, which broke these thresholds."""
    gaps = gaps_at_the_paper_weights(STATES_PER_NODE)
    print(f"{STATES_PER_NODE} states: exact {np.mean(gaps == 0):.0%}, mean {gaps.mean():.3%}, max {gaps.max():.3%}")
    assert np.mean(gaps == 0) >= 0.5 and gaps.mean() < 0.05 and gaps.max() < 0.25


def test_the_shipped_states_per_node_are_the_fewest_exact_on_every_test_graph():
    """What search.py says of STATES_PER_NODE: exact on all 30 enumerable graphs at the paper's weights,
    and one fewer is not (measured 2026-12-21: 3 states 93 % exact, worst 13.0 %). Planted defect this
    catches: STATES_PER_NODE = 3, which the thresholds above let through."""
    assert gaps_at_the_paper_weights(STATES_PER_NODE).max() < 1e-12
    assert gaps_at_the_paper_weights(STATES_PER_NODE - 1).max() > 1e-3


def test_more_states_per_node_close_the_gap():
    """What the wider state buys: one state per node fails the thresholds above, more never do worse
    on average here, and the search is never below the optimum (its cost is recomputed)."""
    one, two, shipped = (gaps_at_the_paper_weights(k) for k in (1, 2, STATES_PER_NODE))
    assert not (np.mean(one == 0) >= 0.5 and one.mean() < 0.05 and one.max() < 0.25)
    assert one.mean() > two.mean() > shipped.mean() or shipped.mean() == 0 < two.mean() < one.mean()
    with pytest.raises(ValueError, match="at least one path state"):
        viterbi(*case(1), states_per_node=0)


def test_unreachable_length_is_a_clear_error():
    graph = MotionGraph(3, np.array([0]), np.array([1]), np.array([1.0]), np.array([False]))
    with pytest.raises(ValueError, match="no path of the song's length"):
        viterbi(graph, np.zeros((3, 3)), np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(ValueError, match="no units"):
        viterbi(graph, np.zeros((0, 3)), np.zeros((3, 2)), np.zeros(3))


def test_graph_of_the_default_database(default_db):

    db = default_db
    graph = build_graph(db, delta=20.0)
    assert graph.natural.sum() == int((db.clip_index[1:] == db.clip_index[:-1]).sum())
    assert (graph.gap[~graph.natural] <= 20.0).all()
    assert (np.diff(graph.dst) >= 0).all()  # sorted by destination for the segment reduction
    assert (graph.src != graph.dst).all()
    # Natural edges (one frame apart in the source) have small gaps.
    assert np.median(graph.gap[graph.natural]) < 6.0
    # Blocked construction gives the same edges as one block.
    from pcdance_addon.synthesis.search import graph as motion_graph

    small = motion_graph.BLOCK_ROWS
    try:
        motion_graph.BLOCK_ROWS = 37
        again = build_graph(db, delta=20.0)
    finally:
        motion_graph.BLOCK_ROWS = small
    assert np.array_equal(again.src, graph.src) and np.array_equal(again.dst, graph.dst)


def test_alternatives_are_distinct_and_start_with_the_best():
    from pcdance_addon.synthesis.search.viterbi import alternatives

    graph, node_cost, disp, turn = case(7, n_nodes=6, steps=6)
    best = viterbi(graph, node_cost, disp, turn)
    alts = alternatives(graph, node_cost, disp, turn, k=3)
    assert len(alts) == 3
    assert np.array_equal(alts[0].path, best.path)
    paths = {tuple(a.path.tolist()) for a in alts}
    assert len(paths) == 3
    # The search is approximate beyond the first-order terms, so a penalised re-search could in
    # principle find a path a little cheaper than the first (see the gap test): within 25 % either way.
    assert all(abs(a.cost / best.cost - 1.0) < 0.25 for a in alts)
    with pytest.raises(ValueError, match="at least 1"):
        alternatives(graph, node_cost, disp, turn, k=0)


def test_graph_cache_round_trips(default_db, tmp_path):
    from pcdance_addon.synthesis.search.graph import cached_graph

    db = default_db
    first = cached_graph(db, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    second = cached_graph(db, cache_dir=tmp_path)
    for name in ("src", "dst", "gap", "natural"):
        assert np.array_equal(getattr(first, name), getattr(second, name))
    cached_graph(db, delta=10.0, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 2


def test_the_graph_cache_stays_in_its_bound_dropping_the_least_recently_used(default_db, tmp_path, monkeypatch):
    import time

    from pcdance_addon.synthesis.search import graph as graph_module

    db = default_db
    sizes = {}
    for delta in (20.0, 15.0):  # the graphs' sizes, measured in a folder of their own
        graph_module.cached_graph(db, delta=delta, cache_dir=tmp_path / "sizes")
    for path in (tmp_path / "sizes").glob("*.npz"):
        sizes[path.name.split("_")[1]] = path.stat().st_size
    # Room for the delta-20 and delta-15 graphs, not for a third.
    monkeypatch.setattr(graph_module, "GRAPH_CACHE_BYTES", sizes["d20"] + sizes["d15"] + 1)
    graph_module.cached_graph(db, delta=20.0, cache_dir=tmp_path)
    (first,) = tmp_path.glob("*.npz")
    time.sleep(0.02)
    graph_module.cached_graph(db, delta=10.0, cache_dir=tmp_path)
    time.sleep(0.02)
    graph_module.cached_graph(db, delta=20.0, cache_dir=tmp_path)  # used again: now the most recent
    time.sleep(0.02)
    graph_module.cached_graph(db, delta=15.0, cache_dir=tmp_path)
    kept = sorted(p.name.split("_")[1] for p in tmp_path.glob("*.npz"))
    assert kept == ["d15", "d20"]  # delta 10, the least recently used, went
    (tmp_path / first.name).write_bytes(b"damaged")  # a damaged cache file is rebuilt, not an error
    again = graph_module.cached_graph(db, delta=20.0, cache_dir=tmp_path)
    assert again.n_nodes == db.n_units and (tmp_path / first.name).stat().st_size > 100


@pytest.mark.parametrize(
    "fault", ["damaged", "truncated", "older format", "other code", "edge out of range", "other database"]
)
def test_an_unusable_cached_graph_is_built_again_with_one_line_saying_so(default_db, tmp_path, caplog, fault):
    from pcdance_addon.synthesis.search import graph as graph_module

    db = default_db
    built = graph_module.cached_graph(db, cache_dir=tmp_path)
    (path,) = tmp_path.glob("*.npz")
    with np.load(path) as data:
        arrays = dict(data)
    if fault == "damaged":
        path.write_bytes(b"not a graph")
    elif fault == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        if fault == "older format":
            arrays["format"] = graph_module.GRAPH_FORMAT - 1
        elif fault == "other code":  # a file named for this code but built by another (renamed by hand)
            arrays["code"] = np.array("0123456789ab")
        elif fault == "edge out of range":
            arrays["dst"] = arrays["dst"].copy()
            arrays["dst"][0] = db.n_units
        else:
            arrays["n_nodes"] = db.n_units + 1
        with open(path, "wb") as handle:
            np.savez(handle, **arrays)
    with caplog.at_level("WARNING"):
        again = graph_module.cached_graph(db, cache_dir=tmp_path)
    lines = [r.getMessage() for r in caplog.records if "cached motion graph" in r.getMessage()]
    assert len(lines) == 1 and str(path) in lines[0] and "building it again" in lines[0]
    for name in ("src", "dst", "gap", "natural"):
        assert np.array_equal(getattr(again, name), getattr(built, name))
    caplog.clear()
    with caplog.at_level("WARNING"):
        graph_module.cached_graph(db, cache_dir=tmp_path)  # the file written over it is used as it is
    assert not caplog.records


def test_a_graph_cached_by_older_code_is_built_again(default_db, tmp_path, monkeypatch):
    """The graph's code version is the add-on's version and graph.py's source: one changed byte of
    either gives another version, and a graph cached under another version is not used."""
    from pcdance_addon.synthesis.search import graph as graph_module

    source = Path(graph_module.__file__)
    edited = tmp_path / "graph.py"
    edited.write_text(source.read_text().replace("GRAPH_FORMAT = 2", "GRAPH_FORMAT = 2  # edited"))
    assert graph_module.graph_code_version(edited) != graph_module.graph_code_version()
    monkeypatch.setattr("pcdance_addon.__version__", "0.0.9")
    graph_module.graph_code_version.cache_clear()
    older = graph_module.graph_code_version()
    monkeypatch.undo()
    graph_module.graph_code_version.cache_clear()
    assert older != graph_module.graph_code_version()
    db = default_db
    monkeypatch.setattr(graph_module, "graph_code_version", lambda: older)
    graph_module.cached_graph(db, cache_dir=tmp_path / "cache")
    monkeypatch.undo()
    built = []
    real_build = graph_module.build_graph
    monkeypatch.setattr(graph_module, "build_graph", lambda *a: built.append(1) or real_build(*a))
    graph_module.cached_graph(db, cache_dir=tmp_path / "cache")
    assert built == [1] and len(list((tmp_path / "cache").glob("*.npz"))) == 2
    graph_module.cached_graph(db, cache_dir=tmp_path / "cache")
    assert built == [1]  # this code's graph, once cached, is used


@pytest.mark.parametrize("states", [1, STATES_PER_NODE])
@pytest.mark.parametrize("seed", range(6))
def test_the_pruning_changes_nothing(seed, states):
    """The pruned search against the same search with every candidate given the full step cost, at
    the shipped (the paper's) weights, on random graphs large enough that most edges are pruned.
    Seeds 3 to 5 use whole-number costs and gaps, so that ties are common."""
    rng = np.random.default_rng(seed)
    n_nodes = 60
    graph = random_graph(rng, n_nodes, 0.3)
    node_cost = rng.uniform(0, 50, (12, n_nodes))
    disp = rng.normal(0, 1.0, (n_nodes, 2))
    turn = rng.uniform(-np.pi, np.pi, n_nodes)
    if seed >= 3:
        graph.gap[:] = np.round(graph.gap)
        node_cost = np.round(node_cost)
    pruned = viterbi(graph, node_cost, disp, turn, states_per_node=states)
    full = viterbi(graph, node_cost, disp, turn, prune=False, states_per_node=states)
    assert np.array_equal(pruned.path, full.path) and pruned.cost == pytest.approx(full.cost)


@pytest.mark.parametrize("window", [1, 8])
def test_prefetch_hints_and_unreached_nodes_change_nothing(monkeypatch, window):
    """The prefetch hints run only on graphs far larger than a test's (search_kernel.HINT_BYTES), so
    here they are forced on and compared with the unpruned search. Two nodes have no incoming edge:
    a path may start on them and never reach them again."""
    from pcdance_addon.synthesis.search import kernel as search_kernel

    rng = np.random.default_rng(21)
    graph = random_graph(rng, 50, 0.3)
    keep = (graph.dst != 7) & (graph.dst != 30)
    graph = MotionGraph(50, graph.src[keep], graph.dst[keep], graph.gap[keep], graph.natural[keep])
    node_cost = rng.uniform(0, 50, (12, 50))
    node_cost[0, [7, 30]] = -100.0  # so that the best path starts on one of them
    disp, turn = rng.normal(0, 1.0, (50, 2)), rng.uniform(-np.pi, np.pi, 50)
    weights = SearchWeights(window=window)
    full = viterbi(graph, node_cost, disp, turn, weights, prune=False)
    monkeypatch.setattr(search_kernel, "HINT_BYTES", 0)
    hinted = viterbi(graph, node_cost, disp, turn, weights)
    assert np.array_equal(hinted.path, full.path) and hinted.cost == pytest.approx(full.cost)
    assert hinted.path[0] in (7, 30) and not np.isin(hinted.path[1:], [7, 30]).any()


def test_the_search_does_not_depend_on_the_edge_order():
    """Equal costs go by the candidate's number, not by the order the kernel meets the edges in."""
    rng = np.random.default_rng(11)
    graph = random_graph(rng, 40, 0.3)
    graph.gap[:] = np.round(graph.gap / 5) * 5  # many equal gaps
    node_cost = np.round(rng.uniform(0, 10, (10, 40)))
    disp, turn = np.zeros((40, 2)), np.zeros(40)
    first = viterbi(graph, node_cost, disp, turn)
    order = np.lexsort((rng.random(graph.n_edges), graph.dst))  # sources shuffled within each node
    shuffled = MotionGraph(40, graph.src[order], graph.dst[order], graph.gap[order], graph.natural[order])
    again = viterbi(shuffled, node_cost, disp, turn)
    assert np.array_equal(first.path, again.path)


def _cheap_cycle_graph(n_nodes=100, cycle=10):
    """A free 10-unit ring (no gap, no node cost) inside a dense graph of dearer units."""
    pairs = {(i, (i + 1) % cycle) for i in range(cycle)}
    pairs |= {(i, j) for i in range(n_nodes) for j in range(n_nodes) if i != j}
    pairs = sorted(pairs, key=lambda e: (e[1], e[0]))
    src = np.array([a for a, _ in pairs])
    dst = np.array([b for _, b in pairs])
    ring = np.array([b == (a + 1) % cycle and a < cycle and b < cycle for a, b in pairs])
    graph = MotionGraph(n_nodes, src, dst, np.where(ring, 0.0, 10.0), ring)
    node_cost = np.full(n_nodes, 5.0)
    node_cost[:cycle] = 0.0
    return graph, node_cost


def test_the_song_wide_count_does_not_go_round_a_cheap_cycle_twice():
    """90 units (a 3-minute song): with the paper's term alone (a window of 8) the free 10-unit ring
    is gone round again and again (a loop longer than the window costs nothing); with the shipped
    song-wide count, or the whole song as the window, no unit comes back."""
    graph, cost = _cheap_cycle_graph()
    steps = 90
    node_cost = np.tile(cost, (steps, 1))
    still = np.zeros((graph.n_nodes, 2)), np.zeros(graph.n_nodes)
    looping = viterbi(graph, node_cost, *still, SearchWeights(song_repeat=0.0))
    assert np.bincount(looping.path, minlength=10)[:10].min() >= 2  # round the ring at least twice
    for weights in (SearchWeights(), SearchWeights(window=0), SearchWeights(window=0, song_repeat=0.0)):
        whole = viterbi(graph, node_cost, *still, weights)
        assert np.bincount(whole.path).max() == 1 and whole.exact_repetition and whole.looked_back == steps - 1
        assert whole.cost == pytest.approx(path_cost(graph, whole.path, node_cost, *still, weights)[0])
        assert whole.step_costs["repetition"].sum() == 0.0


def test_the_song_wide_count_is_the_same_from_histories_or_counts_and_says_when_it_is_cut(monkeypatch):
    """One search three ways: each state's whole path (its window and the older path), per-node
    counts, and, with the memory allowed cut down, the last 12 units only (then an approximation,
    reported)."""
    from pcdance_addon.synthesis.search import viterbi as search

    rng = np.random.default_rng(5)
    n = 300
    graph = random_graph(rng, n, 0.03)
    steps = 60
    node_cost = rng.uniform(20, 40, (steps, n))
    node_cost[:, :15] = rng.uniform(0, 2, (steps, 15))  # 15 cheap units: worth playing again
    travel, turn = rng.normal(0, 0.3, (n, 2)), rng.uniform(-1, 1, n)
    weights = SearchWeights(alpha=5.0)
    twin = np.r_[np.arange(5, 10), np.arange(0, 5), np.full(n - 10, -1)]  # cheap units 0-4 mirror 5-9
    plan = search.repetition_plan(weights, steps, n, search.STATES_PER_NODE)
    assert not plan.counted and plan.window + plan.older == steps - 1  # 300 counts take more than 52 entries
    assert search.repetition_plan(weights, 1800, n, search.STATES_PER_NODE).counted  # an hour: they take less
    by_history = viterbi(graph, node_cost, travel, turn, weights, twin=twin)
    monkeypatch.setattr(search, "repetition_plan", _counted_plan(search.repetition_plan))
    by_counts = viterbi(graph, node_cost, travel, turn, weights, twin=twin)
    assert np.array_equal(by_history.path, by_counts.path) and by_counts.cost == by_history.cost
    assert by_counts.step_costs["repetition"].sum() > 0  # the count had work to do
    monkeypatch.undo()
    per_state = 2 * n * search.STATES_PER_NODE
    monkeypatch.setattr(search, "REPETITION_BYTES", per_state * (8 * 7 + 4 * 5))  # the window and 5 more
    cut = viterbi(graph, node_cost, travel, turn, weights, twin=twin)
    assert not cut.exact_repetition and cut.looked_back == 12
    # Its path is still costed exactly, so it can only be as cheap as the exact search's or dearer.
    assert cut.cost >= by_history.cost - 1e-9


def _counted_plan(plan_of):
    """repetition_plan, but with the song-wide count always kept as per-node counts."""
    from pcdance_addon.synthesis.search.viterbi import RepetitionPlan

    def plan(weights, n_steps, n_nodes, k_states, positions=False):
        exact = plan_of(weights, n_steps, n_nodes, k_states, positions)
        weight = weights.song_repeat + (0.0 if weights.window else 1.0)
        return RepetitionPlan(exact.window, 1.0, 0, 0.0, True, weight, n_steps - 1, True)

    return plan


def test_a_mirror_image_counts_as_the_repeat_it_is_told_to():
    """Units 0 and 1 are each other's mirror images and the only cheap ones: alternating them dodges
    the repetition term unless the mirror counts."""
    n = 6
    pairs = sorted(((i, j) for i in range(n) for j in range(n) if i != j), key=lambda e: (e[1], e[0]))
    graph = MotionGraph(n, np.array([a for a, _ in pairs]), np.array([b for _, b in pairs]), np.ones(len(pairs)), None)
    graph.natural = np.zeros(len(pairs), bool)
    steps = 12
    node_cost = np.tile(np.array([0.0, 0.0, 60.0, 60.0, 60.0, 60.0]), (steps, 1))
    twin = np.array([1, 0, -1, -1, -1, -1])
    still = np.zeros((n, 2)), np.zeros(n)
    paper = SearchWeights(window=2, mirror_repeat=0.0, song_repeat=0.0)
    free = viterbi(graph, node_cost, *still, paper, twin=twin)
    assert set(free.path.tolist()) == {0, 1}  # 0, 1, 0, 1, ...: never the same unit twice running
    mirrored = SearchWeights(window=2, mirror_repeat=1.0, song_repeat=0.0)
    counted = viterbi(graph, node_cost, *still, mirrored, twin=twin)
    assert set(counted.path.tolist()) - {0, 1}  # now 0 right after 1 is a repeat: dearer units come in
    for weights, result in ((paper, free), (mirrored, counted)):
        assert result.cost == pytest.approx(path_cost(graph, result.path, node_cost, *still, weights, twin)[0])


def test_gap_to_the_exact_optimum_with_a_whole_song_window_and_mirror_twins():
    """How far from exact the search is with the history over the whole path and mirror images
    counted (units paired 0-1, 2-3; 5 nodes, 5 steps, every path enumerated): the same thresholds
    as the paper's weights."""
    gaps = []
    weights = SearchWeights(window=0, mirror_repeat=1.0)
    twin = np.array([1, 0, 3, 2, -1])
    for seed in range(30):
        graph, node_cost, disp, turn = case(100 + seed)
        result = viterbi(graph, node_cost, disp, turn, weights, twin=twin)
        edges = set(zip(graph.src.tolist(), graph.dst.tolist(), strict=True))
        best = min(
            path_cost(graph, np.array(p), node_cost, disp, turn, weights, twin)[0]
            for p in itertools.product(range(graph.n_nodes), repeat=len(node_cost))
            if all((a, b) in edges for a, b in itertools.pairwise(p))
        )
        assert result.cost >= best - 1e-9
        gaps.append(result.cost / best - 1.0)
    gaps = np.array(gaps)
    print(f"whole song, mirrors counted: exact {np.mean(gaps == 0):.0%}, mean {gaps.mean():.3%}, max {gaps.max():.3%}")
    assert np.mean(gaps == 0) >= 0.5 and gaps.mean() < 0.05 and gaps.max() < 0.25


@pytest.mark.parametrize(
    "weights, memory_entries",
    [
        (SearchWeights(alpha=5.0), None),  # the whole path kept: the signature only gains bits
        (SearchWeights(alpha=5.0), 7 + 12),  # the window and 12 older units: entries drop out of it
        (SearchWeights(alpha=5.0, window=20, song_repeat=0.0), None),  # a long window alone
    ],
)
def test_the_path_signature_changes_nothing(monkeypatch, weights, memory_entries):
    """The signature only spares a candidate reading a path its unit is not on: the search with it
    (from the shortest path up) and without it finds the same path at the same cost, whether the
    whole path is kept, entries drop out of a cut one, or only a window is kept; with mirror twins
    and a chorus that may come back."""
    from pcdance_addon.synthesis.search import viterbi as search

    rng = np.random.default_rng(8)
    n, steps = 200, 50
    graph = random_graph(rng, n, 0.04)
    node_cost = rng.uniform(20, 40, (steps, n))
    node_cost[:, :12] = rng.uniform(0, 2, (steps, 12))  # cheap units, worth playing again
    travel, turn = rng.normal(0, 0.3, (n, 2)), rng.uniform(-1, 1, n)
    twin = np.r_[np.arange(6, 12), np.arange(0, 6), np.full(n - 12, -1)]
    chorus = np.zeros((steps, steps), dtype=bool)
    chorus[30:36, 10:16] = np.eye(6, dtype=bool)  # steps 30-35 repeat the music of 10-15
    if memory_entries is not None:
        per_state = 2 * n * search.STATES_PER_NODE
        monkeypatch.setattr(search, "REPETITION_BYTES", per_state * (8 * 7 + 4 * (memory_entries - 7)))
    found = {}
    for signature_from in (1, 10**9):
        monkeypatch.setattr(search, "SIGNATURE_FROM", signature_from)
        found[signature_from] = viterbi(graph, node_cost, travel, turn, weights, twin=twin, music_repeats=chorus)
    with_it, without = found[1], found[10**9]
    assert np.array_equal(with_it.path, without.path) and with_it.cost == without.cost
    assert with_it.step_costs["repetition"].sum() > 0  # the term had repeats to count
    if memory_entries is not None:
        assert not with_it.exact_repetition and with_it.looked_back == memory_entries


def loop_path_cost(graph, path, node_cost, displacement, turn, w, twin, music_repeats):
    """eq. 17 along ``path`` one step at a time, as written before path_cost was vectorised: the
    reference it is checked against."""
    p = max(len(path) - 1, 0) if w.window == 0 else max(w.window - 1, 0)
    mates = np.where(np.asarray(twin) < 0, -2, twin)
    pos, head, total = np.zeros(2), 0.0, 0.0
    for t, j in enumerate(path):
        c, s = np.cos(head), np.sin(head)
        dx, dz = displacement[j]
        pos = pos + np.array([c * dx + s * dz, -s * dx + c * dz])
        head += turn[j]
        step = node_cost[t, j] + w.lambda6 * float(np.linalg.norm(pos))
        if t:
            lo, hi = np.searchsorted(graph.dst, j, "left"), np.searchsorted(graph.dst, j, "right")
            step += w.lambda4 * graph.gap[lo + np.flatnonzero(graph.src[lo:hi] == path[t - 1])[0]]
            same = (path[:t] == j) + w.mirror_repeat * (path[:t] == mates[j])
            weight = (np.arange(t) >= t - p) * (p > 0) + w.song_repeat
            weight = weight * ~music_repeats[t, :t]
            step += w.lambda7 * w.alpha * float(np.sum(same * weight))
        total = w.lambda3 * total + step
    return total


@pytest.mark.parametrize("window", [0, 3, 8])
def test_path_cost_is_the_step_by_step_sum(window):
    """Planted defect it catches: the window's edge off by one (t - p + 1) or the carry applied
    to the step's own cost moves the vectorised cost away from the loop's."""
    rng = np.random.default_rng(window)
    graph = random_graph(rng, 12, 0.6)
    edges = {}
    for a, b in zip(graph.src.tolist(), graph.dst.tolist(), strict=True):
        edges.setdefault(a, []).append(b)
    path = [0]
    for _ in range(39):
        path.append(int(rng.choice(edges[path[-1]])))
    path = np.array(path)
    node_cost = rng.uniform(0, 50, (len(path), 12))
    displacement, turn = rng.normal(0, 1.0, (12, 2)), rng.uniform(-np.pi, np.pi, 12)
    twin = np.where(rng.random(12) < 0.5, rng.integers(0, 12, 12), -1)
    repeats = rng.random((len(path), len(path))) < 0.2
    w = SearchWeights(window=window, lambda3=0.9, song_repeat=0.3, mirror_repeat=0.5)
    cost, terms = path_cost(graph, path, node_cost, displacement, turn, w, twin, repeats)
    assert cost == pytest.approx(loop_path_cost(graph, path, node_cost, displacement, turn, w, twin, repeats))
    assert terms["repetition"].max() > 0 and terms["transition"][0] == 0


def test_path_cost_names_a_missing_edge():
    graph = random_graph(np.random.default_rng(0), 6, 0.0)  # the ring only: i -> i + 1
    with pytest.raises(ValueError, match="no edge 1 -> 3"):
        path_cost(graph, np.array([0, 1, 3, 4]), np.zeros((4, 6)), np.zeros((6, 2)), np.zeros(6))
