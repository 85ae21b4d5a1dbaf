# SPDX-License-Identifier: GPL-3.0-or-later
"""Seeds and crowds (PC-Dance's own, beyond the paper): a seed's dance is the search run on
perturbed costs ("perturb and MAP"), a crowd's dancer pays for the units its earlier dancers play,
and both are measured against the best path's cost."""

import hashlib

import numpy as np

from .costs import spread
from .search.graph import MotionGraph
from .search.viterbi import viterbi


def varied(
    sub: MotionGraph, node_cost: np.ndarray, node_spread: float, keys: np.ndarray, s
) -> tuple[MotionGraph, np.ndarray]:
    """The graph and node costs the search runs on: the true ones for seed 0 (the best dance); for
    any other seed, both perturbed by Gaussian noise drawn from the seed ("perturb and MAP"): each
    node cost by ``variation`` times ``node_spread``, the node costs' typical spread over the units
    (:func:`node_spread`, computed once for the noise and the avoidance), each transition gap by
    ``variation`` times the gaps' standard deviation. Near-best choices trade places, the path's cut
    points among them, so the dance changes while its true cost stays near the best; the result
    reports how near.

    The noise of a node or an edge is a hash of the seed and the units' content (``keys``), not of
    their place in the database, so a seed gives the same dance whatever order the files were in.
    """
    if not s.seed or not s.variation:
        return sub, node_cost
    steps = np.arange(len(node_cost), dtype=np.uint64)[:, None]
    node_noise = hashed_normal(s.seed, keys[None, :], steps) * s.variation * node_spread
    gap_noise = hashed_normal(s.seed, keys[sub.src], keys[sub.dst] ^ np.uint64(0x9E3779B97F4A7C15))
    varied = MotionGraph(
        sub.n_nodes, sub.src, sub.dst, sub.gap + gap_noise * s.variation * spread(sub.gap), sub.natural
    )
    return varied, node_cost + node_noise


def node_spread(node_cost: np.ndarray) -> float:
    """The node costs' typical spread over the units: the median over song units of their standard
    deviation (1 where they do not vary), the scale of the variation's noise and the avoidance."""
    finite = np.where(np.isfinite(node_cost), node_cost, np.nan)
    typical = float(np.nanmedian(np.nanstd(finite, axis=1)))
    return typical if typical > 0 else 1.0


def avoided(searched: np.ndarray, penalty: float, nodes: np.ndarray, n_units: int, avoid) -> np.ndarray:
    """``searched`` [song units, nodes] with ``penalty`` added for each (song unit, unit) that one of
    the ``avoid`` paths (database unit per song unit) plays; units outside ``nodes`` are skipped."""
    column = np.full(n_units, -1)
    column[nodes] = np.arange(len(nodes))
    out = np.array(searched, dtype=np.float64)
    for path in avoid:
        steps = np.arange(min(len(path), len(out)))
        kept = column[np.asarray(path)[steps]]
        out[steps[kept >= 0], kept[kept >= 0]] += penalty
    return out


def best_cost(
    sub: MotionGraph, node_cost, travel, turn, weights, on_step, cache: dict | None, twin=None, music_repeats=None
) -> float:
    """The cost of the best path under the true costs, searched or, with ``cache``, found there."""

    def search():
        return viterbi(sub, node_cost, travel, turn, weights, on_step=on_step, twin=twin, music_repeats=music_repeats)

    if cache is None:
        return search().cost
    digest = hashlib.blake2b(digest_size=16)
    for part in (node_cost, sub.src, sub.dst, sub.gap, sub.natural, travel, turn, twin, music_repeats):
        part = np.asarray(part if part is not None else np.zeros(0))
        # Floats keyed at float32: the same costs computed twice can differ in their last bits (BLAS
        # sums in an order that depends on memory alignment), which made a crowd search the best twice.
        if part.dtype.kind == "f":
            part = part.astype(np.float32)
        digest.update(np.ascontiguousarray(part).tobytes())
    key = (digest.hexdigest(), repr(weights))
    if key not in cache:
        cache[key] = search().cost
    return cache[key]


def unit_keys(positions: np.ndarray) -> np.ndarray:
    """A 64-bit key per unit from its content (positions [N, 60, 22, 3]), for order-free noise."""
    data = np.ascontiguousarray(positions, dtype=np.float32).reshape(len(positions), -1)
    return np.array(
        [int.from_bytes(hashlib.blake2b(row.tobytes(), digest_size=8).digest(), "little") for row in data],
        dtype=np.uint64,
    )


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: a well-spread 64-bit hash of each element."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def hashed_normal(seed: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Standard normal samples, one per element of broadcast(a, b), that depend only on the seed
    and the two uint64 keys (Box-Muller on two hashed uniforms)."""
    with np.errstate(over="ignore"):
        base = _mix(_mix(np.uint64(seed) + np.asarray(a, dtype=np.uint64)) + np.asarray(b, dtype=np.uint64))
        u1 = (_mix(base) >> np.uint64(11)).astype(np.float64) / 2.0**53
        u2 = (_mix(base + np.uint64(1)) >> np.uint64(11)).astype(np.float64) / 2.0**53
    return np.sqrt(-2.0 * np.log1p(-u1)) * np.cos(2.0 * np.pi * u2)
