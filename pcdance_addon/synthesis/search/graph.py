# SPDX-License-Identifier: GPL-3.0-or-later
"""The motion graph (paper eq. 2): an edge i -> j where the transition gap from the last frame of unit
i to the first frame of unit j is at most delta.

The gap is the root-mean-square distance over the 22 joints, in centimetres, between the two poses
in their own floor frames (pelvis above the origin, facing +z; composition re-places each unit where
the previous one ended), plus the same distance between their joint velocities times one frame
(FRAME_SECONDS, 1/30 s): two poses can coincide while moving apart, and a cut there jerks. RMS rather than mean of
norms because it splits into dot products, so all gaps of a block of rows are one matrix product and
no N x N matrix is ever held: rows are processed in blocks and only edges under delta are kept
(at most ``max_out_degree`` per node, the closest).
"""

import functools
import hashlib
import logging
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...formats.database import MotionDatabase, content_hash
from ...timing import FRAME_SECONDS
from ..settings import DELTA

log = logging.getLogger(__name__)

CM = 100.0

BLOCK_ROWS = 1024


@dataclass
class MotionGraph:
    """Edges sorted by destination: ``src[k] -> dst[k]`` with transition gap ``gap[k]`` (cm)."""

    n_nodes: int
    src: np.ndarray
    dst: np.ndarray
    gap: np.ndarray
    natural: np.ndarray  # edge joins consecutive units of one clip

    @property
    def n_edges(self) -> int:
        return int(len(self.src))

    def out_degree(self) -> np.ndarray:
        return np.bincount(self.src, minlength=self.n_nodes)

    def in_degree(self) -> np.ndarray:
        return np.bincount(self.dst, minlength=self.n_nodes)


def pose_vectors(db: MotionDatabase) -> tuple[np.ndarray, np.ndarray]:
    """Flattened (last frame of each unit, first frame of each unit) pose-and-velocity vectors, cm."""
    last = np.concatenate(
        [db.last_pose.reshape(db.n_units, -1), FRAME_SECONDS * db.last_vel.reshape(db.n_units, -1)], 1
    )
    first = np.concatenate(
        [db.first_pose.reshape(db.n_units, -1), FRAME_SECONDS * db.first_vel.reshape(db.n_units, -1)], 1
    )
    return (CM * last).astype(np.float64), (CM * first).astype(np.float64)


def transition_gaps(last: np.ndarray, first: np.ndarray) -> np.ndarray:
    """Gap matrix [len(last), len(first)] (cm): RMS over joints of pose and velocity differences."""
    n_joints = last.shape[1] // 6
    sq = (last * last).sum(1)[:, None] + (first * first).sum(1)[None, :] - 2.0 * last @ first.T
    return np.sqrt(np.maximum(sq, 0.0) / n_joints)


def build_graph(db: MotionDatabase, delta: float = DELTA, max_out_degree: int = 64) -> MotionGraph:
    """All edges with gap <= ``delta`` (cm), plus every natural edge, built in blocks of rows."""
    if db.n_units == 0:
        raise ValueError("the motion database has no units")
    last, first = pose_vectors(db)
    natural_next = np.full(db.n_units, -1)
    follows = (db.clip_index[1:] == db.clip_index[:-1]) & (db.frame_start[1:] == db.frame_end[:-1])
    natural_next[:-1][follows] = np.arange(1, db.n_units)[follows]
    srcs, dsts, gaps = [], [], []
    for lo in range(0, db.n_units, BLOCK_ROWS):
        hi = min(lo + BLOCK_ROWS, db.n_units)
        block = transition_gaps(last[lo:hi], first)
        rows = np.arange(lo, hi)
        block[rows - lo, rows] = np.inf  # a unit never follows itself
        keep = block <= delta
        if max_out_degree and keep.sum(1).max(initial=0) > max_out_degree:
            kth = np.partition(block, max_out_degree - 1, axis=1)[:, max_out_degree - 1 : max_out_degree]
            keep &= block <= kth
        nat = natural_next[lo:hi]
        has_nat = nat >= 0
        keep[np.nonzero(has_nat)[0], nat[has_nat]] = True
        r, c = np.nonzero(keep)
        srcs.append(r + lo)
        dsts.append(c)
        gaps.append(block[r, c])
    src, dst, gap = np.concatenate(srcs), np.concatenate(dsts), np.concatenate(gaps)
    order = np.lexsort((src, dst))
    src, dst, gap = src[order], dst[order], gap[order]
    return MotionGraph(db.n_units, src, dst, gap, natural_next[src] == dst)


def subgraph(graph: MotionGraph, keep: np.ndarray) -> tuple[MotionGraph, np.ndarray]:
    """The graph on the nodes where ``keep`` is True, renumbered; returns it and the kept node ids."""
    nodes = np.nonzero(keep)[0]
    new_id = np.full(graph.n_nodes, -1)
    new_id[nodes] = np.arange(len(nodes))
    mask = keep[graph.src] & keep[graph.dst]
    sub = MotionGraph(
        len(nodes), new_id[graph.src[mask]], new_id[graph.dst[mask]], graph.gap[mask], graph.natural[mask]
    )
    return sub, nodes


def general_set(graph: MotionGraph, fraction: float = 0.1, minimum: int = 16) -> np.ndarray:
    """The predefined general set I^0 (eq. 10): the best-connected nodes, as a boolean mask.

    Rule: rank nodes by min(in-degree, out-degree) (a node is only as useful as its weaker side for
    passing through) and keep the top ``fraction`` of them, at least ``minimum``. Well-connected
    nodes are the neutral, transitional poses many others reach and leave, so with them the kept
    graph stays connected whatever the song selects. Ties (many nodes reach the out-degree cap)
    go to the node whose edges have the smaller mean gap, so the set depends on the motion, not on
    the order of the database's files.
    """
    score = np.minimum(graph.in_degree(), graph.out_degree())
    gap_sum = np.bincount(graph.src, weights=graph.gap, minlength=graph.n_nodes) + np.bincount(
        graph.dst, weights=graph.gap, minlength=graph.n_nodes
    )
    mean_gap = gap_sum / np.maximum(graph.in_degree() + graph.out_degree(), 1)
    count = min(graph.n_nodes, max(minimum, int(np.ceil(fraction * graph.n_nodes))))
    keep = np.zeros(graph.n_nodes, dtype=bool)
    keep[np.lexsort((mean_gap, -score))[:count]] = True
    return keep


def adaptive_nodes(graph: MotionGraph, similarity: np.ndarray, theta: float, general: np.ndarray) -> np.ndarray:
    """Eq. 10: keep node i when ``similarity[i] >= theta`` or i is in the general set, then keep the
    largest strongly connected part of that, so a path of any length exists in what is kept."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    keep = (np.asarray(similarity) >= theta) | general
    sub, nodes = subgraph(graph, keep)
    if sub.n_nodes == 0:
        return keep
    adj = coo_matrix((np.ones(sub.n_edges), (sub.src, sub.dst)), shape=(sub.n_nodes, sub.n_nodes))
    _, labels = connected_components(adj, directed=True, connection="strong")
    sizes = np.bincount(labels)
    biggest = labels == np.argmax(sizes)
    if sizes.max() < 2:
        return np.zeros(graph.n_nodes, dtype=bool)
    out = np.zeros(graph.n_nodes, dtype=bool)
    out[nodes[biggest]] = True
    return out


GRAPH_CACHE_BYTES = 64 * 1024 * 1024  # the default database's graph is about 1 MB
# Part of every cached graph's file name and checked inside it: raised whenever build_graph would
# build a different graph from the same database and settings, so that no older graph is used.
GRAPH_FORMAT = 2


@functools.cache
def graph_code_version(source: Path = Path(__file__)) -> str:
    """A hash of the add-on's version and the graph builder's own code (this module's source): part of
    every cached graph's name and checked inside it, so a graph built by other code, an update's or a
    hand edit's, is built again even where ``GRAPH_FORMAT`` was not raised."""
    from ... import __version__

    return hashlib.sha256(__version__.encode() + b"\0" + Path(source).read_bytes()).hexdigest()[:12]


def cached_graph(db: MotionDatabase, delta: float = DELTA, max_out_degree: int = 64, cache_dir=None):
    """The motion graph of ``db``, built once and kept on disk.

    The cache key is the database's content hash (stored in it at build time, see
    ``database.content_hash``), the two settings, ``GRAPH_FORMAT`` and ``graph_code_version`` (the
    add-on's version and this module's code), so a rebuilt database, another delta or a changed graph
    builder gets its own graph, and nothing hashes the database file on each use. ``cache_dir``
    defaults to ``files.user_cache_dir("graphs")``; in Blender it is the
    extension's user folder. The folder is kept under ``GRAPH_CACHE_BYTES``, the least recently
    used graphs dropped first. A cached file that cannot be read or does not fit the database
    (damaged, truncated, another format) is built anew and written over, with one logged line.
    """
    from ...files import atomic_write, prune_least_recent, user_cache_dir

    folder = Path(cache_dir) if cache_dir else user_cache_dir("graphs")
    key = db.content_sha256 or content_hash(db)  # a database built in memory and never saved has none
    code = graph_code_version()
    path = folder / f"{key[:16]}_d{delta:g}_k{max_out_degree}_v{GRAPH_FORMAT}_{code}.npz"
    if path.exists():
        try:
            graph = _read_graph(path, db.n_units, code)
            os.utime(path)  # its last use, for the size bound
            return graph
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            log.warning("PC-Dance: the cached motion graph %s is unusable (%s); building it again", path, exc)
    graph = build_graph(db, delta, max_out_degree)
    with atomic_write(path) as handle:
        np.savez(
            handle,
            format=GRAPH_FORMAT,
            code=code,
            n_nodes=graph.n_nodes,
            src=graph.src,
            dst=graph.dst,
            gap=graph.gap,
            natural=graph.natural,
        )
    prune_least_recent(folder, GRAPH_CACHE_BYTES)
    return graph


def _read_graph(path: Path, n_units: int, code: str) -> MotionGraph:
    """A cached graph, or ValueError saying why it does not fit a database of ``n_units`` units and
    this code (``graph_code_version``)."""
    with np.load(path, allow_pickle=False) as data:
        if int(data["format"]) != GRAPH_FORMAT:
            raise ValueError(f"format {int(data['format'])}, not {GRAPH_FORMAT}")
        if "code" not in data or str(data["code"]) != code:
            raise ValueError(f"built by graph code {str(data['code']) if 'code' in data else 'of before'}, not {code}")
        n_nodes = int(data["n_nodes"])
        src, dst, gap, natural = (data[name] for name in ("src", "dst", "gap", "natural"))
    if n_nodes != n_units:
        raise ValueError(f"{n_nodes} nodes for a database of {n_units} units")
    if not (len(src) == len(dst) == len(gap) == len(natural)):
        raise ValueError("its edge arrays differ in length")
    if len(src) and (min(src.min(), dst.min()) < 0 or max(src.max(), dst.max()) >= n_nodes):
        raise ValueError("an edge leaves the graph")
    return MotionGraph(n_nodes, src, dst, gap, natural)
