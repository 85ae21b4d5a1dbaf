# SPDX-License-Identifier: GPL-3.0-or-later
"""One step of the eq. 17 search with several path states per node, compiled with numba.

The range (eq. 14) and repetition (eq. 15) terms depend on the whole path, so the best path into a
node is not always the one that best continues: a cheap path that has wandered far from the start
pays for it at every later step. Each node therefore keeps its ``K`` cheapest distinct paths (their
cost, floor position and last nodes), and a step picks, per destination, the ``K`` cheapest
extensions over every (incoming edge, source state). With ``K`` = 1 this is the plain Viterbi of
ref. [11] with the path terms carried along.

A state is one record of ``3 + W + p`` floats: its accumulated cost, its floor position seen from
its own heading (R = P H as a complex number, see search.py), W signature words and the last ``p``
nodes of its path, eq. 15's window (node numbers are exact in a float64). The repetition term
counts a node in that window, and, with a weight of its own, the node's mirror image (its twin): a
clip and its mirror are the same material. For the song-wide count the path before the window is
kept apart, as int32 node numbers (``older``). A long path has a signature in the record: a bit per
node modulo 64 W, over the window and the older entries, so a candidate reads the path only where
its node's or its twin's bit is set.
An entry played where the music is the music now (a chorus come back) does not count at all
(``keep_window``, ``keep_older``). Where a long song would need more of the path than there are
nodes, each state instead keeps how often every node occurs on its path (a uint16 per node,
``counts``), read in one access per candidate (search.repetition_plan chooses).
One record, because a large graph's states do not fit any cache
and every candidate reads its source's states at a random place: one record is a few neighbouring
cache lines, where separate arrays of costs, positions, headings and histories were lines far
apart. For the same reason pass 1 runs a block of destinations ahead of pass 2 and gives prefetch
hints for the records pass 2 may read. On the 10M-edge bench graph (2026-12-15, 2 cores), the
median step went from about 0.19 s to 0.15 s with the one record, the in-kernel initialisation and
the hints together.

Pruning is exact. Per destination, pass 1 reads every edge once and bounds all its candidates from
below: the gap plus the source's floor, the least over its states of the carried cost plus lambda6
(|R| - reach), where reach is the longest |D| of any unit (the reverse triangle inequality on the
range term, |R + D_j| >= |R| - |D_j|; the repetition term is >= 0). The floor is one float per node,
read at random places by pass 1. The bound with |D_j| itself skipped 13 % more edges on the bench
graphs but needs three floats per node; without it the step is 8 to 10 % faster at 100k and 1M edges
and the same at 10M (2026-12-15). Pass 2 first offers the states of the edge with the lowest bound,
then skips every edge whose bound is above the K-th best so far, and every state whose carried cost,
or whose cost without the repetition term, is. Ties are let through and broken by the candidate's
number, so the pruned and the unpruned search agree exactly (tested, ties included).

numba because the step is a loop over edges with a small sorted insert per destination, which numpy
can only do in many passes over the edge list (librosa already brings numba into every install).
Each destination is independent, so the result does not depend on the thread count.
"""

import numpy as np
from numba import prange

from ...compiled import cached_njit
from .prefetch import prefetch

# Pass 1 works in float32 (half the memory traffic), which keeps 24 bits: its few roundings stay
# far inside this relative margin, so an edge is never skipped on a rounding.
SKIP_MARGIN = 1e-5

# Destinations per block of pass 1 ahead of pass 2 (see the loop), and the float64 elements in a
# cache line, the step of the prefetch hints.
BLOCK = 32
LINE = 8
# States larger than this get prefetch hints. make bench on this machine (2 cores, 2 MB level-2
# cache each): 6.4 MB of states 40 % slower with hints, 19 MB the same, 64 MB 18 % faster.
HINT_BYTES = 32 * 2**20

# The fields of a state record: accumulated cost (inf = an empty state), R's x and z, then the
# signature words of the path kept, window and older entries (read as uint64 through a view, none
# where the path kept is short), then eq. 15's window, oldest first (-1 = none).
COST, ROT_X, ROT_Z, SIGNATURE = 0, 1, 2, 3


def _step(
    states,  # [n, K, 3 + W + p] the states' records, ascending cost per node
    bits,  # the same memory as uint64, for the signature words
    n_words,  # W: signature words (0: none)
    seg_start,  # [segments + 1] edge index where each destination's run starts
    seg_node,  # [segments] the destination of each run
    src,  # [E] source node per edge
    gap,  # [E] lambda4 * gap per edge
    gap32,  # the same in 32 bits, for pass 1
    disp,  # [n] complex unit displacement
    disp_abs,  # [n] |displacement|
    turn,  # [n] complex change of heading
    node_cost,  # [n] this step's node cost
    twin,  # [n] each node's mirror image among the nodes (-1: none), counted as a repeat ...
    twin_weight,  # ... this much of one (0: not at all)
    window_weight,  # a repeat in the record's window weighs this much ...
    older,  # [n, K, L] int32: the path before the window, oldest first (-1 = none; L = 0: not kept) ...
    older_weight,  # ... and one there this much (the song-wide count)
    keep_window,  # [p] 1 per window entry, 0 where the music now repeats the music it was played to
    keep_older,  # [L] the same for the older entries
    counts,  # [n, K, C] uint16: how often each node occurs on the state's path (C = 0: not kept) ...
    count_weight,  # ... each occurrence weighing this much
    new_counts,  # output: the new states' counts (C = 0: none)
    new_older,  # output: the new states' older entries
    new_bits,  # output: new_states as uint64
    lambda3,
    lambda6,
    repeat_weight,
    reach,  # the longest |D| of any unit
    prune,
    hint,  # give prefetch hints (worth it only where the records do not fit the cache)
    new_states,  # outputs, written here for every destination of an edge: the new records ...
    best_from,  # ... and [n, K] the state each extends, source node * K + source state (-1: none)
    edge_bound,  # work space, allocated once per search: [E] float32, pass 1's bound per edge,
    floor,  # [n] float32, pass 1's bound on each node's candidates before the gap,
    ceiling_of,  # [n, 2] float32, what the prefetch hints read of a seed,
    seed_edge,  # [segments] int64, pass 1's edge of lowest bound per destination
):
    """One music unit of the search: from each node's K states, the K cheapest extensions into
    every destination, written to ``new_states`` and ``best_from`` (of the destinations with an
    incoming edge: the caller empties the others). ``prune=False`` costs every candidate in full
    (for the tests of the pruning)."""
    n_states = states.shape[1]
    last = n_states - 1
    record = states.shape[2]
    history = SIGNATURE + n_words
    p = record - history
    n_counted = counts.shape[2]
    n_older = older.shape[2]
    # Per node, in 32 bits: the floor pass 1 reads for every edge, and for the prefetch hints the
    # dearest state's carried cost (only if all K states are filled) and the most |R| (= |P|).
    # Pass 1 only chooses the seed, skips edges with a margin (SKIP_MARGIN) and gives hints, so its
    # rounding costs nothing.
    for i in prange(states.shape[0]):
        lowest, most = np.inf, 0.0
        for k in range(n_states):
            if states[i, k, COST] < np.inf:
                radius = np.sqrt(states[i, k, ROT_X] ** 2 + states[i, k, ROT_Z] ** 2)
                lowest = min(lowest, lambda3 * states[i, k, COST] + lambda6 * max(radius - reach, 0.0))
                most = max(most, radius)
        floor[i] = lowest
        ceiling_of[i, 0] = lambda3 * states[i, last, COST] if states[i, last, COST] < np.inf else np.inf
        ceiling_of[i, 1] = most
    # Destinations go in blocks: pass 1 runs over a whole block first and hints the records its
    # edges will read, so that by the time pass 2 reaches a destination they are on their way.
    n_segments = len(seg_node)
    for block in prange((n_segments + BLOCK - 1) // BLOCK):
        block_end = min((block + 1) * BLOCK, n_segments)
        for s in range(block * BLOCK, block_end):
            j = seg_node[s]
            start, end = seg_start[s], seg_start[s + 1]
            lowest_edge = -1
            if prune:
                # Pass 1: a lower bound on every candidate of each edge, kept for pass 2: its
                # source's floor plus the gap. The edge with the lowest bound has its states
                # offered first, so that the K-th best is tight from the start of pass 2. A plain
                # minimum, without branches: this pass reads every edge.
                lowest = np.inf
                for e in range(start, end):
                    bound = floor[src[e]] + gap32[e]
                    edge_bound[e] = bound
                    better = bound < lowest
                    lowest = min(bound, lowest)
                    lowest_edge = e if better else lowest_edge
            seed_edge[s] = lowest_edge
            if hint and prune and lowest_edge >= 0:
                # The records pass 2 may read: the seed's, and those of every edge whose bound is
                # below the seed's dearest state's cost with the range at its most, which the K-th
                # best of pass 2 cannot exceed but by the repetition term (a hint: a guess costs
                # time, never a result).
                i = src[lowest_edge]
                ceiling = ceiling_of[i, 0] + gap32[lowest_edge] + lambda6 * (ceiling_of[i, 1] + disp_abs[j])
                for e in range(start, end):
                    if e == lowest_edge or edge_bound[e] <= ceiling:
                        for line in range(0, n_states * record, LINE):
                            prefetch(states, src[e] * n_states * record + line)
        for s in range(block * BLOCK, block_end):
            j = seg_node[s]
            start, end = seg_start[s], seg_start[s + 1]
            lowest_edge = seed_edge[s]
            best = new_states[j, :, COST]
            for k in range(n_states):
                best[k], best_from[j, k] = np.inf, -1
            # Pass 2: pass 1's edge (position start - 1), then every other edge. With pruning, an edge
            # whose bound is already above the K-th best so far is skipped on pass 1's figure, without
            # reading its source again, and a state whose cost without the repetition term is above it
            # is not counted further.
            # Everything is written out in this one function: a helper that takes the arrays costs
            # numba reference counts per call, which here outweighed the arithmetic several times over.
            for position in range(start - 1 if lowest_edge >= 0 else start, end):
                e = lowest_edge if position < start else position
                if prune and position >= start:
                    bar = best[last]
                    if e == lowest_edge or edge_bound[e] > bar + SKIP_MARGIN * (abs(bar) + 1.0):
                        continue
                i = src[e]
                for k in range(n_states):
                    if states[i, k, COST] == np.inf:
                        break
                    base = lambda3 * states[i, k, COST] + gap[e]
                    if prune and base > best[last]:
                        break  # states are sorted, so every later one is dearer still
                    # The range term, |R + D_j| by hand (numba's complex abs guards against overflow
                    # at twice the cost); the repetition term is >= 0, so a candidate that already
                    # reaches the K-th best here is not counted further.
                    x, y = states[i, k, ROT_X] + disp[j].real, states[i, k, ROT_Z] + disp[j].imag
                    cost = base + lambda6 * np.sqrt(x * x + y * y)
                    if prune and cost > best[last]:
                        continue
                    if repeat_weight > 0.0:
                        mate = int(twin[j]) if twin[j] >= 0 else -3  # -3: never a node, never empty
                        repeats = 0.0
                        # The path (window and older entries) is read only where j or its twin may be
                        # on it: where neither's signature bit is set, neither is (no bit is ever
                        # missed), and most candidates stop at this test.
                        hit = True
                        if n_words:
                            bit = j % (64 * n_words)
                            word = bits[i, k, SIGNATURE + (bit >> 6)]
                            hit = ((word >> np.uint64(bit & 63)) & np.uint64(1)) != 0
                            if not hit and mate >= 0:
                                bit = mate % (64 * n_words)
                                word = bits[i, k, SIGNATURE + (bit >> 6)]
                                hit = ((word >> np.uint64(bit & 63)) & np.uint64(1)) != 0
                        if hit:
                            for q in range(p):
                                entry = states[i, k, history + q]
                                repeats += keep_window[q] * ((entry == j) + twin_weight * (entry == mate))
                            repeats *= window_weight
                            earlier = 0.0
                            for q in range(n_older):
                                entry = older[i, k, q]
                                earlier += keep_older[q] * ((entry == j) + twin_weight * (entry == mate))
                            repeats += older_weight * earlier
                        if n_counted:
                            used = float(counts[i, k, j])
                            if mate >= 0:
                                used += twin_weight * counts[i, k, mate]
                            repeats += count_weight * used
                        cost += repeat_weight * repeats
                    # Equal costs go by the candidate's number, so that the result does not depend on
                    # the order candidates are offered in (the pruning above lets ties through).
                    ident = i * n_states + k
                    if cost < best[last] or (cost == best[last] and ident < best_from[j, last]):
                        slot = last
                        while slot > 0 and (
                            best[slot - 1] > cost or (best[slot - 1] == cost and best_from[j, slot - 1] > ident)
                        ):
                            best[slot], best_from[j, slot] = best[slot - 1], best_from[j, slot - 1]
                            slot -= 1
                        best[slot], best_from[j, slot] = cost, ident
            # The new records. Playing unit j from position P and heading H ends at P + conj(H) D_j,
            # heading H T_j, so R' = (P + conj(H) D_j) H T_j = (R + D_j) T_j: R alone is carried.
            for k in range(n_states):
                if best_from[j, k] < 0:
                    break
                if node_cost[j] == np.inf:  # the node is barred at this step: no state survives
                    best[k], best_from[j, k] = np.inf, -1
                    continue
                i, ki = best_from[j, k] // n_states, best_from[j, k] % n_states
                best[k] += node_cost[j]
                rot = (states[i, ki, ROT_X] + 1j * states[i, ki, ROT_Z] + disp[j]) * turn[j]
                new_states[j, k, ROT_X], new_states[j, k, ROT_Z] = rot.real, rot.imag
                # The window moves on by one; the unit that leaves it (j itself where there is no
                # window) joins the older entries, whose oldest drops out.
                leaving = int(states[i, ki, history]) if p else j
                for q in range(p - 1):
                    new_states[j, k, history + q] = states[i, ki, history + q + 1]
                if p:
                    new_states[j, k, history + p - 1] = j
                # What leaves the path as kept: the oldest older entry, or without older entries the
                # unit that leaves the window (-1: none yet).
                dropped = older[i, ki, 0] if n_older else leaving if p else -1
                if n_older:
                    for q in range(n_older - 1):
                        new_older[j, k, q] = older[i, ki, q + 1]
                    new_older[j, k, n_older - 1] = leaving
                if n_words:
                    # The signature covers the window and the older entries. Where nothing dropped
                    # out (the whole song is kept) j is one more bit; else it is made again from them.
                    for w in range(n_words):
                        # np.uint64(0): a plain 0 would make numba unify the two as float64.
                        new_bits[j, k, SIGNATURE + w] = bits[i, ki, SIGNATURE + w] if dropped < 0 else np.uint64(0)
                    if dropped < 0:
                        bit = j % (64 * n_words)
                        new_bits[j, k, SIGNATURE + (bit >> 6)] |= np.uint64(1) << np.uint64(bit & 63)
                    else:
                        for q in range(p + n_older):
                            node = int(new_states[j, k, history + q]) if q < p else new_older[j, k, q - p]
                            if node >= 0:
                                bit = node % (64 * n_words)
                                new_bits[j, k, SIGNATURE + (bit >> 6)] |= np.uint64(1) << np.uint64(bit & 63)
                if n_counted:
                    for c in range(n_counted):
                        new_counts[j, k, c] = counts[i, ki, c]
                    new_counts[j, k, j] += 1


# Compiled once per machine and package name (kept where NUMBA_CACHE_DIR points, as for librosa).
step = cached_njit(_step, parallel=True, nogil=True)
