# SPDX-License-Identifier: GPL-3.0-or-later
"""Dynamic-programming search over song units x graph nodes (paper eq. 17, Viterbi as in ref. [11]).

Per step t and node j the accumulated cost is
    C(t, j) = lambda3 * C(t-1, i) + lambda4 * gap(i, j) + node_cost(t, j)
              + lambda6 * |range after j| + lambda7 * alpha * Count(window, j)
minimised over the edges i -> j. ``node_cost`` holds the terms that depend on (t, j) only
(consistency, stretch, anchors). Range (eq. 14: the distance the accumulated root displacement has
wandered from the start) and repetition (eq. 15: how often j already occurs among the last p - 1
nodes) depend on the path, so eq. 17 is not first-order Markov: each state carries the statistics
of its best predecessor's path, an approximation whose gap to the exact optimum the tests measure.

Vectorised over edges: edges are sorted by destination, candidate costs are computed for all edges
at once and the minimum per destination is a segment reduction (``np.minimum.reduceat``), so a
step costs O(edges) numpy work and no Python loop over nodes.
"""

from dataclasses import dataclass

import numpy as np

from .graph import MotionGraph


@dataclass
class SearchWeights:
    """The weights of eq. 17 that the search applies: the paper's values (its section 5.1), except
    the window p, which the paper does not give. The synthesis hands the search gaps and travel
    divided by their spread (see costs.py)."""

    lambda3: float = 1.0  # carry of the accumulated cost (paper: 1)
    lambda4: float = 2.0  # transition gap (paper: 2)
    lambda6: float = 10.0  # range of motion (paper: 10)
    lambda7: float = 1.0  # repetition (paper: 1)
    alpha: float = 100.0  # repetition count scale, eq. 15 (paper: 100)
    window: int = 8  # p of eq. 15, in units: PC-Dance's own (16 s), the paper gives no value


@dataclass
class SearchResult:
    path: np.ndarray  # node per step
    cost: float  # the exact eq. 17 cost of that path (recomputed along it)
    step_costs: dict  # per-step terms along the path: 'transition', 'node', 'range', 'repetition'


def _run_starts(sorted_ids: np.ndarray) -> np.ndarray:
    """True where a run of equal ids starts (np.r_ is slow on the small arrays of each step)."""
    out = np.empty(len(sorted_ids), dtype=bool)
    if len(out):
        out[0] = True
        np.not_equal(sorted_ids[1:], sorted_ids[:-1], out=out[1:])
    return out


def _segment_argmin(values: np.ndarray, dst: np.ndarray, starts: np.ndarray, n_nodes: int):
    """Per destination node: the minimum of ``values`` over its edges and the edge that attains it."""
    best = np.full(n_nodes, np.inf)
    edge = np.full(n_nodes, -1)
    if len(values) == 0:
        return best, edge
    group_min = np.minimum.reduceat(values, starts)
    nodes = dst[starts]
    best[nodes] = group_min
    hit = np.flatnonzero(values == best[dst])
    hit_dst = dst[hit]
    first = _run_starts(hit_dst)
    edge[hit_dst[first]] = hit[first]
    return best, edge


def _pruned_best_edges(
    base, starts, counts, seg_nodes, seg_margin, lambda6, pos, acc, exact, edges, disp_abs, prune=True
):
    """Per node, the cheapest incoming edge's full step cost and the edge, by the exact pruning.

    ``base`` [E] is each edge's carried cost plus gap, ``starts``/``counts`` the destination runs of
    the edge list, ``seg_margin`` lambda6 |D| per run, ``exact(edges, base)`` the full step cost of
    some edges. Only edges within their node's bound get ``exact``; a node whose best passing edge
    ends above the bound (repetition landed on it) gets all its edges. ``edges`` is (src, dst) and
    ``disp_abs`` each node's |D|.
    """
    n_nodes = len(acc)
    src, dst = edges
    pos_abs = np.abs(pos).astype(np.float32)
    if not prune:
        cand, cand_dst = exact(np.arange(len(base)), base)
        best, edge = _segment_argmin(cand, cand_dst, np.flatnonzero(_run_starts(cand_dst)), n_nodes)
        return best, edge
    if len(starts):
        finite = np.isfinite(acc)
        range_max = np.float32(np.max(np.abs(pos), where=finite, initial=0.0))
        # A hair over the bound, for float32 rounding in the range term.
        limit = np.minimum.reduceat(base, starts) + (lambda6 * range_max + seg_margin) * np.float32(1.0001)
        kept = np.flatnonzero(base <= np.repeat(limit, counts))
        if lambda6 > 0 and len(kept):
            # Tighter, still exact: the exact cost of each node's cheapest edge by base bounds its
            # best from above, and an edge costs at least its base plus lambda6 (|P_src| - |D_dst|)
            # (triangle inequality), so an edge whose lower bound is above that cannot win.
            _, cheapest = _segment_argmin(base, dst, starts, n_nodes)
            first = cheapest[seg_nodes]
            first_cost, _ = exact(first, base[first])
            upper = np.full(n_nodes, np.inf, dtype=np.float32)
            upper[seg_nodes] = first_cost
            e_src, e_dst = src[kept], dst[kept]
            lower = base[kept] + lambda6 * np.maximum(pos_abs[e_src] - disp_abs[e_dst], np.float32(0))
            # A hair of slack for float32 rounding, as above.
            kept = kept[lower <= upper[e_dst] * np.float32(1.0001) + np.float32(1e-4)]
    else:
        limit, kept = np.zeros(0, np.float32), np.zeros(0, dtype=np.int64)
    cand, cand_dst = exact(kept, base[kept])
    best, kept_edge = _segment_argmin(cand, cand_dst, np.flatnonzero(_run_starts(cand_dst)), n_nodes)
    edge = np.where(kept_edge >= 0, kept[np.maximum(kept_edge, 0)], -1)
    # Where repetition pushed the best passing edge above the bound, a pruned edge may be better.
    redo = np.flatnonzero(best[seg_nodes] > limit)
    if len(redo):
        lengths = counts[redo]
        full = np.arange(lengths.sum()) + np.repeat(starts[redo] - np.cumsum(lengths) + lengths, lengths)
        full_cost, full_dst = exact(full, base[full])
        full_best, full_edge = _segment_argmin(full_cost, full_dst, np.flatnonzero(_run_starts(full_dst)), n_nodes)
        nodes = seg_nodes[redo]
        best[nodes], edge[nodes] = full_best[nodes], full[full_edge[nodes]]
    return best, edge


def _advance_states(reached, prev, pos, head, history, disp_c, turn_c):
    """Each reached node's state after playing it from its best predecessor ``prev``: floor position,
    heading and the window of its last nodes; unreached nodes get a neutral state."""
    n_nodes = len(pos)
    new_pos, new_head = np.zeros(n_nodes, complex), np.ones(n_nodes, complex)
    head_prev = head[prev]
    new_pos[reached] = pos[prev] + np.conj(head_prev) * disp_c[reached]
    new_head[reached] = head_prev * turn_c[reached]
    if len(history):
        new_history = np.full_like(history, -1)
        new_history[:-1, reached] = history[1:, prev]
        new_history[-1, reached] = reached
        history = new_history
    return new_pos, new_head, history


def _backtrack(back: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """The path ending in the cheapest final state, read back through the predecessor table."""
    if not np.isfinite(acc).any():
        raise ValueError("no path of the song's length exists in the motion graph (every cost is infinite)")
    n_steps = len(back)
    path = np.empty(n_steps, dtype=int)
    path[-1] = int(np.argmin(acc))
    for t in range(n_steps - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    return path


def viterbi(
    graph: MotionGraph,
    node_cost: np.ndarray,
    displacement: np.ndarray,
    turn: np.ndarray,
    weights: SearchWeights | None = None,
    prune: bool = True,
    on_step=None,
) -> SearchResult:
    """Best path of ``len(node_cost)`` steps. ``node_cost`` is [steps, nodes]; ``displacement`` [nodes, 2]
    is each unit's root travel (m, floor plane, in its own start frame) and ``turn`` [nodes] its change
    of heading (rad), which the range term accumulates along the path. ``prune=False`` gives every
    edge the full step cost (the same result, slower: for tests of the pruning). ``on_step(fraction)``
    is called once per music unit, so a caller can report progress or stop the search (by raising)."""
    w = weights or SearchWeights()
    n_steps, n_nodes = node_cost.shape
    if n_steps == 0:
        raise ValueError("the song has no units to search for")
    src, dst, gap = graph.src, graph.dst, graph.gap
    starts = np.flatnonzero(_run_starts(dst))
    p = max(int(w.window) - 1, 0)

    acc = node_cost[0].astype(np.float64).copy()
    # Per state: position over the floor as a complex number x + iz, and heading as a unit complex
    # number, so an edge needs a gather, an add and an abs, not trigonometry. Playing unit j from
    # position P and heading H ends at P + conj(H) D_j, heading H T_j; the range after it is
    # |P + conj(H) D_j| = |P H + D_j|, so each state only needs P H once per step.
    disp_c = displacement[:, 0].astype(np.float64) + 1j * displacement[:, 1].astype(np.float64)
    turn_c = np.exp(1j * np.asarray(turn, dtype=np.float64))
    pos, head = disp_c.copy(), turn_c.copy()
    acc += w.lambda6 * np.abs(pos)
    # The last p nodes of each state's path, one row per window slot (contiguous for fast gathers).
    history = np.full((p, n_nodes), -1, dtype=np.int32)
    if p:
        history[-1] = np.arange(n_nodes)
    back = np.full((n_steps, n_nodes), -1, dtype=np.int32)
    # Per-edge work is memory-bound: float32 halves the traffic. Accumulated costs stay float64.
    f32 = np.float32
    n_edges = len(src)
    disp_node = disp_c.astype(np.complex64)
    edge_fixed = (w.lambda4 * gap).astype(f32)
    repeat_weight = w.lambda7 * w.alpha
    # Pruning, exact. The range term of an edge lies between 0 and lambda6 (|P_src| + |D_dst|), and
    # the repetition term is at least 0. So an edge whose carried cost plus gap alone ("base") exceeds
    # its node's smallest base + lambda6 (max |P| + |D|) cannot beat that smallest edge unless the
    # repetition term lands on it; only the edges that pass get the range and repetition terms. A
    # node whose best passing edge ends above that bound (repetition did land) is searched in full.
    # Most edges therefore cost a gather, an add and a compare per step.
    counts = np.diff(np.r_[starts, n_edges]) if len(starts) else np.zeros(0, int)
    seg_nodes = dst[starts] if len(starts) else np.zeros(0, int)
    seg_margin = (f32(w.lambda6) * np.abs(disp_node[seg_nodes])).astype(f32)
    disp_abs = np.abs(disp_node).astype(f32)

    def exact(edges, base_of):
        """Full eq. 17 step cost of ``edges`` (sorted by destination) from their base costs."""
        edge_src, edge_dst = src[edges], dst[edges]
        cost = np.abs(rotated[edge_src] + disp_node[edge_dst])
        cost *= f32(w.lambda6)
        cost += base_of
        if p and repeat_weight:
            repeats = (np.take(history, edge_src, axis=1) == edge_dst).sum(axis=0, dtype=f32)
            cost += f32(repeat_weight) * repeats
        return cost, edge_dst

    for t in range(1, n_steps):
        if on_step is not None:
            on_step(t / n_steps)
        rotated = (pos * head).astype(np.complex64)
        base = (w.lambda3 * acc).astype(f32)[src]
        base += edge_fixed
        best, edge = _pruned_best_edges(
            base, starts, counts, seg_nodes, seg_margin, f32(w.lambda6), pos, acc, exact, (src, dst), disp_abs, prune
        )
        reached = np.flatnonzero(edge >= 0)
        prev = src[edge[reached]]
        acc = np.full(n_nodes, np.inf)
        acc[reached] = best[reached] + node_cost[t, reached]
        back[t, reached] = prev
        pos, head, history = _advance_states(reached, prev, pos, head, history, disp_c, turn_c)
    path = _backtrack(back, acc)
    cost, terms = path_cost(graph, path, node_cost, displacement, turn, w)
    return SearchResult(path, cost, terms)


def edge_gap(graph: MotionGraph, a: int, b: int) -> float:
    """Gap of the edge a -> b, found by binary search in the destination-sorted edge list."""
    lo, hi = np.searchsorted(graph.dst, b, side="left"), np.searchsorted(graph.dst, b, side="right")
    k = lo + np.searchsorted(graph.src[lo:hi], a)
    if k >= hi or graph.src[k] != a:
        raise ValueError(f"no edge {a} -> {b} in the motion graph")
    return float(graph.gap[k])


def path_cost(graph, path, node_cost, displacement, turn, weights: SearchWeights | None = None):
    """The exact eq. 17 cost of ``path`` and its per-step terms (raises if an edge is missing)."""
    w = weights or SearchWeights()
    p = max(int(w.window) - 1, 0)
    pos, head, total = np.zeros(2), 0.0, 0.0
    terms = {k: np.zeros(len(path)) for k in ("transition", "node", "range", "repetition")}
    for t, j in enumerate(path):
        j = int(j)
        c, s = np.cos(head), np.sin(head)
        dx, dz = displacement[j]
        pos = pos + np.array([c * dx + s * dz, -s * dx + c * dz])
        head += turn[j]
        if t:
            terms["transition"][t] = w.lambda4 * edge_gap(graph, int(path[t - 1]), j)
            recent = [int(v) for v in path[max(0, t - p) : t]] if p else []
            terms["repetition"][t] = w.lambda7 * w.alpha * recent.count(j)
        terms["node"][t] = node_cost[t, j]
        terms["range"][t] = w.lambda6 * float(np.linalg.norm(pos))
        step = sum(terms[k][t] for k in terms)
        total = w.lambda3 * total + step
    return float(total), terms


def alternatives(graph, node_cost, displacement, turn, k: int, weights: SearchWeights | None = None):
    """``k`` distinct paths: the best, then each next one searched with the units already chosen at
    each step made dearer (by the spread of the node costs), so it has to differ somewhere."""
    if k < 1:
        raise ValueError("alternatives: k must be at least 1")
    cost = np.array(node_cost, dtype=np.float64)
    finite = cost[np.isfinite(cost)]
    penalty = float(finite.std()) if finite.size else 1.0
    penalty = penalty if penalty > 0 else 1.0
    results, seen = [], set()
    steps = np.arange(len(cost))
    for _ in range(k * 3):  # a few extra tries in case a penalised search lands on a path seen before
        result = viterbi(graph, cost, displacement, turn, weights)
        key = tuple(result.path.tolist())
        if key not in seen:
            seen.add(key)
            # Report the path's cost under the original node costs.
            result.cost, result.step_costs = path_cost(graph, result.path, node_cost, displacement, turn, weights)
            results.append(result)
            if len(results) == k:
                break
        cost[steps, result.path] += penalty
    return results
