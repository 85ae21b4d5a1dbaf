# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Syn (paper section 3.3): from a song's embeddings and a motion database to one dance.

Adaptive graph (eq. 10) -> node costs (eq. 11, 12, 16) -> Viterbi with the path terms (eq. 13-15,
17) -> compose and smooth (section 5.2) -> pull onto the anchor poses. Embeddings come in as arrays;
the encoders that make them are a separate stage.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import SettingError
from ..formats.database import MotionDatabase, mirror_twins
from ..formats.source_tags import excluded_sources
from ..motion.canonical import CanonicalMotion
from ..motion.features import foot_skating
from ..motion.foot_lock import lock_feet
from ..motion.rotation import sixd_to_matrix, yaw_matrix, yaw_of
from ..timing import TARGET_FPS, UNIT_FRAMES, UNIT_SECONDS, dance_frame
from .anchors import Anchor, anchor_term, check_anchors, pull_to_anchors
from .beat_sync import BeatSync
from .compose import compose
from .costs import consistency, consistency_distances, energy, spread, stretch
from .search.graph import MotionGraph, adaptive_nodes, general_set, subgraph
from .search.viterbi import SearchResult, alternatives, path_cost, viterbi
from .settings import SynthesisSettings
from .song_style import styled_music
from .variation import avoided, best_cost, node_spread, unit_keys, varied


@dataclass
class SynthesisResult:
    motion: CanonicalMotion
    path: np.ndarray  # database unit per song unit
    terms: dict  # per-step cost terms along the path
    kept_nodes: int
    kept_edges: int
    cuts: np.ndarray
    anchor_error_cm: list = field(default_factory=list)  # (before, after) the blend, per anchor
    skating: dict = field(default_factory=dict)  # mean foot sliding (m/s) near cuts and inside units
    beat_sync: dict = field(default_factory=dict)  # matched and music_beats, or a warning why not
    unit_starts: np.ndarray | None = None  # song second at which each unit of path starts playing
    variation: dict = field(default_factory=dict)  # a seed's or alternative's cost against the best
    shares: dict = field(default_factory=dict)  # each term's share of the path's total cost (sums to 1)
    feet: dict = field(default_factory=dict)  # the foot lock's summary (motion.foot_lock), empty when off
    # How far back the song-wide repetition count saw (units) and whether that was the whole song.
    repetition: dict = field(default_factory=dict)


def unit_travel(db: MotionDatabase) -> tuple[np.ndarray, np.ndarray]:
    """Per unit: root travel over the floor (m) in its start facing frame [N, 2], and heading change [N]."""
    pelvis0 = sixd_to_matrix(db.rot6d[:, :, 0, 0])
    pelvis1 = sixd_to_matrix(db.rot6d[:, :, 0, -1])
    yaw0 = yaw_of(pelvis0)
    step = (db.root_pos[:, -1] - db.root_pos[:, 0]).astype(np.float64)
    unturn = yaw_matrix(-yaw0)
    local = np.einsum("nab,nb->na", unturn, step)
    turn = np.angle(np.exp(1j * (yaw_of(pelvis1) - yaw0)))
    return local[:, [0, 2]], turn


def synthesize(
    db: MotionDatabase,
    graph: MotionGraph,
    music_style: np.ndarray,
    music_rhythm: np.ndarray,
    dance_style: np.ndarray,
    dance_rhythm: np.ndarray,
    anchors: list[Anchor] = (),
    settings: SynthesisSettings | None = None,
    music_beats: np.ndarray | None = None,
    progress=None,
    avoid=(),
    best_costs: dict | None = None,
    music_intensity: np.ndarray | None = None,
    music_repeats: np.ndarray | None = None,
) -> SynthesisResult:
    """One dance as long as the song (one database unit per song unit).

    ``best_costs``: a dict shared by dances of one song (a crowd's): the best path's cost, which a
    varied dance is measured against, is kept there by what it depends on (the true node costs, the
    graph and the search weights) and searched once instead of once per dance.

    ``avoid``: paths (database unit per song unit) of dances this one should differ from, a crowd's
    earlier dancers: the search pays Variation times the node costs' typical spread for a unit at a
    song unit where one of them plays it (the reported cost and variation are the true ones, without
    it). With Variation 0 nothing is avoided.

    ``progress(stage, fraction)`` is called per music unit in the search and per unit in the
    composition ("search", "compose"); raising from it (a cancel) stops the work there.

    With ``settings.beat_sync`` the composed dance is time-warped onto ``music_beats`` (s) before
    the anchors are pulled in, so the anchors land exactly on their frames whatever the warp did.

    ``music_intensity``: each song unit's loudness rank (music.features.unit_intensity), which the
    energy term matches with the units' motion intensity; None leaves the term out.
    ``music_repeats`` [song units, song units]: where the song repeats itself (music.structure), so
    the dance may repeat there too; None: nowhere.
    """
    s = settings or SynthesisSettings()
    s.check()
    searching = (lambda f: progress("search", f)) if progress else None
    n_units = len(music_style)
    if n_units == 0:
        raise SettingError("song", "the song has no units")
    if db.n_units == 0 or graph.n_nodes != db.n_units:
        raise SettingError("motion database", "is empty or does not match its motion graph")
    check_anchors(anchors, n_units * UNIT_SECONDS)

    music_style = styled_music(music_style, s.style)
    nodes, sub, terms = _node_costs(db, graph, music_style, music_rhythm, dance_style, dance_rhythm, anchors, s)
    sync = BeatSync(music_beats, n_units, s.rate_limit) if s.beat_sync else None
    tempo = sync.tempo_term(db.beat_interval[nodes]) if sync else None
    if tempo is not None:
        # Beyond the paper: prefer units whose pulse the warp can put on the song's beats.
        terms["tempo"] = s.cost.tempo * tempo
    if music_intensity is not None and s.cost.energy:
        if len(music_intensity) != n_units:
            raise SettingError("music intensity", f"has {len(music_intensity)} units for a song of {n_units}")
        # Beyond the paper: loud passages get lively units, quiet ones calm units (costs.energy).
        terms["energy"] = s.cost.energy * energy(music_intensity, db.intensity[nodes])
    node_cost = sum(np.broadcast_to(t, (n_units, len(nodes))) for t in terms.values())
    if not np.isfinite(node_cost).any(axis=1).all():
        raise SettingError("cost weights", "make every cost infinite at some unit")
    # The path terms in spreads too: the gaps (cm) by theirs, the travel (m) by the median unit's.
    sub = MotionGraph(sub.n_nodes, sub.src, sub.dst, sub.gap / spread(sub.gap), sub.natural)
    travel, turn = (v[nodes] for v in unit_travel(db))
    travel = travel / max(float(np.median(np.linalg.norm(travel, axis=1))), 1e-3)
    spread_of_nodes = node_spread(node_cost)
    keys = unit_keys(db.positions[nodes]) if s.seed else None
    twin = node_twins(db, nodes)
    graph_searched, searched = varied(sub, node_cost, spread_of_nodes, keys, s)
    if len(avoid) and s.variation:
        # Variation times the same spread as the seed's noise: Variation sets how far from the best
        # both may take the dance.
        searched = avoided(searched, s.variation * spread_of_nodes, nodes, db.n_units, avoid)
    if s.alternative:
        found = alternatives(graph_searched, searched, travel, turn, s.alternative + 1, s.search, twin, music_repeats)
        # A small graph may have fewer distinct paths than asked for: take the last one found.
        result = found[min(s.alternative, len(found) - 1)]
    else:
        result = viterbi(
            graph_searched, searched, travel, turn, s.search, on_step=searching, twin=twin, music_repeats=music_repeats
        )
    variation = {}
    if searched is not node_cost or s.alternative:
        # What the variation costs: the path's cost under the true node costs against the best path's.
        result.cost, result.step_costs = path_cost(
            sub, result.path, node_cost, travel, turn, s.search, twin, music_repeats
        )
        best = best_cost(sub, node_cost, travel, turn, s.search, searching, best_costs, twin, music_repeats)
        variation = {"cost": result.cost, "best_cost": best, "percent_above_best": 100.0 * (result.cost - best) / best}
    if progress:
        progress("search", 1.0)
    node_path = result.path
    path = nodes[node_path]
    if sync:
        # The units under the song are the ones searched for it (as with beat sync off); the dance
        # then goes on from the last of them, searched on the last unit's costs, for the warp.
        tail = _continuation(sub, node_cost[-1], result.path[-1], sync.extra_units(), travel, turn, s.search, twin)
        node_path = np.concatenate([node_path, tail.path])
        path = nodes[node_path]
        result.step_costs = {k: np.concatenate([v, tail.step_costs[k]]) for k, v in result.step_costs.items()}
    composed = compose(db, path, s.blend_frames, on_unit=(lambda f: progress("compose", f)) if progress else None)
    motion, cuts, synced = composed.motion, composed.cuts, {}
    starts = np.arange(len(path)) * float(UNIT_SECONDS)
    if sync:
        # The clock passes through every anchor: at its song time the dance plays the frame the search
        # scored for it.
        fixed = [(a.time, dance_frame(a.time) / TARGET_FPS) for a in anchors]
        motion, cuts, synced, starts = sync.warp(db, path, motion, cuts, n_units * UNIT_FRAMES, fixed)
        # The search ran past the song; keep the units that are heard, with their terms.
        path = path[: len(starts)]
        result.step_costs = {k: v[: len(path)] for k, v in result.step_costs.items()}
    shares = term_shares(terms, node_path[: len(path)], result.step_costs)
    repetition = {"looked_back": result.looked_back, "exact": result.exact_repetition, "note": result.repetition_note}
    feet = {}
    if s.foot_lock:
        # After the warp (it decides when a foot lands; the lock only where) and before the anchors
        # (they are exact, and a leg they set is theirs).
        motion, feet = lock_feet(motion)
    errors = pull_to_anchors(motion, anchors, s.anchor_blend_frames)
    skating = skating_near_cuts(motion, cuts, s.blend_frames)
    return SynthesisResult(
        motion, path, result.step_costs, len(nodes), sub.n_edges, cuts, errors, skating, synced, starts,
        variation, shares, feet, repetition,
    )  # fmt: skip


def term_shares(node_terms: dict, node_path: np.ndarray, step_costs: dict) -> dict:
    """Each term's share of the path's total cost: the node terms by name along ``node_path`` (steps
    past the song use the song's last unit's costs, as the search did) and the path terms."""
    steps = np.arange(len(node_path))
    totals = {}
    for name, term in node_terms.items():
        term = np.atleast_2d(term)  # a term the same for every song unit has one row
        totals[name] = float(term[np.minimum(steps, len(term) - 1), node_path].sum())
    for name in ("transition", "range", "repetition"):
        totals[name] = float(np.sum(step_costs[name]))
    whole = sum(totals.values())
    return {k: v / whole for k, v in totals.items()} if whole else {}


def node_twins(db: MotionDatabase, nodes: np.ndarray) -> np.ndarray:
    """Each search node's mirror image as a node number (-1: none, or its twin is not a node)."""
    position = np.full(db.n_units, -1, dtype=np.int64)
    position[nodes] = np.arange(len(nodes))
    twins = mirror_twins(db)[nodes]
    return np.where(twins >= 0, position[np.maximum(twins, 0)], -1)


def _continuation(sub, last_cost, last_node: int, steps: int, travel, turn, weights, twin=None) -> SearchResult:
    """``steps`` more nodes of ``sub`` after ``last_node``, searched on the node costs ``last_cost``,
    with their per-step terms."""
    cost = np.repeat(last_cost[None], steps + 1, axis=0)
    cost[0] = np.inf
    cost[0, last_node] = 0.0  # the continuation starts where the dance is
    found = viterbi(sub, cost, travel, turn, weights, twin=twin)
    found.path = found.path[1:]
    found.step_costs = {k: v[1:] for k, v in found.step_costs.items()}
    return found


def _node_costs(db, graph, music_style, music_rhythm, dance_style, dance_rhythm, anchors, s):
    """The kept nodes (eq. 10), their subgraph and the node terms of eq. 17 by name, each
    broadcastable to [song units, kept nodes]: consistency, limb stretch and the anchors."""
    style_distance, rhythm_distance = consistency_distances(music_style, music_rhythm, dance_style, dance_rhythm)
    similarity = _song_similarity(music_style, dance_style)
    allowed = np.ones(db.n_units, dtype=bool)
    if s.leave_out:
        # Left-out sources never enter the graph the search runs on, so what is kept stays connected.
        allowed = ~np.asarray(excluded_sources(db.sources, s.leave_out))[db.source_index]
        similarity = np.where(allowed, similarity, -np.inf)
    keep = adaptive_nodes(graph, similarity, s.theta, general_set(graph, s.general_fraction) & allowed)
    if not keep.any() and s.leave_out:
        raise SettingError(
            "leave out sources", f"without {', '.join(s.leave_out)} no two units left can follow each other"
        )
    if not keep.any():
        raise SettingError("motion database", "its motion graph has no two units that can follow each other")
    sub, nodes = subgraph(graph, keep)
    terms = {
        "consistency": s.cost.lambda5 * consistency(style_distance[:, nodes], rhythm_distance[:, nodes], s.cost),
        "stretch": s.cost.lambda8 * stretch(db.liveness[nodes], s.cost)[None],
    }
    if anchors:
        terms["anchor"] = anchor_term(anchors, db.positions[nodes], len(music_style), s.cost.lambda9)
    return nodes, sub, terms


def skating_near_cuts(motion: CanonicalMotion, cuts: np.ndarray, width: int) -> dict:
    """Mean foot sliding speed (m/s) within ``width`` frames of a cut, and everywhere else."""
    slide = foot_skating(motion.positions(), motion.fps)
    near = np.zeros(len(slide), dtype=bool)
    for cut in cuts:
        near[max(0, cut - width - 1) : cut + width] = True
    return {
        "near_cuts": float(slide[near].mean()) if near.any() else 0.0,
        "inside_units": float(slide[~near].mean()) if (~near).any() else 0.0,
    }


def _song_similarity(music_style: np.ndarray, dance_style: np.ndarray) -> np.ndarray:
    """S0 of eq. 10 per node: its best cosine similarity to any of the song's units."""
    m = music_style / np.maximum(np.linalg.norm(music_style, axis=1, keepdims=True), 1e-9)
    d = dance_style / np.maximum(np.linalg.norm(dance_style, axis=1, keepdims=True), 1e-9)
    return (d @ m.T).max(axis=1)
