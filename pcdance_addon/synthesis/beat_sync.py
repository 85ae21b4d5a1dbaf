# SPDX-License-Identifier: GPL-3.0-or-later
"""Beat-synchronous composition: time-warp the composed dance so that its motion beats land on the song's beats.

Beyond the paper (docs/architecture.md, "Beyond the paper"; Kim, Park and Shin 2003, the paper's
ref. [15]). In: the composed 30-fps dance, its motion beats, the song's beats. Out: the same dance
played on a monotone clock ``s(t)`` (source seconds at song second ``t``).

The dance's motion beats are the ones its database units carry (found on the whole source clip
when the database was built, :func:`path_beats`), not found again in the composed dance, whose
blends at cuts make dips of their own.

How the warp is chosen:
- Every pair (music beat, motion beat) is a candidate knot. A dynamic programme picks the
  increasing chain of knots with the most music beats matched (each match weighted by the motion
  beat's confidence, between 0.5 and 1), from (0, 0), where each step between
  knots plays the dance at a rate (source s per song s) within :func:`knot_rates`, and prefers rates
  near 1. The end is free: the composition hands the warp a little more dance than song. A step
  may skip music beats or motion beats, which is how half and double time come in: a dance
  stepping on every other beat matches every other one.
- ``s(t)`` passes through the knots at PCHIP's rates there, as a quintic Hermite curve whose rate
  does not change across a knot (:meth:`BeatWarp.curve`): continuous in value and rate everywhere,
  cuts included, so the warp never jerks the speed at a unit boundary. The curve can overshoot the
  knots' rates inside an interval, so knots are kept a little inside the rate bounds, the sampled
  rate is clipped to them, and the time the clipping loses is given back within each interval
  before the rate is integrated (:meth:`BeatWarp.dance_times`).
- The rate bounds are 1/sqrt(2) to sqrt(2) (``RATE_LIMIT``): the narrowest symmetric bounds under
  which a unit of any pulse can reach a song of any tempo at one of the three levels. A unit whose
  pulse is q times the song's tempo steps on the beat at rates 1/q, in half time at 1/(2q), in double
  time at 2/q; with bounds [1/L, L] the three cover q in [1/L, L], [1/(2L), L/2] and [2/L, 2L], which
  leave no gap between them only when L >= sqrt(2). At the earlier 0.8 to 1.25, a unit between 0.625
  and 0.8 of the song's tempo could reach it at no level: under a 120-bpm song, 52 % of the default
  database's units with a pulse reached it at none (42 % in that gap, 75 to 96 bpm); at sqrt(2),
  2.5 % (slower than 43 bpm). On the validation songs sqrt(2) did better on every figure (README,
  "On the beat": ``python -m tools.checks.check_rate_limit``).

The search is told which units can reach the song's beats at all: :func:`tempo_cost`, a node cost
term that is zero for a unit whose pulse matches the song's tempo (or twice it), grows to one at
the rate bounds, and costs a half-time pulse one half, since half time puts a step on only every
other beat.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BPoly, PchipInterpolator

from ..compiled import cached_njit
from ..motion.canonical import CanonicalMotion
from ..motion.rotation import resample_linear_at, resample_rotations_at
from ..timing import UNIT_FRAMES, UNIT_SECONDS
from .settings import RATE_LIMIT

KNOT_MARGIN = 1.025  # knots keep this far inside the bounds, so the smooth curve through them stays within


def rate_bounds(limit: float = RATE_LIMIT) -> tuple[float, float]:
    """The warp's rate bounds (source s per song s) for a rate limit: 1/limit to limit."""
    return 1.0 / limit, limit


def knot_rates(limit: float = RATE_LIMIT) -> tuple[float, float]:
    """The rates a step between knots may take: the bounds, ``KNOT_MARGIN`` inside them."""
    return KNOT_MARGIN / limit, limit / KNOT_MARGIN


def extra_dance(limit: float = RATE_LIMIT) -> float:
    """The share more dance than song the composition hands the warp: enough to play it at the limit."""
    return limit - 1.0


RATE_BOUNDS = rate_bounds()
KNOT_RATE = knot_rates()
LOOKAHEAD = 6  # beats a step may skip on either side (half and double time need 2)
# The chain's programme is over every (music beat, motion beat) pair, so its memory grows with the
# square of the song: an hour took 2.4 GB in it. Longer stretches are planned 5 minutes at a time,
# each piece seeing 30 s past its end (so its last knots are chosen with what follows in view) and
# the next starting from the last knot kept. A song up to PIECE_SECONDS is planned whole, as before.
PIECE_SECONDS = 300.0
PIECE_OVERLAP_SECONDS = 30.0
RATE_PENALTY = 2.0  # per unit of |log rate|, against 0.5 to 1 per matched beat
MIN_BEATS = 4  # fewer music beats than this is "no usable beats"
CLOCK_PASSES = 6  # corrections of the clock's drift at the knots (see BeatWarp.dance_times)
# Tempo cost: dance beats per music beat, and what each costs when the rates match exactly.
PULSE_RATIOS = ((1.0, 0.0), (0.5, 0.0), (2.0, 0.5))  # on the beat, double time, half time
TEMPO_COST_CAP = 2.0  # a unit with no pulse, or one far from every ratio


@dataclass
class BeatWarp:
    """A monotone clock from song time to dance time, through the matched beats."""

    knots_song: np.ndarray  # s, increasing: (0, matched music beats..., song end)
    knots_dance: np.ndarray  # s, increasing: where the dance is at those times
    matched: int  # music beats with a motion beat put on them
    music_beats: int
    rate_limit: float = RATE_LIMIT

    def curve(self):
        """s(t) through the knots at PCHIP's rates there, with no change of rate at a knot (a quintic
        Hermite with zero second derivative): a speed minimum under a changing rate moves off its
        time, by up to tens of ms for a shallow one, so the rate is held steady across each beat."""
        rates = PchipInterpolator(self.knots_song, self.knots_dance).derivative()(self.knots_song)
        values = np.stack([self.knots_dance, rates, np.zeros_like(rates)], axis=1)
        return BPoly.from_derivatives(self.knots_song, values, extrapolate=True)

    def dance_times(self, song_times: np.ndarray, fps: float) -> np.ndarray:
        """Dance time (s) at each of ``song_times`` (an evenly spaced grid at ``fps``), rate bounded.

        Clipping the curve's rate to the bounds loses a little time wherever the curve overshoots,
        and an integrated clock keeps every loss: measured on a 162-s song, the clock reached the
        later knots up to 29 ms late, enough to take a motion beat off its music beat. So each
        interval between knots gets back the time it lost, spread over the interval in proportion
        to a bump that is zero and flat at the knots (the rate stays steady across the beats) times
        the room left below or above the bound, which keeps the rate within the bounds.
        """
        curve = self.curve()
        bounds = rate_bounds(self.rate_limit)
        rate = np.clip(curve.derivative()(song_times), *bounds)
        start = curve(song_times[0])
        inner = (self.knots_song > song_times[0]) & (self.knots_song < song_times[-1])
        at, want = self.knots_song[inner], self.knots_dance[inner]
        edges = np.concatenate([[song_times[0]], at])
        interval = np.searchsorted(edges, song_times, side="right") - 1  # the knot interval of each sample
        for _ in range(CLOCK_PASSES):
            clock = _integrate(rate, start, fps)
            error = np.interp(at, song_times, clock) - want
            if len(at) == 0 or np.abs(error).max() < 1e-4:
                break
            gained = np.diff(np.concatenate([[0.0], error]))  # s of dance time each interval ran ahead
            for k in np.flatnonzero(np.abs(gained) >= 1e-5):
                frames = np.flatnonzero(interval == k)
                if len(frames) < 3:
                    continue
                u = (song_times[frames] - edges[k]) / max(at[k] - edges[k], 1e-9)
                room = rate[frames] - bounds[0] if gained[k] > 0 else bounds[1] - rate[frames]
                weight = np.sin(np.pi * np.clip(u, 0.0, 1.0)) ** 2 * room
                if weight.sum() > 1e-12:
                    rate[frames] -= gained[k] * weight / (weight.sum() / fps)
            rate = np.clip(rate, *bounds)
        return _integrate(rate, start, fps)


def _integrate(rate: np.ndarray, start: float, fps: float) -> np.ndarray:
    """The clock whose rate on an evenly spaced grid at ``fps`` is ``rate`` (trapezoid), from ``start``."""
    return start + np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) / fps)])


def usable_beats(music_beats, song_seconds: float) -> np.ndarray | None:
    """The song's beats inside it, sorted, or None when there are too few to dance on."""
    music = np.sort(np.asarray(music_beats if music_beats is not None else [], dtype=np.float64))
    music = music[(music > 0) & (music < song_seconds)]
    return music if len(music) >= MIN_BEATS else None


def path_beats(beat_times: np.ndarray, beat_confidence: np.ndarray, path) -> tuple[np.ndarray, np.ndarray]:
    """The motion beats of the units of ``path`` played one after another (``UNIT_SECONDS`` each):
    times in the composed dance (s) and their confidences. ``beat_times`` [N, B] holds each
    database unit's beats from its start, -1 where there is none."""
    times, confidence = beat_times[path], beat_confidence[path]
    starts = np.arange(len(path))[:, None] * UNIT_SECONDS
    valid = times >= 0
    return (times + starts)[valid].astype(np.float64), confidence[valid].astype(np.float64)


def music_intervals(music: np.ndarray, n_units: int) -> np.ndarray:
    """The song's beat interval (s) around every unit: the median gap between its beats from one
    second before the unit to one second after it, or the song's median where there are too few."""
    overall = float(np.median(np.diff(music)))
    out = np.full(n_units, overall)
    for j in range(n_units):
        near = music[(music >= j * UNIT_SECONDS - 1.0) & (music < (j + 1) * UNIT_SECONDS + 1.0)]
        if len(near) >= 3:
            out[j] = np.median(np.diff(near))
    return out


def tempo_cost(unit_interval: np.ndarray, song_interval: np.ndarray, rate_limit: float = RATE_LIMIT) -> np.ndarray:
    """[song units, database units]: how far each unit's pulse is from what the song's beats at
    each song unit need, in multiples of the warp's rate limit (see the module docstring)."""
    unit = np.asarray(unit_interval, dtype=np.float64)[None, :]
    song = np.asarray(song_interval, dtype=np.float64)[:, None]
    bound = np.log(rate_limit)
    with np.errstate(divide="ignore"):
        # A unit without a pulse (interval 0) gets -inf logs, hence the cap below.
        log_ratio = np.log(unit) - np.log(song)
    cost = np.full(np.broadcast_shapes(unit.shape, song.shape), TEMPO_COST_CAP)
    for ratio, bias in PULSE_RATIOS:
        cost = np.minimum(cost, np.abs(log_ratio - np.log(ratio)) / bound + bias)
    return np.minimum(cost, TEMPO_COST_CAP)


def plan_warp(
    music_beats,
    motion_beats,
    song_seconds: float,
    dance_seconds: float,
    motion_confidence=None,
    fixed=(),
    rate_limit: float = RATE_LIMIT,
) -> BeatWarp | None:
    """The warp that puts the most motion beats on music beats within the rate bounds, or None when
    the song has too few beats (silence, speech, free rhythm) or the dance none to move.

    ``dance_seconds`` may exceed ``song_seconds``: a dance a little slower than the song is played
    a little faster all along and uses more of the composed material; its end is left free.
    ``motion_confidence`` (one per motion beat, in [0, 1]; default all 1) weighs each match.
    ``fixed`` are (song s, dance s) knots the clock must pass through, an anchor's time and the
    dance time the search scored for it: the chain is planned between them, piece by piece.
    ``rate_limit``: the dance plays between 1/rate_limit and rate_limit times as fast as recorded.
    """
    music = usable_beats(music_beats, song_seconds)
    motion = np.asarray(motion_beats, dtype=np.float64)
    weight = np.ones(len(motion)) if motion_confidence is None else np.asarray(motion_confidence, dtype=np.float64)
    order = np.argsort(motion, kind="stable")
    motion, weight = motion[order], weight[order]
    inside = (motion > 0) & (motion < dance_seconds)
    motion, gain = motion[inside], 0.5 + 0.5 * np.clip(weight[inside], 0.0, 1.0)
    if music is None or len(motion) < 2:
        return None
    knots_song, knots_dance, matched = [0.0], [0.0], 0
    ends = sorted((float(a), float(b)) for a, b in fixed if 0.0 < a < song_seconds)
    for end in [*ends, None]:
        s0, d0 = knots_song[-1], knots_dance[-1]
        s1 = end[0] if end else song_seconds
        # Beats strictly inside the piece, clear of a fixed end (a knot there would be a second one).
        while s1 - s0 > PIECE_SECONDS + PIECE_OVERLAP_SECONDS:
            # A long stretch: the next 5 minutes and 30 s past them, their knots kept to the 5 minutes.
            reach = s0 + PIECE_SECONDS + PIECE_OVERLAP_SECONDS
            m_in = (music > s0 + 1e-6) & (music < reach)
            j_in = (motion > d0 + 1e-6) & (motion < d0 + (reach - s0) * knot_rates(rate_limit)[1])
            chain = _chain(
                music[m_in], motion[j_in], gain[j_in], (s0, d0), None, song_seconds, dance_seconds, rate_limit
            )
            kept = [k for k, t in enumerate(chain[0]) if t <= s0 + PIECE_SECONDS]
            if not kept:
                break  # nothing to hold on to in this piece: the rest is planned whole
            knots_song += [chain[0][k] for k in kept]
            knots_dance += [chain[1][k] for k in kept]
            matched += len(kept)
            s0, d0 = knots_song[-1], knots_dance[-1]
        m_in = (music > s0 + 1e-6) & (music < s1 - (0.05 if end else 1e-6))
        j_in = (motion > d0 + 1e-6) & (motion < (end[1] - 0.05 if end else dance_seconds))
        chain = _chain(music[m_in], motion[j_in], gain[j_in], (s0, d0), end, song_seconds, dance_seconds, rate_limit)
        knots_song += chain[0]
        knots_dance += chain[1]
        matched += len(chain[0])
        if end:
            knots_song.append(end[0])
            knots_dance.append(end[1])
    if matched == 0 and not ends:
        return None
    if song_seconds > knots_song[-1]:
        # Past the last knot the dance plays on at rate 1, or as fast as the material left allows.
        rest = song_seconds - knots_song[-1]
        rate = min(1.0, (dance_seconds - knots_dance[-1]) / rest)
        knots_song.append(song_seconds)
        knots_dance.append(knots_dance[-1] + max(rate, knot_rates(rate_limit)[0]) * rest)
    return BeatWarp(np.array(knots_song), np.array(knots_dance), matched, len(music), rate_limit)


def _chain(music, motion, gain, start, end, song_seconds, dance_seconds, rate_limit) -> tuple[list, list]:
    """The best chain of (music beat, motion beat) knots from ``start`` (song s, dance s): the most
    matches (each worth its ``gain``) less the rate penalty, every step within ``knot_rates``. It
    must reach the fixed knot ``end`` within the rate bounds, or, when ``end`` is None, be able to
    play on to the song's end. Returns the knots' song and dance times (empty when none fits)."""
    n_music, n_motion = len(music), len(motion)
    if n_music == 0 or n_motion == 0:
        return [], []
    knot_lo, knot_hi = knot_rates(rate_limit)
    lo_rate, hi_rate = np.log(knot_lo), np.log(knot_hi)
    s0, d0 = start
    # score[i, j]: best chain ending with music beat i on motion beat j. It starts from ``start``
    # at a rate within the bounds.
    with np.errstate(divide="ignore", invalid="ignore"):
        start_rate = np.log((motion[None, :] - d0) / (music[:, None] - s0))
    score = np.where(
        (start_rate >= lo_rate) & (start_rate <= hi_rate), gain[None, :] - RATE_PENALTY * np.abs(start_rate), -np.inf
    )
    back = np.full((n_music, n_motion, 2), -1, dtype=np.int64)
    chain_steps(music, motion, gain, score, back, LOOKAHEAD, lo_rate, hi_rate, RATE_PENALTY)
    if end is None:
        # The chain must be able to play on from its last knot to the song's end within the bounds.
        finish = motion[None, :] + (song_seconds - music[:, None]) * knot_lo <= dance_seconds
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            end_rate = np.log((end[1] - motion[None, :]) / (end[0] - music[:, None]))
        finish = (end_rate >= lo_rate) & (end_rate <= hi_rate)
    score = np.where(finish, score, -np.inf)
    if not np.isfinite(score).any():
        return [], []
    i, j = np.unravel_index(int(np.argmax(score)), score.shape)
    chain = [(int(i), int(j))]
    while back[chain[-1]][0] >= 0:
        chain.append(tuple(int(v) for v in back[chain[-1]]))
    chain = chain[::-1]
    return [float(music[a]) for a, _ in chain], [float(motion[b]) for _, b in chain]


def _chain_steps(music, motion, gain, score, back, lookahead, lo_rate, hi_rate, rate_penalty):
    """The chain's dynamic programme, in place: for every music beat i and motion beat j, the best
    chain that steps to (i, j) from (i - di, j - dj), di and dj up to ``lookahead``, at a rate within
    [lo_rate, hi_rate] (logs), each match worth its gain less the rate penalty. Ties keep the first
    step found (di, then dj, in increasing order). Compiled: this loop over beat pairs was most of
    beat sync's time in Python."""
    n_music, n_motion = score.shape
    for i in range(1, n_music):
        for di in range(1, min(lookahead, i) + 1):
            span_song = music[i] - music[i - di]
            for dj in range(1, min(lookahead, n_motion - 1) + 1):
                for j in range(dj, n_motion):
                    log_rate = np.log((motion[j] - motion[j - dj]) / span_song)
                    if not (lo_rate <= log_rate <= hi_rate):
                        continue
                    candidate = score[i - di, j - dj] + gain[j] - rate_penalty * abs(log_rate)
                    if candidate > score[i, j]:
                        score[i, j] = candidate
                        back[i, j, 0] = i - di
                        back[i, j, 1] = j - dj


# Compiled once per machine and package name, as the search's kernel; numpy's error model so that a zero
# span gives inf, not an exception, as the loop in numpy did.
chain_steps = cached_njit(_chain_steps, nogil=True, error_model="numpy")


def rate_summary(times: np.ndarray, fps: float, window_seconds: float = UNIT_SECONDS) -> dict:
    """How hard the clock ``times`` (dance s at each song frame, ``fps``) works: its slowest and fastest
    rate, and the largest ratio of fastest to slowest within any ``window_seconds`` (a bar at 120 bpm)."""
    rate = np.diff(np.asarray(times, dtype=np.float64)) * fps
    if len(rate) == 0:
        return {"slowest": 1.0, "fastest": 1.0, "swing": 1.0}
    width = min(len(rate), max(int(round(window_seconds * fps)), 1))
    windows = np.lib.stride_tricks.sliding_window_view(rate, width)
    swing = float((windows.max(axis=1) / np.maximum(windows.min(axis=1), 1e-9)).max())
    return {"slowest": float(rate.min()), "fastest": float(rate.max()), "swing": swing}


def describe_sync(sync: dict) -> str:
    """A beat-sync summary (a SynthesisResult's ``beat_sync``) as the reports print it."""
    if "warning" in sync:
        return f"warning: {sync['warning']}"
    return (
        f"{sync['matched']} of {sync['music_beats']} beats with a step on them; played at {sync['slowest']:.2f} "
        f"to {sync['fastest']:.2f} times its speed, at most {sync['swing']:.2f}x between the fastest and "
        "slowest within 2 s"
    )


def warp_motion(motion: CanonicalMotion, warp: BeatWarp, n_frames: int) -> tuple[CanonicalMotion, np.ndarray]:
    """``n_frames`` frames of ``motion`` played on the warp's clock, and the dance time of each frame."""
    song_times = np.arange(n_frames) / motion.fps
    times = np.clip(warp.dance_times(song_times, motion.fps), 0.0, (motion.n_frames - 1) / motion.fps)
    local = resample_rotations_at(motion.local_rot, motion.fps, times)
    root = resample_linear_at(motion.root_pos, motion.fps, times)
    source = dict(motion.source)
    source["beat_sync"] = {"matched": warp.matched, "music_beats": warp.music_beats}
    return CanonicalMotion(local, root, motion.fps, source), times


class BeatSync:
    """Beat sync (PC-Dance's own, beyond the paper) for one song, the one object the synthesis asks:
    the tempo term for the search (:meth:`tempo_term`), how much more dance than song the warp may
    play (:meth:`extra_units`), and the warp of the composed dance onto the song's beats
    (:meth:`warp`)."""

    def __init__(self, music_beats, n_units: int, rate_limit: float = RATE_LIMIT):
        self.n_units, self.rate_limit = n_units, rate_limit
        self.beats = usable_beats(music_beats, n_units * UNIT_SECONDS)  # None: no usable beats

    def tempo_term(self, unit_interval: np.ndarray) -> np.ndarray | None:
        """tempo_cost for units of beat interval ``unit_interval`` [nodes] at every song unit
        [song units, nodes]; None where the song has no usable beats."""
        if self.beats is None:
            return None
        return tempo_cost(unit_interval, music_intervals(self.beats, self.n_units), self.rate_limit)

    def extra_units(self) -> int:
        """Units of dance beyond the song's: a dance slower than the song is played faster, so it
        needs more material than the song is long."""
        return int(np.ceil(extra_dance(self.rate_limit) * self.n_units)) + 1

    def warp(self, db, path, motion: CanonicalMotion, cuts: np.ndarray, n_frames: int, fixed=()):
        """The first ``n_frames`` of the song danced from the composed motion of ``path`` warped onto
        the song's beats, the cuts where they now play, a summary, and the song second at which each
        unit that is heard starts. With no usable beats, or a path without motion beats, the
        composed motion plays unwarped, with a warning. ``fixed``: (song s, dance s) pairs the clock
        passes through (the anchors)."""
        beats, rate_limit = self.beats, self.rate_limit
        song_seconds = n_frames / motion.fps
        warp = None
        if beats is not None:
            times, confidence = path_beats(db.beat_times, db.beat_confidence, path)
            warp = plan_warp(beats, times, song_seconds, motion.duration, confidence, fixed, rate_limit)
        if warp is None:
            if beats is None:
                warning = (
                    "the song has no usable beats (silence, speech or free rhythm): the dance keeps plain 2-s units"
                )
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
