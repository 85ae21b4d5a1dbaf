# SPDX-License-Identifier: GPL-3.0-or-later
"""Beat-synchronous composition: time-warp the composed dance so that its motion beats land on the song's beats.

Beyond the paper (DESIGN.md, "Beyond the paper: on the beat"; Kim, Park and Shin 2003, the paper's
ref. [15]). In: the composed 30-fps dance, its motion beats, the song's beats. Out: the same dance
played on a monotone clock ``s(t)`` (source seconds at song second ``t``).

How the warp is chosen:
- Every pair (music beat, motion beat) is a candidate knot. A dynamic programme picks the
  increasing chain of knots with the most music beats matched, from (0, 0), where each step between
  knots plays the dance at a rate (source s per song s) within ``KNOT_RATE``, and prefers rates
  near 1. The end is free: the composition hands the warp a little more dance than song. A step
  may skip music beats or motion beats, which is how half and double time come in: a dance
  stepping on every other beat matches every other one.
- ``s(t)`` is the monotone cubic (PCHIP) through the knots: continuous in value and rate everywhere,
  cuts included, so the warp never jerks the speed at a unit boundary. PCHIP can overshoot the
  knots' rates a little inside an interval, so knots are kept within ``KNOT_RATE`` and the
  sampled rate is clipped to ``RATE_BOUNDS`` (0.8 to 1.25) before it is integrated.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..motion.canonical import CanonicalMotion
from ..motion.rotation import resample_linear_at, resample_rotations_at

EXTRA_DANCE = 0.25  # the composition gives the warp this share more dance than song
RATE_BOUNDS = (0.8, 1.25)  # a dancer speeds up or slows down a little, never 2x within a bar
KNOT_RATE = (0.82, 1.22)  # tighter between knots, so the smooth curve through them stays in RATE_BOUNDS
LOOKAHEAD = 6  # beats a step may skip on either side (half and double time need 2)
RATE_PENALTY = 2.0  # per unit of |log rate|, against 1 per matched beat
MIN_BEATS = 4  # fewer music beats than this is "no usable beats"


@dataclass
class BeatWarp:
    """A monotone clock from song time to dance time, through the matched beats."""

    knots_song: np.ndarray  # s, increasing: (0, matched music beats..., song end)
    knots_dance: np.ndarray  # s, increasing: where the dance is at those times
    matched: int  # music beats with a motion beat put on them
    music_beats: int

    def dance_times(self, song_times: np.ndarray, fps: float) -> np.ndarray:
        """Dance time (s) at each of ``song_times`` (an evenly spaced grid at ``fps``), rate bounded."""
        curve = PchipInterpolator(self.knots_song, self.knots_dance, extrapolate=True)
        rate = np.clip(curve.derivative()(song_times), *RATE_BOUNDS)
        # Integrate the clipped rate (trapezoid) from the curve's own start.
        steps = 0.5 * (rate[1:] + rate[:-1]) / fps
        return curve(song_times[0]) + np.concatenate([[0.0], np.cumsum(steps)])


def plan_warp(music_beats, motion_beats, song_seconds: float, dance_seconds: float) -> BeatWarp | None:
    """The warp that puts the most motion beats on music beats within the rate bounds, or None when
    the song has too few beats (silence, speech, free rhythm) or the dance none to move.

    ``dance_seconds`` may exceed ``song_seconds``: a dance a little slower than the song is played
    a little faster all along and uses more of the composed material; its end is left free.
    """
    music = np.sort(np.asarray(music_beats, dtype=np.float64))
    motion = np.sort(np.asarray(motion_beats, dtype=np.float64))
    music = music[(music > 0) & (music < song_seconds)]
    motion = motion[(motion > 0) & (motion < dance_seconds)]
    if len(music) < MIN_BEATS or len(motion) < 2:
        return None
    n_music, n_motion = len(music), len(motion)
    lo_rate, hi_rate = np.log(KNOT_RATE[0]), np.log(KNOT_RATE[1])
    # score[i, j]: most beats matched by a chain of knots ending with music beat i on motion beat j,
    # less the rate penalty. A chain starts from (0, 0) at a rate within the bounds.
    start_rate = np.log(motion[None, :] / music[:, None])  # both filtered to positive times above
    score = np.where(
        (start_rate >= lo_rate) & (start_rate <= hi_rate), 1.0 - RATE_PENALTY * np.abs(start_rate), -np.inf
    )
    back = np.full((n_music, n_motion, 2), -1, dtype=np.int64)
    for i in range(1, n_music):
        for di in range(1, min(LOOKAHEAD, i) + 1):
            span_song = music[i] - music[i - di]
            for dj in range(1, min(LOOKAHEAD, n_motion - 1) + 1):
                log_rate = np.log((motion[dj:] - motion[:-dj]) / span_song)
                ok = (log_rate >= lo_rate) & (log_rate <= hi_rate)
                gain = score[i - di, :-dj] + 1.0 - RATE_PENALTY * np.abs(log_rate)
                gain[~ok] = -np.inf
                better = gain > score[i, dj:]
                cols = np.flatnonzero(better) + dj
                score[i, cols] = gain[better]
                back[i, cols, 0] = i - di
                back[i, cols, 1] = cols - dj
    # The chain must be able to play on from its last knot to the song's end within the bounds.
    finish = motion[None, :] + (song_seconds - music[:, None]) * KNOT_RATE[0] <= dance_seconds
    score = np.where(finish, score, -np.inf)
    if not np.isfinite(score).any():
        return None
    i, j = np.unravel_index(int(np.argmax(score)), score.shape)
    chain = [(int(i), int(j))]
    while back[chain[-1]][0] >= 0:
        chain.append(tuple(int(v) for v in back[chain[-1]]))
    chain = chain[::-1]
    knots_song = [0.0] + [music[a] for a, _ in chain]
    knots_dance = [0.0] + [motion[b] for _, b in chain]
    if song_seconds > knots_song[-1]:
        # Past the last knot the dance plays on at rate 1, or as fast as the material left allows.
        rest = song_seconds - knots_song[-1]
        rate = min(1.0, (dance_seconds - knots_dance[-1]) / rest)
        knots_song.append(song_seconds)
        knots_dance.append(knots_dance[-1] + max(rate, KNOT_RATE[0]) * rest)
    return BeatWarp(np.array(knots_song), np.array(knots_dance), len(chain), n_music)


def warp_motion(motion: CanonicalMotion, warp: BeatWarp, n_frames: int) -> tuple[CanonicalMotion, np.ndarray]:
    """``n_frames`` frames of ``motion`` played on the warp's clock, and the dance time of each frame."""
    song_times = np.arange(n_frames) / motion.fps
    times = np.clip(warp.dance_times(song_times, motion.fps), 0.0, (motion.n_frames - 1) / motion.fps)
    local = resample_rotations_at(motion.local_rot, motion.fps, times)
    root = resample_linear_at(motion.root_pos, motion.fps, times)
    source = dict(motion.source)
    source["beat_sync"] = {"matched": warp.matched, "music_beats": warp.music_beats}
    return CanonicalMotion(local, root, motion.fps, source), times
