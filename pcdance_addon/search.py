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

from .motion_graph import MotionGraph


@dataclass
class SearchWeights:
    """The weights of eq. 17 that the search applies (the paper's defaults)."""

    lambda3: float = 1.0  # carry of the accumulated cost
    lambda4: float = 10.0  # transition gap
    lambda6: float = 1.0  # range of motion
    lambda7: float = 10.0  # repetition
    alpha: float = 100.0  # repetition count scale (eq. 15)
    window: int = 8  # p of eq. 15, in units


@dataclass
class SearchResult:
    path: np.ndarray  # node per step
    cost: float  # the exact eq. 17 cost of that path (recomputed along it)
    step_costs: dict  # per-step terms along the path: 'transition', 'node', 'range', 'repetition'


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
    first = np.r_[True, dst[hit][1:] != dst[hit][:-1]]
    edge[dst[hit[first]]] = hit[first]
    return best, edge


def viterbi(
    graph: MotionGraph,
    node_cost: np.ndarray,
    displacement: np.ndarray,
    turn: np.ndarray,
    weights: SearchWeights | None = None,
) -> SearchResult:
    """Best path of ``len(node_cost)`` steps. ``node_cost`` is [steps, nodes]; ``displacement`` [nodes, 2]
    is each unit's root travel (m, floor plane, in its own start frame) and ``turn`` [nodes] its change
    of heading (rad), which the range term accumulates along the path."""
    w = weights or SearchWeights()
    n_steps, n_nodes = node_cost.shape
    if n_steps == 0:
        raise ValueError("the song has no units to search for")
    src, dst, gap = graph.src, graph.dst, graph.gap
    starts = np.flatnonzero(np.r_[True, dst[1:] != dst[:-1]]) if len(dst) else np.array([], int)
    p = max(int(w.window) - 1, 0)

    acc = node_cost[0].astype(np.float64).copy()
    # Per state: position over the floor (x, z) and heading as a unit complex number, so an edge
    # needs gathers and multiplies, not trigonometry.
    px, pz = displacement[:, 0].astype(np.float64).copy(), displacement[:, 1].astype(np.float64).copy()
    hc, hs = np.cos(turn), np.sin(turn)
    tc, ts = np.cos(turn), np.sin(turn)
    acc += w.lambda6 * np.hypot(px, pz)
    # The last p nodes of each state's path, one row per window slot (contiguous for fast gathers).
    history = np.full((p, n_nodes), -1, dtype=np.int32)
    if p:
        history[-1] = np.arange(n_nodes)
    back = np.full((n_steps, n_nodes), -1, dtype=np.int32)
    # Per-edge work is memory-bound: float32 halves the traffic, and preallocated buffers with
    # in-place operations avoid a temporary per operation. Accumulated costs stay float64.
    f32 = np.float32
    dx, dz = displacement[dst, 0].astype(f32), displacement[dst, 1].astype(f32)
    edge_fixed = (w.lambda4 * gap).astype(f32)
    repeat_weight = w.lambda7 * w.alpha
    # Repetition touches few edges (at most p per state): find them by key instead of testing every
    # edge against every window slot.
    key = src.astype(np.int64) * n_nodes + dst
    key_order = np.argsort(key, kind="stable")
    sorted_key = key[key_order]
    owners = np.repeat(np.arange(n_nodes, dtype=np.int64), p)
    n_edges = len(src)
    # |p + R(h) d|^2 = |p|^2 + |d|^2 + 2 (dx u + dz v) with u, v per state: the range term needs three
    # gathers and a few multiplies per edge, and the new positions only for the chosen edges.
    d_sq = dx * dx + dz * dz
    tmp, cand = np.empty(n_edges, f32), np.empty(n_edges, f32)
    for t in range(1, n_steps):
        u = (px * hc - pz * hs).astype(f32)
        v = (px * hs + pz * hc).astype(f32)
        q = (px * px + pz * pz).astype(f32)
        np.multiply(dx, u[src], out=cand)
        np.multiply(dz, v[src], out=tmp)
        cand += tmp
        cand *= f32(2.0)
        cand += d_sq
        cand += q[src]
        np.maximum(cand, f32(0.0), out=cand)
        np.sqrt(cand, out=cand)
        cand *= f32(w.lambda6)
        cand += edge_fixed
        cand += (w.lambda3 * acc).astype(f32)[src]
        if p and repeat_weight and len(sorted_key):
            seen = history.T.reshape(-1)
            valid = seen >= 0
            wanted = owners[valid] * n_nodes + seen[valid]
            at = np.minimum(np.searchsorted(sorted_key, wanted), len(sorted_key) - 1)
            hit = sorted_key[at] == wanted
            np.add.at(cand, key_order[at[hit]], f32(repeat_weight))
        best, edge = _segment_argmin(cand, dst, starts, n_nodes)
        reached = np.flatnonzero(edge >= 0)
        e = edge[reached]
        acc = np.full(n_nodes, np.inf)
        acc[reached] = best[reached] + node_cost[t, reached]
        prev = src[e]
        back[t, reached] = prev
        new_px, new_pz = np.zeros(n_nodes), np.zeros(n_nodes)
        c, s_ = hc[prev], hs[prev]
        new_px[reached] = px[prev] + c * dx[e] + s_ * dz[e]
        new_pz[reached] = pz[prev] - s_ * dx[e] + c * dz[e]
        new_hc, new_hs = np.ones(n_nodes), np.zeros(n_nodes)
        new_hc[reached] = hc[prev] * tc[reached] - hs[prev] * ts[reached]
        new_hs[reached] = hs[prev] * tc[reached] + hc[prev] * ts[reached]
        if p:
            new_history = np.full_like(history, -1)
            new_history[:-1, reached] = history[1:, prev]
            new_history[-1, reached] = reached
            history = new_history
        px, pz, hc, hs = new_px, new_pz, new_hc, new_hs
    if not np.isfinite(acc).any():
        raise ValueError("no path of the song's length exists in the motion graph (every cost is infinite)")
    path = np.empty(n_steps, dtype=int)
    path[-1] = int(np.argmin(acc))
    for t in range(n_steps - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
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
