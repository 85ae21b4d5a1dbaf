# SPDX-License-Identifier: GPL-3.0-or-later
"""One step of the eq. 17 search with several path states per node, compiled with numba.

The range (eq. 14) and repetition (eq. 15) terms depend on the whole path, so the best path into a
node is not always the one that best continues: a cheap path that has wandered far from the start
pays for it at every later step. Each node therefore keeps its ``K`` cheapest distinct paths (their
cost, floor position, heading and last nodes), and a step picks, per destination, the ``K`` cheapest
extensions over every (incoming edge, source state). With ``K`` = 1 this is the plain Viterbi of
ref. [11] with the path terms carried along.

Pruning is exact. Per destination, pass 1 reads every edge once and bounds all its candidates
from below: the source's cheapest carried cost plus the gap, plus lambda6 times how far |D_j| lies
outside the range of the source states' |P| (the reverse triangle inequality on the range term; the
repetition term is >= 0). Pass 2 first offers the states of the edge with the lowest bound, then
skips every edge whose bound is above the K-th best so far, and every state whose carried cost, or
whose cost without the repetition term, is. Ties are let through and broken by the candidate's
number, so the pruned and the unpruned search agree exactly (tested, ties included).

numba because the step is a loop over edges with a small sorted insert per destination, which numpy
can only do in many passes over the edge list (librosa already brings numba into every install).
Each destination is independent, so the result does not depend on the thread count.
"""

import numpy as np
from numba import njit, prange

# Pass 1 works in float32 (half the memory traffic), which keeps 24 bits: its few roundings stay
# far inside this relative margin, so an edge is never skipped on a rounding.
SKIP_MARGIN = 1e-5


def _step(
    acc,  # [n, K] carried cost per state, ascending per node, inf = empty
    pos,  # [n, K] complex floor position
    head,  # [n, K] complex unit heading
    history,  # [n, K, p] last p nodes of each state's path (-1 = none)
    seg_start,  # [segments + 1] edge index where each destination's run starts
    seg_node,  # [segments] the destination of each run
    src,  # [E] source node per edge
    gap,  # [E] lambda4 * gap per edge
    gap32,  # the same in 32 bits, for pass 1
    disp,  # [n] complex unit displacement
    disp_abs,  # [n] |displacement|
    turn,  # [n] complex change of heading
    node_cost,  # [n] this step's node cost
    lambda3,
    lambda6,
    repeat_weight,
    prune,
    best,  # outputs, [n, K]: the new carried costs (filled with inf by the caller) ...
    best_from,  # ... the state each extends, source node * K + source state (filled with -1) ...
    new_pos,  # ... and the new states' statistics
    new_head,
    new_history,
    edge_bound,  # work space, allocated once per search: [E] float32, pass 1's bound per edge,
    state,  # [n, K, 3] float64, what pass 2 reads of each state,
    lead,  # [n, 3] float32, what pass 1 reads of each node
):
    """One music unit of the search: from each node's K states (acc, pos, head, history), the K
    cheapest extensions into every destination, written to ``best``/``best_from`` and the new
    states' arrays. ``prune=False`` costs every candidate in full (for the tests of the pruning)."""
    n_states = acc.shape[1]
    last = n_states - 1
    p = history.shape[2]
    # What pass 2 reads of a source state, in one record: lambda3 * carried cost and P H (x, z), so
    # that a candidate costs one or two cache lines rather than one per array.
    for i in prange(acc.shape[0]):
        for k in range(n_states):
            rotated = pos[i, k] * head[i, k]
            carried = lambda3 * acc[i, k] if acc[i, k] < np.inf else np.inf  # inf marks an empty state
            state[i, k, 0], state[i, k, 1], state[i, k, 2] = carried, rotated.real, rotated.imag
    # Pass 1 reads, for every edge, a summary of its source's states in 32 bits (12 bytes a node,
    # so that a large graph's still fit the core's cache): the cheapest state's carried cost, and
    # the least and the most |P| over the states. Pass 1 only chooses the seed and skips edges with
    # a margin (SKIP_MARGIN), so its rounding costs nothing.
    for i in prange(acc.shape[0]):
        lead[i, 0] = state[i, 0, 0]
        least, most = np.inf, 0.0
        for k in range(n_states):
            if acc[i, k] < np.inf:
                radius = abs(pos[i, k])
                least, most = min(least, radius), max(most, radius)
        lead[i, 1], lead[i, 2] = least, most
    for s in prange(len(seg_node)):
        j = seg_node[s]
        start, end = seg_start[s], seg_start[s + 1]
        lowest_edge = -1
        if prune:
            # Pass 1: a lower bound on every candidate of each edge, kept for pass 2: the cheapest
            # state's carried cost plus the gap, plus lambda6 times how far |D_j| lies outside the
            # range of its states' |P| (the reverse triangle inequality on the range term). The
            # edge with the lowest bound has its states offered first, so that the K-th best is
            # tight from the start of pass 2. A plain minimum, without branches: this pass reads
            # every edge.
            lowest = np.inf
            for e in range(start, end):
                i = src[e]
                outside = max(lead[i, 1] - disp_abs[j], disp_abs[j] - lead[i, 2], 0.0)
                bound = lead[i, 0] + gap32[e] + lambda6 * outside
                edge_bound[e] = bound
                better = bound < lowest
                lowest = min(bound, lowest)
                lowest_edge = e if better else lowest_edge
        # Pass 2: pass 1's edge (position start - 1), then every other edge. With pruning, an edge
        # whose bound is already above the K-th best so far is skipped on pass 1's figure, without
        # reading its source again, and a state whose cost without the repetition term is above it
        # is not counted further.
        # Everything is written out in this one function: a helper that takes the arrays costs
        # numba reference counts per call, which here outweighed the arithmetic several times over.
        for position in range(start - 1 if lowest_edge >= 0 else start, end):
            e = lowest_edge if position < start else position
            if prune and position >= start:
                bar = best[j, last]
                if e == lowest_edge or edge_bound[e] > bar + SKIP_MARGIN * (abs(bar) + 1.0):
                    continue
            i = src[e]
            for k in range(n_states):
                if state[i, k, 0] == np.inf:
                    break
                base = state[i, k, 0] + gap[e]
                if prune and base > best[j, last]:
                    break  # states are sorted, so every later one is dearer still
                # The range term, |P H + D_j| by hand (numba's complex abs guards against overflow
                # at twice the cost); the repetition term is >= 0, so a candidate that already
                # reaches the K-th best here is not counted further.
                x, y = state[i, k, 1] + disp[j].real, state[i, k, 2] + disp[j].imag
                cost = base + lambda6 * np.sqrt(x * x + y * y)
                if prune and cost > best[j, last]:
                    continue
                if repeat_weight > 0.0:
                    repeats = 0
                    for q in range(p):
                        repeats += history[i, k, q] == j
                    cost += repeat_weight * repeats
                # Equal costs go by the candidate's number, so that the result does not depend on
                # the order candidates are offered in (the pruning above lets ties through).
                ident = i * n_states + k
                if cost < best[j, last] or (cost == best[j, last] and ident < best_from[j, last]):
                    slot = last
                    while slot > 0 and (
                        best[j, slot - 1] > cost or (best[j, slot - 1] == cost and best_from[j, slot - 1] > ident)
                    ):
                        best[j, slot], best_from[j, slot] = best[j, slot - 1], best_from[j, slot - 1]
                        slot -= 1
                    best[j, slot], best_from[j, slot] = cost, ident
        for k in range(n_states):
            if best_from[j, k] < 0:
                break
            if node_cost[j] == np.inf:  # the node is barred at this step: no state survives
                best[j, k], best_from[j, k] = np.inf, -1
                continue
            i, ki = best_from[j, k] // n_states, best_from[j, k] % n_states
            best[j, k] += node_cost[j]
            new_pos[j, k] = pos[i, ki] + np.conj(head[i, ki]) * disp[j]
            new_head[j, k] = head[i, ki] * turn[j]
            for q in range(p - 1):
                new_history[j, k, q] = history[i, ki, q + 1]
            if p:
                new_history[j, k, p - 1] = j


# Compiled once per machine (cache=True keeps it where NUMBA_CACHE_DIR points, as for librosa).
step = njit(cache=True, parallel=True, nogil=True)(_step)
