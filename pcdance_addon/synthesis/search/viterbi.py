# SPDX-License-Identifier: GPL-3.0-or-later
"""Dynamic-programming search over song units x graph nodes (paper eq. 17, Viterbi as in ref. [11]).

Per step t and node j the accumulated cost is
    C(t, j) = lambda3 * C(t-1, i) + lambda4 * gap(i, j) + node_cost(t, j)
              + lambda6 * |range after j| + lambda7 * alpha * (Count(window, j) + s * Count(song, j))
minimised over the edges i -> j. ``s`` (``song_repeat``) is PC-Dance's own, beyond the paper: each
earlier use of j anywhere in the song is s more of a repeat, so material comes back the more
rarely the more often it was used, and a repeat inside the window costs more than an old one.
``node_cost`` holds the terms that depend on (t, j) only (consistency, stretch, anchors, energy).
Range (eq. 14: the distance the accumulated root displacement has wandered from the start) and
repetition (eq. 15: how often j already occurs among the last p - 1 nodes, and above) depend on
the path, so eq. 17 is not first-order Markov. Each node therefore keeps its K
cheapest paths with their statistics (``search_kernel``): exact for the first-order terms at any K,
and an approximation beyond them whose gap to the exact optimum the tests measure.

A step is one pass over the edges, sorted by destination, in a compiled kernel with an exact
pruning bound, so it costs O(edges x K) at worst and no Python loop.
"""

from dataclasses import dataclass

import numpy as np

from ..settings import SearchWeights
from . import kernel as search_kernel
from .graph import MotionGraph


def history_length(window: int, n_steps: int) -> int:
    """How many earlier units the repetition term looks back at: p - 1, or the whole song for 0."""
    return max(n_steps - 1, 0) if int(window) == 0 else max(int(window) - 1, 0)


# The most memory the repetition term's per-state records may take (both tables of the search,
# histories or counts): 128 MB. Within it the song-wide count is exact; beyond it (graphs of
# hundreds of thousands of units) the history is cut to what fits and the result says so.
REPETITION_BYTES = 128 * 2**20
# Paths kept this long or longer (window and older entries) carry a 256-bit signature of their nodes
# (search_kernel): the 100k-edge bench's whole-song histories (29 units) took 0.047 s a search
# without it.
SIGNATURE_FROM = 16
SIGNATURE_WORDS = 4
# Where the music repeats itself, a history is kept instead of counts for songs up to 20 minutes:
# beyond, scanning the whole history costs more than the forgiven repeats are worth (the result
# then reports the repetition term as inexact).
POSITIONS_UP_TO = 600


@dataclass
class RepetitionPlan:
    """How the search holds what the repetition term counts (see search_kernel)."""

    window: int  # entries of eq. 15's window in each state's record ...
    window_weight: float  # ... a repeat among them weighing this much
    older: int  # entries of the path before the window, in a table of their own ...
    older_weight: float  # ... a repeat among them weighing this much
    counted: bool  # each state keeps how often every node occurs on its path ...
    count_weight: float  # ... each occurrence weighing this much
    looked_back: int  # how many earlier units the song-wide count sees (n_steps - 1 when exact)
    exact: bool  # the term is counted as eq. 17 defines it


def repetition_plan(
    weights: SearchWeights, n_steps: int, n_nodes: int, k_states: int, positions: bool = False
) -> RepetitionPlan:
    """The cheapest way to count the repetition term within REPETITION_BYTES: eq. 15's window in
    each state's record, and for the song-wide count either the path before the window (a table of
    int32 node numbers beside the records, read only where a signature says a node may be in it) or
    per-node counts where they take less memory (a long song on a small database); where neither
    fits, the longest older path that does, which makes the song-wide count an approximation.
    ``positions``: the music repeats itself, which only the path (it knows where each unit was
    played) can forgive, so it is kept up to POSITIONS_UP_TO units even where counts are smaller."""
    whole = max(n_steps - 1, 0)
    # Window 0 is the whole song: its count and the song-wide one are one count, over older entries.
    window_all = int(weights.window) == 0
    window = 0 if window_all else min(history_length(weights.window, n_steps), whole)
    song = weights.song_repeat + (1.0 if window_all else 0.0)
    if not song:
        return RepetitionPlan(window, 1.0, 0, 0.0, False, 0.0, window, True)
    before = whole - window
    per_state = 2 * n_nodes * k_states  # both tables
    window_bytes = per_state * 8 * window
    counts_smaller = 2 * n_nodes < 4 * before and not (positions and whole <= POSITIONS_UP_TO)
    if counts_smaller and window_bytes + per_state * 2 * n_nodes <= REPETITION_BYTES:
        return RepetitionPlan(window, 1.0, 0, 0.0, True, song, whole, True)
    fits = max((REPETITION_BYTES - window_bytes) // (per_state * 4), 0)
    older = min(before, fits)
    return RepetitionPlan(window, 1.0 + weights.song_repeat, older, song, False, 0.0, window + older, older == before)


@dataclass
class SearchResult:
    path: np.ndarray  # node per step
    cost: float  # the exact eq. 17 cost of that path (recomputed along it)
    step_costs: dict  # per-step terms along the path: 'transition', 'node', 'range', 'repetition'
    # How far back the search's song-wide repetition count saw (units), and whether that was the
    # whole song (False only where the graph is too large for it: see repetition_plan).
    looked_back: int = 0
    exact_repetition: bool = True
    repetition_note: str = ""  # why it is not exact, for the report


# Path states kept per node: 4 was exact on all 30 enumerable test graphs at the paper's weights
# (3 was not: tests/core/synthesis/test_search.py) and still meets the 100k-edge time target of make bench;
# 1 is the plain Viterbi. Chosen on those random graphs and the bench, not on any song: see the
# README's search section for the figures.
STATES_PER_NODE = 4


def viterbi(
    graph: MotionGraph,
    node_cost: np.ndarray,
    displacement: np.ndarray,
    turn: np.ndarray,
    weights: SearchWeights | None = None,
    prune: bool = True,
    on_step=None,
    states_per_node: int = STATES_PER_NODE,
    twin: np.ndarray | None = None,
    music_repeats: np.ndarray | None = None,
) -> SearchResult:
    """Best path of ``len(node_cost)`` steps. ``node_cost`` is [steps, nodes]; ``displacement`` [nodes, 2]
    is each unit's root travel (m, floor plane, in its own start frame) and ``turn`` [nodes] its change
    of heading (rad), which the range term accumulates along the path. Each node keeps its
    ``states_per_node`` cheapest paths (see search_kernel). ``prune=False`` gives every candidate the
    full step cost (the same result, slower: for tests of the pruning). ``on_step(fraction)`` is
    called once per music unit, so a caller can report progress or stop the search (by raising).
    ``twin`` [nodes]: each node's mirror image (-1: none), which the repetition term counts as
    ``weights.mirror_repeat`` of a repeat. ``music_repeats`` [steps, steps]: True at (t, s) where the
    music at step t repeats that at step s (music.structure): there a unit played at s may come
    back at t for free, so a chorus may bring its dance back."""
    w = weights or SearchWeights()
    n_steps, n_nodes = node_cost.shape
    if n_steps == 0:
        raise ValueError("the song has no units to search for")
    if states_per_node < 1:
        raise ValueError("the search needs at least one path state per node")
    k_states = int(states_per_node)
    repeats_of = _music_repeats(music_repeats, n_steps)
    plan = repetition_plan(w, n_steps, n_nodes, k_states, repeats_of is not None and bool(repeats_of.any()))
    twin = _twins(twin, n_nodes)
    dst = np.asarray(graph.dst)
    run_start = np.flatnonzero(np.r_[True, dst[1:] != dst[:-1]]) if len(dst) else np.zeros(0, np.int64)
    seg_start = np.r_[run_start, len(dst)].astype(np.int64)
    seg_node = dst[run_start].astype(np.int64)
    # Node numbers in 32 bits where they fit: the kernel streams the edge list every step.
    node_type = np.int32 if n_nodes * k_states < 2**31 else np.int64
    src = np.ascontiguousarray(graph.src, dtype=node_type)
    gap = np.ascontiguousarray(w.lambda4 * np.asarray(graph.gap, dtype=np.float64))
    gap32 = gap.astype(np.float32)
    # Position over the floor as a complex number x + iz, heading as a unit complex number: playing
    # unit j from position P and heading H ends at P + conj(H) D_j, heading H T_j, and the range
    # after it is |P H + D_j|. The kernel carries R = P H alone (see search_kernel).
    disp = displacement[:, 0].astype(np.float64) + 1j * displacement[:, 1].astype(np.float64)
    disp_abs = np.abs(disp)
    turn_c = np.exp(1j * np.asarray(turn, dtype=np.float64))
    cost_rows = np.asarray(node_cost, dtype=np.float64)

    p, n_older = plan.window, plan.older
    # A long path kept (window and older entries) gets a signature of its nodes in the record, so a
    # candidate reads the path only where its node may be on it.
    n_words = SIGNATURE_WORDS if p + n_older >= SIGNATURE_FROM else 0
    history = search_kernel.SIGNATURE + n_words
    states = np.full((n_nodes, k_states, history + p), -1.0)
    states[:, :, search_kernel.SIGNATURE : history] = 0.0  # all bits clear
    states[:, :, search_kernel.COST] = np.inf
    states[:, 0, search_kernel.COST] = cost_rows[0] + w.lambda6 * disp_abs
    rot = disp * turn_c
    states[:, 0, search_kernel.ROT_X], states[:, 0, search_kernel.ROT_Z] = rot.real, rot.imag
    older = np.full((n_nodes, k_states, n_older), -1, dtype=np.int32)
    bits = states.view(np.uint64)
    if p:
        states[:, 0, -1] = np.arange(n_nodes)
    elif n_older:
        # No window: the first unit is already the older path's newest entry.
        older[:, 0, -1] = np.arange(n_nodes)
    if n_words:
        word = np.arange(n_nodes) % (64 * n_words)
        bits[np.arange(n_nodes), 0, search_kernel.SIGNATURE + (word >> 6)] = np.left_shift(
            np.uint64(1), (word & 63).astype(np.uint64)
        )
    spare_older = np.empty_like(older)
    # Per-node counts where the plan keeps them (else an empty axis the kernel skips).
    n_counted = n_nodes if plan.counted else 0
    counts = np.zeros((n_nodes, k_states, n_counted), dtype=np.uint16)
    if n_counted:
        counts[np.arange(n_nodes), 0, np.arange(n_nodes)] = 1
    spare_counts = np.zeros_like(counts)
    # The kernel fills every destination of an edge at every step; a node nothing leads to stays
    # empty. (np.empty: filling the whole table first would cost a pass over 0.5 GB at 10M edges.)
    unreached = np.setdiff1d(np.arange(n_nodes), seg_node)
    back = np.empty((n_steps, n_nodes, k_states), dtype=node_type)
    back[:, unreached] = -1
    spare = np.empty_like(states)
    spare_bits = spare.view(np.uint64)
    keep_window, keep_older = np.ones(p), np.ones(n_older)
    # Prefetch hints pay only where the states are far larger than the caches (see HINT_BYTES).
    hint = states.nbytes > search_kernel.HINT_BYTES
    reach = float(disp_abs.max()) if n_nodes else 0.0
    work = (
        np.empty(len(src), np.float32),
        np.empty(n_nodes, np.float32),
        np.empty((n_nodes, 2), np.float32),
        np.empty(len(seg_node), np.int64),
    )
    for t in range(1, n_steps):
        if on_step is not None:
            on_step(t / n_steps)
        spare[unreached, :, search_kernel.COST] = np.inf
        if repeats_of is not None:
            # Window slot q holds the unit played at step t - p + q, older slot q at t - p - L + q.
            for keep, first in ((keep_window, t - p), (keep_older, t - p - n_older)):
                played_at = first + np.arange(len(keep))
                keep[:] = np.where((played_at >= 0) & repeats_of[t, np.maximum(played_at, 0)], 0.0, 1.0)
        search_kernel.step(
            states,
            bits,
            n_words,
            seg_start,
            seg_node,
            src,
            gap,
            gap32,
            disp,
            disp_abs,
            turn_c,
            cost_rows[t],
            twin,
            float(w.mirror_repeat),
            plan.window_weight,
            older,
            plan.older_weight,
            keep_window,
            keep_older,
            counts,
            plan.count_weight,
            spare_counts,
            spare_older,
            spare_bits,
            float(w.lambda3),
            float(w.lambda6),
            float(w.lambda7 * w.alpha),
            reach,
            bool(prune),
            hint,
            spare,
            back[t],
            *work,
        )
        states, spare = spare, states
        bits, spare_bits = spare_bits, bits
        older, spare_older = spare_older, older
        counts, spare_counts = spare_counts, counts
    acc = states[:, :, search_kernel.COST]
    path = _backtrack(back, acc)
    cost, terms = path_cost(graph, path, node_cost, displacement, turn, w, twin, music_repeats)
    note = "" if plan.exact else f"repeats were counted over the last {plan.looked_back} units only (graph too large)"
    if plan.counted and repeats_of is not None and repeats_of.any():
        # Per-node counts do not know where a unit was played, so they cannot forgive a chorus.
        note = "the dance was not let repeat where the music does (a song over 20 minutes keeps counts, not the path)"
    return SearchResult(path, cost, terms, plan.looked_back, not note, note)


def _music_repeats(music_repeats, n_steps: int) -> np.ndarray | None:
    """``music_repeats`` as a bool [steps, steps] table, None where there is none."""
    if music_repeats is None:
        return None
    table = np.asarray(music_repeats, dtype=bool)
    if table.shape != (n_steps, n_steps):
        raise ValueError(f"music_repeats has shape {table.shape} for a song of {n_steps} units")
    return table


def _twins(twin, n_nodes: int) -> np.ndarray:
    """``twin`` as the kernel reads it: a float64 node number per node, -2 where there is none (a
    history slot holds -1 while empty, so an empty slot never matches)."""
    if twin is None:
        return np.full(n_nodes, -2.0)
    twin = np.asarray(twin, dtype=np.float64)
    if twin.shape != (n_nodes,):
        raise ValueError(f"twin has {twin.shape} entries for {n_nodes} nodes")
    return np.where(twin < 0, -2.0, twin)


def _backtrack(back: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """The path ending in the cheapest final state, read back through the predecessor table
    (entries are source node * K + source state)."""
    if not np.isfinite(acc).any():
        raise ValueError("no path of the song's length exists in the motion graph (every cost is infinite)")
    n_steps, k_states = len(back), acc.shape[1]
    path = np.empty(n_steps, dtype=int)
    state = int(np.argmin(acc))  # flat index node * K + state, the first of equal costs
    for t in range(n_steps - 1, -1, -1):
        path[t] = state // k_states
        if t:
            state = int(back[t, path[t], state % k_states])
    return path


def edge_gaps(graph: MotionGraph, a, b) -> np.ndarray:
    """Gaps of the edges a[k] -> b[k], all at once: each b's run in the destination-sorted edge list
    by binary search, then the first of that run's sources (in any order) equal to a[k]. Raises
    ValueError naming the first pair that has no edge."""
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    lo = np.searchsorted(graph.dst, b, side="left")
    lengths = np.searchsorted(graph.dst, b, side="right") - lo
    # Every edge of every pair's run, flat, beside the pair it is read for.
    pair = np.repeat(np.arange(len(b)), lengths)
    edge = lo[pair] + np.arange(int(lengths.sum())) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    match = np.asarray(graph.src)[edge] == a[pair]
    found, first = np.unique(pair[match], return_index=True)  # a run's edges are in order: its first match
    chosen = np.full(len(b), -1, dtype=np.int64)
    chosen[found] = edge[match][first]
    if (chosen < 0).any():
        k = int(np.flatnonzero(chosen < 0)[0])
        raise ValueError(f"no edge {int(a[k])} -> {int(b[k])} in the motion graph")
    return np.asarray(graph.gap, dtype=np.float64)[chosen]


# Rows of the repetition term's (step x earlier step) table made at once: 512 x a 1-hour song's
# 1800 units is 7 MB a temporary.
REPEAT_ROWS = 512


def path_cost(
    graph, path, node_cost, displacement, turn, weights: SearchWeights | None = None, twin=None, music_repeats=None
):
    """The exact eq. 17 cost of ``path`` and its per-step terms (raises if an edge is missing);
    ``twin`` and ``music_repeats`` as for :func:`viterbi`. Every term is computed for all steps at
    once; only the carry (lambda3) runs step by step, as the search accumulates it."""
    w = weights or SearchWeights()
    path = np.asarray(path, dtype=np.int64)
    n = len(path)
    p = history_length(w.window, n)
    twin = _twins(twin, graph.n_nodes)
    repeats_of = _music_repeats(music_repeats, n)
    terms = {k: np.zeros(n) for k in ("transition", "node", "range", "repetition")}
    if n == 0:
        return 0.0, terms
    # The floor position after each unit: its displacement turned by the heading before it.
    heading = np.r_[0.0, np.cumsum(np.asarray(turn, dtype=np.float64)[path])[:-1]]
    c, s = np.cos(heading), np.sin(heading)
    dx, dz = np.asarray(displacement, dtype=np.float64)[path].T
    position = np.cumsum(np.stack([c * dx + s * dz, -s * dx + c * dz], axis=1), axis=0)
    terms["range"] = w.lambda6 * np.linalg.norm(position, axis=1)
    terms["node"] = np.asarray(node_cost, dtype=np.float64)[np.arange(n), path]
    terms["transition"][1:] = w.lambda4 * edge_gaps(graph, path[:-1], path[1:])
    # Each earlier play of j counts as a repeat once inside the window and song_repeat times
    # anywhere; its mirror image (mate -2 where none: never on a path) mirror_repeat as much;
    # nothing where the music now repeats the music it was played to.
    earlier = np.arange(n)
    for lo in range(0, n, REPEAT_ROWS):
        t = np.arange(lo, min(lo + REPEAT_ROWS, n))[:, None]
        same = (path[None, :] == path[t]) + w.mirror_repeat * (path[None, :] == twin[path[t]])
        weight = ((earlier >= t - p) & (p > 0)) + w.song_repeat
        weight = np.where(earlier < t, weight, 0.0)
        if repeats_of is not None:
            weight = weight * ~repeats_of[t[:, 0]]
        terms["repetition"][t[:, 0]] = w.lambda7 * w.alpha * np.sum(same * weight, axis=1)
    step = terms["transition"] + terms["node"] + terms["range"] + terms["repetition"]
    total = 0.0
    for cost in step.tolist():
        total = w.lambda3 * total + cost
    return float(total), terms


def alternatives(
    graph, node_cost, displacement, turn, k: int, weights: SearchWeights | None = None, twin=None, music_repeats=None
):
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
        result = viterbi(graph, cost, displacement, turn, weights, twin=twin, music_repeats=music_repeats)
        key = tuple(result.path.tolist())
        if key not in seen:
            seen.add(key)
            # Report the path's cost under the original node costs.
            result.cost, result.step_costs = path_cost(
                graph, result.path, node_cost, displacement, turn, weights, twin, music_repeats
            )
            results.append(result)
            if len(results) == k:
                break
        cost[steps, result.path] += penalty
    return results
