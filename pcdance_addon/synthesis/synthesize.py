# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Syn (paper section 3.3): from a song's embeddings and a motion database to one dance.

Adaptive graph (eq. 10) -> node costs (eq. 11, 12, 16) -> Viterbi with the path terms (eq. 13-15,
17) -> compose and smooth (section 5.2) -> pull onto the anchor poses. Embeddings come in as arrays;
the encoders that make them are a separate stage.
"""

import hashlib
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import SettingError
from ..formats.database import MotionDatabase, mirror_twins
from ..formats.source_tags import excluded_sources
from ..motion.canonical import CanonicalMotion
from ..motion.features import foot_skating
from ..motion.foot_lock import lock_feet
from ..motion.rotation import blend_offsets, sixd_to_matrix, yaw_matrix, yaw_of
from ..motion.skeleton import forward_kinematics
from ..music.beats import check_tracker
from ..timing import TARGET_FPS, UNIT_FRAMES, UNIT_SECONDS, dance_frame
from .beat_sync import (
    RATE_LIMIT,
    extra_dance,
    music_intervals,
    path_beats,
    plan_warp,
    rate_summary,
    tempo_cost,
    usable_beats,
    warp_motion,
)
from .compose import BLEND_FRAMES, compose
from .costs import (
    CostWeights,
    anchor_similarity,
    consistency,
    consistency_distances,
    energy,
    facing_poses,
    spread,
    stretch,
)
from .graph import MotionGraph, adaptive_nodes, general_set, subgraph
from .search import SearchResult, SearchWeights, alternatives, path_cost, viterbi
from .song_style import FROM_MUSIC, check_style_choice, styled_music


@dataclass
class Anchor:
    """A pose the dance must pass through: a time in the song (s) and canonical local rotations [22, 3, 3]."""

    time: float
    local_rot: np.ndarray
    label: str = ""  # how the user knows it, e.g. "frame 120", for error messages


@dataclass
class SynthesisSettings:
    """Every knob of the synthesis; the defaults are the paper's where it gives one."""

    theta: float = 0.95  # eq. 10: how close to the song a unit must be to stay in the graph
    general_fraction: float = 0.1  # share of well-connected units always kept (I^0)
    delta: float = 20.0  # eq. 2: the largest transition gap (cm) that makes an edge
    cost: CostWeights = field(default_factory=CostWeights)
    search: SearchWeights = field(default_factory=SearchWeights)
    blend_frames: int = BLEND_FRAMES  # compose.py: chosen on the validation songs
    anchor_blend_frames: int = 8
    # Beyond the paper: seed 0 is the best dance; another seed a variation near it (see _varied).
    seed: int = 0
    # Noise on the search's costs, in their spread; 0 to 2. 0.25 kept seeds 1-10 within -1.7 to +3.8 % of
    # the best cost on the demo song, 9 of them more than 10 cm of mean joint distance from it (0.5: up
    # to +10.8 %; 0.25 was chosen over 0.5 on that song, which is not one of the evaluation's).
    variation: float = 0.25
    # Beyond the paper (PC-Dance's own, on by default): time-warp the dance so its motion beats land on
    # the song's beats (beat_sync.py). Off gives the paper's plain 2-s units.
    beat_sync: bool = True
    # The warp plays the dance between 1/rate_limit and rate_limit times as fast as recorded; sqrt(2),
    # the narrowest limit with no tempo a unit's pulse cannot reach (beat_sync.py), not tuned.
    rate_limit: float = RATE_LIMIT
    alternative: int = 0  # 0: the best path; n: the n-th distinct alternative to it
    # Which beat tracker times the dance (music/beats.py TRACKERS); BeatNet's is licence-clean.
    beat_tracker: str = "beatnet"
    # Sources the dance may not use, by tag or name (formats/source_tags.py). The novelty clips (the
    # Macarena, the chicken dance) by default: they filled half of a 5-minute dance (issue "A dance,
    # not a loop"); () keeps every source.
    leave_out: tuple[str, ...] = ("novelty",)
    # Beyond the paper (PC-Dance's own, on by default): hold planted feet where they landed
    # (motion/foot_lock.py), after beat sync and before the anchors, on the canonical skeleton.
    foot_lock: bool = True
    # Beyond the paper: the style the dance is searched for. "music" (the default) is the paper's:
    # the song's own style embeddings. A style name moves them onto that style's centre
    # (song_style.styled_music), for a song the classifier gets wrong or a dance in another style.
    style: str = FROM_MUSIC

    def check(self) -> None:
        """Raise SettingError naming the first setting that cannot work."""
        if not _within(self.general_fraction, 0.0, 1.0):
            raise SettingError("general_fraction", f"{self.general_fraction} is not between 0 and 1")
        if not self.delta > 0 or not np.isfinite(self.delta):
            raise SettingError("delta", f"{self.delta} cm: the transition threshold must be a positive number")
        if not _within(self.variation, 0.0, 2.0):
            raise SettingError("variation", f"{self.variation} is not between 0 and 2")
        check_tracker(self.beat_tracker)
        check_style_choice(self.style)
        if not _within(self.rate_limit, 1.05, 2.0):
            raise SettingError(
                "speed range (rate_limit)",
                f"{self.rate_limit}: beat sync's speed range must be between 1.05 and 2 (default 1.41)",
            )
        for name in ("blend_frames", "anchor_blend_frames", "seed", "alternative"):
            if getattr(self, name) < 0:
                raise SettingError(name, f"{getattr(self, name)} is negative")
        if not _within(self.search.mirror_repeat, 0.0, 1.0):
            raise SettingError(
                "mirror_repeat", f"{self.search.mirror_repeat}: a mirror image counts as 0 to 1 of a repeat"
            )
        if self.search.window != int(self.search.window) or self.search.window < 0:
            raise SettingError(
                "window", f"{self.search.window}: the repetition window is a whole number of units (0: the whole song)"
            )
        for group in (self.cost, self.search):
            for name, value in vars(group).items():
                if not (np.isfinite(value) and value >= 0):
                    raise SettingError(name, f"{value}: cost weights must be finite and zero or positive")


# Blender keeps a FloatProperty in 32 bits, so a limit the panel allows may arrive just outside the
# core's (the speed range's 1.05 is 1.0499999523): the range checks let that rounding through.
FLOAT32_SLACK = 1e-6


def _within(value: float, low: float, high: float) -> bool:
    """Whether ``value`` is finite and in [low, high], up to a 32-bit float's rounding of either limit."""
    return bool(
        np.isfinite(value)
        and low - FLOAT32_SLACK * max(abs(low), 1.0) <= value <= high + FLOAT32_SLACK * max(abs(high), 1.0)
    )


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
    song_seconds = n_units * UNIT_SECONDS
    for a in anchors:
        if not 0.0 <= a.time < song_seconds:
            where = f"{a.label} ({a.time:.2f} s)" if a.label else f"at {a.time:.2f} s"
            raise SettingError("anchor", f"{where} is outside the song (0 to {song_seconds:.2f} s)")

    music_style = styled_music(music_style, s.style)
    nodes, sub, terms = _node_costs(db, graph, music_style, music_rhythm, dance_style, dance_rhythm, anchors, s)
    beats = usable_beats(music_beats, song_seconds) if s.beat_sync else None
    if beats is not None:
        # Beyond the paper: prefer units whose pulse the warp can put on the song's beats.
        terms["tempo"] = s.cost.tempo * tempo_cost(
            db.beat_interval[nodes], music_intervals(beats, n_units), s.rate_limit
        )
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
    node_spread = _node_spread(node_cost)
    keys = unit_keys(db.positions[nodes]) if s.seed else None
    twin = node_twins(db, nodes)
    graph_searched, searched = _varied(sub, node_cost, node_spread, keys, s)
    if len(avoid) and s.variation:
        # Variation times the same spread as the seed's noise: Variation sets how far from the best
        # both may take the dance.
        searched = _avoided(searched, s.variation * node_spread, nodes, db.n_units, avoid)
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
        best = _best_cost(sub, node_cost, travel, turn, s.search, searching, best_costs, twin, music_repeats)
        variation = {"cost": result.cost, "best_cost": best, "percent_above_best": 100.0 * (result.cost - best) / best}
    if progress:
        progress("search", 1.0)
    node_path = result.path
    path = nodes[node_path]
    if s.beat_sync:
        # A dance slower than the song is played faster, so it needs more material than the song is
        # long. The units under the song are the ones searched for it (as with beat sync off); the
        # dance then goes on from the last of them, searched on the last unit's costs.
        extra = int(np.ceil(extra_dance(s.rate_limit) * n_units)) + 1
        tail = _continuation(sub, node_cost[-1], result.path[-1], extra, travel, turn, s.search, twin)
        node_path = np.concatenate([node_path, tail.path])
        path = nodes[node_path]
        result.step_costs = {k: np.concatenate([v, tail.step_costs[k]]) for k, v in result.step_costs.items()}
    composed = compose(db, path, s.blend_frames, on_unit=(lambda f: progress("compose", f)) if progress else None)
    motion, cuts, sync = composed.motion, composed.cuts, {}
    starts = np.arange(len(path)) * float(UNIT_SECONDS)
    if s.beat_sync:
        # The clock passes through every anchor: at its song time the dance plays the frame the search
        # scored for it.
        fixed = [(a.time, dance_frame(a.time) / TARGET_FPS) for a in anchors]
        motion, cuts, sync, starts = _beat_sync(
            db, path, motion, cuts, beats, n_units * UNIT_FRAMES, fixed, s.rate_limit
        )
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
        motion, path, result.step_costs, len(nodes), sub.n_edges, cuts, errors, skating, sync, starts,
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


def _best_cost(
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


def _varied(
    sub: MotionGraph, node_cost: np.ndarray, node_spread: float, keys: np.ndarray, s: SynthesisSettings
) -> tuple[MotionGraph, np.ndarray]:
    """The graph and node costs the search runs on: the true ones for seed 0 (the best dance); for
    any other seed, both perturbed by Gaussian noise drawn from the seed ("perturb and MAP"): each
    node cost by ``variation`` times ``node_spread``, the node costs' typical spread over the units
    (:func:`_node_spread`, computed once for the noise and the avoidance), each transition gap by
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


def _node_spread(node_cost: np.ndarray) -> float:
    """The node costs' typical spread over the units: the median over song units of their standard
    deviation (1 where they do not vary), the scale of the variation's noise and the avoidance."""
    finite = np.where(np.isfinite(node_cost), node_cost, np.nan)
    typical = float(np.nanmedian(np.nanstd(finite, axis=1)))
    return typical if typical > 0 else 1.0


def _avoided(searched: np.ndarray, penalty: float, nodes: np.ndarray, n_units: int, avoid) -> np.ndarray:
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


def _beat_sync(
    db, path, motion: CanonicalMotion, cuts: np.ndarray, beats, n_frames: int, fixed=(), rate_limit=RATE_LIMIT
):
    """The first ``n_frames`` of the song danced from the composed motion of ``path`` warped onto
    the song's ``beats`` (None: no usable beats), the cuts where they now play, a summary, and the
    song second at which each unit that is heard starts. With no usable beats, or a path without
    motion beats, the composed motion plays unwarped, with a warning."""
    song_seconds = n_frames / motion.fps
    warp = None
    if beats is not None:
        times, confidence = path_beats(db.beat_times, db.beat_confidence, path)
        warp = plan_warp(beats, times, song_seconds, motion.duration, confidence, fixed, rate_limit)
    if warp is None:
        if beats is None:
            warning = "the song has no usable beats (silence, speech or free rhythm): the dance keeps plain 2-s units"
        else:
            warning = "the dance's units have no motion beats to put on the song's: the dance keeps plain 2-s units"
        plain = CanonicalMotion(motion.local_rot[:n_frames], motion.root_pos[:n_frames], motion.fps, motion.source)
        heard = 0 if beats is None else len(beats)
        summary = {"matched": 0, "music_beats": heard, "warning": warning}
        return plain, cuts[cuts < n_frames], summary, np.arange(n_frames // UNIT_FRAMES) * float(UNIT_SECONDS)
    warped, times = warp_motion(motion, warp, n_frames)
    played = cuts[cuts / motion.fps < times[-1]]
    moved_cuts = np.searchsorted(times, played / motion.fps).astype(int)
    units = int(np.floor(times[-1] * motion.fps / UNIT_FRAMES)) + 1
    # Unit k starts at dance time k * UNIT_SECONDS; the song reaches it where the clock does.
    starts = np.interp(np.arange(units) * float(UNIT_SECONDS), times, np.arange(n_frames) / motion.fps)
    summary = {"matched": warp.matched, "music_beats": warp.music_beats, **rate_summary(times, motion.fps)}
    return warped, moved_cuts, summary, starts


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
        terms["anchor"] = np.zeros((len(music_style), len(nodes)))
        for a in anchors:
            # The unit and frame that will sit at the anchor's time (beat sync keeps it there), with the
            # rounding the pull uses.
            unit, frame = divmod(dance_frame(a.time), UNIT_FRAMES)
            pose = forward_kinematics(a.local_rot[None], np.zeros((1, 3)))[0]
            sim, _ = anchor_similarity(pose, facing_poses(db.positions[nodes, frame : frame + 1]))
            terms["anchor"][min(unit, len(music_style) - 1)] += s.cost.lambda9 * (1.0 - sim)
    return nodes, sub, terms


def anchor_frames(seconds: float, n_frames: int, fps: float) -> tuple[int, ...]:
    """The frames of a ``fps`` motion that hold an anchor at ``seconds``: its own frame when the time
    is on the grid, else the two around it, so that any time between them (a 24-fps scene frame
    between two 30-fps ones) interpolates between two copies of the pose, which is the pose."""
    x = seconds * fps
    if abs(x - round(x)) < 1e-6 or n_frames < 2:
        return (min(int(round(x)), n_frames - 1),)
    first = min(int(np.floor(x)), n_frames - 2)
    return first, first + 1


def pull_to_anchors(motion: CanonicalMotion, anchors, width: int) -> list:
    """Pull ``motion`` exactly onto every anchor at its time; (before, after) error in cm per anchor
    (before: at the anchor's nearest frame; after: the worst of the frames holding it)."""
    errors = []
    for a in anchors:
        held = anchor_frames(a.time, motion.n_frames, motion.fps)
        before = _anchor_error_cm(motion, dance_frame(a.time, motion.n_frames), a)
        pull_to_pose(motion.local_rot, held[0], a.local_rot, width, hold=len(held))
        errors.append((before, max(_anchor_error_cm(motion, f, a) for f in held)))
    return errors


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


def pull_to_pose(local: np.ndarray, frame: int, target: np.ndarray, width: int, hold: int = 1) -> None:
    """Put frames ``frame .. frame + hold - 1`` exactly onto ``target`` local rotations, and blend
    ``width`` frames on each side towards it (each side from its own end of the hold).

    The pelvis keeps the dance's heading at ``frame`` and takes the anchor's tilt, so the anchor
    sets the body's pose and the dance keeps travelling where it was going.
    """
    target = target.copy()
    target[0] = yaw_matrix(yaw_of(local[frame, 0]) - yaw_of(target[0])) @ target[0]
    last = frame + hold - 1

    def offsets_at(f):
        return np.array(
            [
                (Rotation.from_matrix(local[f, j]).inv() * Rotation.from_matrix(target[j])).as_rotvec()
                for j in range(local.shape[1])
            ]
        )

    before, after = offsets_at(frame), offsets_at(last)  # both from the dance as it was
    left = np.arange(max(0, frame - width), frame + 1)
    blend_offsets(local, left, frame - left, before, width + 1)
    right = np.arange(frame + 1 if hold == 1 else last, min(len(local), last + width + 1))
    blend_offsets(local, right, right - last, after, width + 1)


def _anchor_error_cm(motion: CanonicalMotion, frame: int, anchor: Anchor) -> float:
    """Mean joint distance (cm) between the dance and the anchor pose at ``frame``, both facing +z."""
    pose = forward_kinematics(motion.local_rot[frame : frame + 1], np.zeros((1, 3)))[0]
    want = forward_kinematics(anchor.local_rot[None], np.zeros((1, 3)))[0]
    a, b = facing_poses(pose).reshape(-1, 3), facing_poses(want).reshape(-1, 3)
    return float(100.0 * np.linalg.norm(a - b, axis=1).mean())
