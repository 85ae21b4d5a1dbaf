# SPDX-License-Identifier: GPL-3.0-or-later
"""Beat-synchronous composition: time-warp the composed dance so that its motion beats land on the song's beats.

Beyond the paper (DESIGN.md, "Beyond the paper: on the beat"; Kim, Park and Shin 2003, the paper's
ref. [15]). In: the composed 30-fps dance, its motion beats, the song's beats. Out: the same dance
played on a monotone clock ``s(t)`` (source seconds at song second ``t``).

How the warp is chosen:
- Pairs (music beat, motion beat) less than ``MAX_SHIFT`` apart are candidate knots. A dynamic
  programme picks the increasing chain of knots with the most music beats matched, from (0, 0) to
  the two ends, where each step between knots plays the dance at a rate (source s per song s)
  within ``KNOT_RATE``, and prefers rates near 1. A step may skip music beats or motion beats, which
  is how half and double time come in: a dance stepping on every other beat matches every other one.
- ``s(t)`` is the monotone cubic (PCHIP) through the knots: continuous in value and rate everywhere,
  cuts included, so the warp never jerks the speed at a unit boundary. PCHIP can overshoot the
  knots' rates a little inside an interval, so knots are kept within ``KNOT_RATE`` and the sampled
  rate is clipped to ``RATE_BOUNDS`` (0.8 to 1.25) before it is integrated.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..motion.canonical import CanonicalMotion
from ..motion.rotation import resample_linear_at, resample_rotations_at

RATE_BOUNDS = (0.8, 1.25)  # a dancer speeds up or slows down a little, never 2x within a bar
KNOT_RATE = (0.88, 1.14)  # tighter between knots, so the smooth curve through them stays in RATE_BOUNDS
MAX_SHIFT = 0.5  # s: farthest a motion beat moves onto a music beat
LOOKAHEAD = 4  # beats a step may skip on either side (half and double time need 2)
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


def _candidates(music: np.ndarray, motion: np.ndarray) -> list[np.ndarray]:
    """Per music beat, the indices of the motion beats within MAX_SHIFT of it."""
    lo = np.searchsorted(motion, music - MAX_SHIFT)
    hi = np.searchsorted(motion, music + MAX_SHIFT, side="right")
    return [np.arange(a, b) for a, b in zip(lo, hi, strict=True)]


def plan_warp(music_beats, motion_beats, song_seconds: float, dance_seconds: float) -> BeatWarp | None:
    """The warp that puts the most motion beats on music beats within the rate bounds, or None when
    the song has too few beats (silence, speech, free rhythm) or the dance none to move."""
    music = np.sort(np.asarray(music_beats, dtype=np.float64))
    motion = np.sort(np.asarray(motion_beats, dtype=np.float64))
    music = music[(music > 0) & (music < song_seconds)]
    motion = motion[(motion > 0) & (motion < dance_seconds)]
    if len(music) < MIN_BEATS or len(motion) < 2:
        return None
    cands = _candidates(music, motion)
    # States: (music beat i, motion beat j) pairs, plus the start (0, 0) and the end.
    song_t = [0.0] + [music[i] for i, c in enumerate(cands) for _ in c] + [song_seconds]
    dance_t = [0.0] + [motion[j] for c in cands for j in c] + [dance_seconds]
    beat_of = [-1] + [i for i, c in enumerate(cands) for _ in c] + [len(music)]
    motion_of = [-1] + [int(j) for c in cands for j in c] + [len(motion)]
    song_t, dance_t = np.array(song_t), np.array(dance_t)
    beat_of, motion_of = np.array(beat_of), np.array(motion_of)
    n = len(song_t)
    score = np.full(n, -np.inf)
    back = np.full(n, -1)
    score[0] = 0.0
    lo_rate, hi_rate = np.log(KNOT_RATE[0]), np.log(KNOT_RATE[1])
    # States are in order of music beat, so every predecessor of a state comes before it.
    for k in range(1, n):
        i, j = beat_of[k], motion_of[k]
        last = k == n - 1
        prev = np.arange(k)
        ok = np.isfinite(score[:k]) & (motion_of[:k] < j) & (beat_of[:k] < i)
        if not last:
            ok &= (beat_of[:k] >= i - LOOKAHEAD) | (prev == 0)
            ok &= (motion_of[:k] >= j - LOOKAHEAD) | (prev == 0)
        span_song = song_t[k] - song_t[:k]
        span_dance = dance_t[k] - dance_t[:k]
        with np.errstate(divide="ignore", invalid="ignore"):
            log_rate = np.log(span_dance / span_song)
        ok &= (span_song > 0) & (span_dance > 0) & (log_rate >= lo_rate) & (log_rate <= hi_rate)
        if not ok.any():
            continue
        gain = score[:k] - RATE_PENALTY * np.abs(log_rate) + (0.0 if last else 1.0)
        gain[~ok] = -np.inf
        best = int(np.argmax(gain))
        score[k], back[k] = gain[best], best
    if not np.isfinite(score[-1]):
        return None
    chain = [n - 1]
    while back[chain[-1]] >= 0:
        chain.append(int(back[chain[-1]]))
    chain = chain[::-1]
    return BeatWarp(song_t[chain], dance_t[chain], len(chain) - 2, len(music))


def warp_motion(motion: CanonicalMotion, warp: BeatWarp, n_frames: int) -> tuple[CanonicalMotion, np.ndarray]:
    """``n_frames`` frames of ``motion`` played on the warp's clock, and the dance time of each frame."""
    song_times = np.arange(n_frames) / motion.fps
    times = np.clip(warp.dance_times(song_times, motion.fps), 0.0, (motion.n_frames - 1) / motion.fps)
    local = resample_rotations_at(motion.local_rot, motion.fps, times)
    root = resample_linear_at(motion.root_pos, motion.fps, times)
    source = dict(motion.source)
    source["beat_sync"] = {"matched": warp.matched, "music_beats": warp.music_beats}
    return CanonicalMotion(local, root, motion.fps, source), times
