# SPDX-License-Identifier: GPL-3.0-or-later
"""Beat-synchronous composition: the warp's rate bounds, its continuity, half time, no beats, anchors."""

import copy

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.motion.beats import beat_alignment_score, motion_beats
from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.synthesis.anchors import Anchor
from pcdance_addon.synthesis.beat_sync import (
    RATE_BOUNDS,
    music_intervals,
    plan_warp,
    rate_summary,
    tempo_cost,
    usable_beats,
    warp_motion,
)
from pcdance_addon.synthesis.compose import compose, unit_rotations
from pcdance_addon.synthesis.settings import RATE_LIMIT, CostWeights, SynthesisSettings
from pcdance_addon.synthesis.synthesize import synthesize

FPS = 30.0


def _rates(warp, seconds):
    t = np.arange(int(seconds * FPS)) / FPS
    return np.diff(warp.dance_times(t, FPS)) * FPS


def test_warp_puts_motion_beats_on_music_beats_within_the_rate_bounds():
    music = np.arange(0.5, 29.5, 0.5)  # 120 bpm
    motion = 0.13 + np.arange(0, 33, 0.53)  # a dance a little slower, out of phase, with material to spare
    warp = plan_warp(music, motion, 30.0, 33.0)
    assert warp is not None and warp.matched >= 0.8 * len(music)
    rates = _rates(warp, 30.0)
    assert rates.min() >= RATE_BOUNDS[0] - 1e-9 and rates.max() <= RATE_BOUNDS[1] + 1e-9
    # Continuous rate: no jump from one frame to the next anywhere (cuts included). The largest
    # change, 0.03 a frame, is the clock easing from the limit (1.41) at the song's start to the
    # dance's own rate over about 20 frames; a jump would change it by the whole difference at once.
    assert np.abs(np.diff(rates)).max() < 0.04
    # Where a knot is, the warped dance shows its motion beat on the music beat.
    t = np.arange(int(30 * FPS)) / FPS
    dance_t = warp.dance_times(t, FPS)
    knots = warp.knots_song[1:-1]
    assert np.abs(np.interp(knots, t, dance_t) - warp.knots_dance[1:-1]).max() < 0.02


def test_a_long_song_is_planned_in_pieces_that_match_as_many_beats_within_the_bounds(monkeypatch):
    """Pieces of 20 s seeing 5 s past their end (an hour's song is planned 5 minutes at a time, so
    its programme's memory stays bounded): the same share of beats matched as in one piece, every
    rate within the bounds and the clock still smooth; a song within one piece plans as before."""
    from pcdance_addon.synthesis import beat_sync

    music = np.arange(0.5, 119.5, 0.5)
    motion = 0.13 + np.arange(0, 130, 0.53)
    whole = plan_warp(music, motion, 120.0, 130.0)
    monkeypatch.setattr(beat_sync, "PIECE_SECONDS", 20.0)
    monkeypatch.setattr(beat_sync, "PIECE_OVERLAP_SECONDS", 5.0)
    pieces = plan_warp(music, motion, 120.0, 130.0)
    assert pieces.matched >= 0.97 * whole.matched and pieces.matched >= 0.8 * len(music)
    assert np.all(np.diff(pieces.knots_song) > 0) and np.all(np.diff(pieces.knots_dance) > 0)
    rates = _rates(pieces, 120.0)
    assert rates.min() >= RATE_BOUNDS[0] - 1e-9 and rates.max() <= RATE_BOUNDS[1] + 1e-9
    assert np.abs(np.diff(rates)).max() < 0.04
    short = plan_warp(music[:30], motion[:40], 15.0, 20.0)
    monkeypatch.undo()
    same = plan_warp(music[:30], motion[:40], 15.0, 20.0)
    assert np.array_equal(short.knots_song, same.knots_song) and np.array_equal(short.knots_dance, same.knots_dance)


def test_half_time_matches_every_other_beat():
    music = np.arange(0.5, 29.5, 0.5)
    motion = 0.2 + np.arange(0, 30, 1.02)  # steps on every other beat
    warp = plan_warp(music, motion, 30.0, 30.0)
    assert warp is not None
    assert 0.4 * len(music) <= warp.matched <= 0.55 * len(music)
    rates = _rates(warp, 30.0)
    assert rates.min() >= RATE_BOUNDS[0] - 1e-9 and rates.max() <= RATE_BOUNDS[1] + 1e-9


def test_the_rate_limit_of_sqrt2_reaches_a_pulse_the_earlier_limit_could_not():
    """A dance stepping at 88 bpm under a 120-bpm song: on the beat it plays at 1.36 times its speed,
    inside sqrt(2) but outside 1.25, and half time (0.68) is outside both. So the earlier limit
    matched one beat in three at best (two steps over three beats); the default, sqrt(2), puts a
    step on nearly every beat. Either way the clock keeps within its own bounds."""
    music = np.arange(0.5, 59.5, 0.5)
    motion = 0.1 + np.arange(0, 90, 60 / 88)
    matched = {}
    for limit in (1.25, RATE_LIMIT):
        warp = plan_warp(music, motion, 60.0, 90.0, rate_limit=limit)
        rates = _rates(warp, 60.0)
        assert rates.min() >= 1 / limit - 1e-9 and rates.max() <= limit + 1e-9, limit
        matched[limit] = warp.matched / len(music)
    assert matched[1.25] <= 0.37 and matched[RATE_LIMIT] >= 0.9, matched
    assert np.allclose(RATE_BOUNDS, (2**-0.5, 2**0.5))


@pytest.mark.parametrize("limit", [1.0, 2.5, float("nan"), -1.4])
def test_a_rate_limit_outside_1_05_to_2_is_refused_by_name(limit):
    with pytest.raises(SettingError, match="rate_limit"):
        SynthesisSettings(rate_limit=limit).check()


def test_the_speed_ranges_limits_pass_as_blenders_32_bit_floats_bring_them():
    """The panel's limits 1.05 and 2 arrive as float32 (1.05 as 1.0499999523); both are accepted, and
    a step beyond either is not."""
    for limit in (1.05, 2.0):
        SynthesisSettings(rate_limit=float(np.float32(limit))).check()
    for limit in (1.0499, 2.0001):
        with pytest.raises(SettingError, match="rate_limit"):
            SynthesisSettings(rate_limit=limit).check()


@pytest.mark.parametrize("music", [np.zeros(0), np.array([1.0, 2.0]), np.array([3.0, 9.5, 17.0])])
def test_no_usable_beats_gives_no_warp(music):
    assert plan_warp(music, np.arange(0.3, 20, 0.5), 20.0, 20.0) is None


def test_warped_motion_follows_the_song(default_db):
    db = default_db
    motion = compose(db, [0, 1, 2, 3, 4, 5]).motion
    music = np.arange(0.35, motion.duration - 0.3, 0.46)
    before = beat_alignment_score(music, motion_beats(motion.positions(), FPS))
    warp = plan_warp(music, motion_beats(motion.positions(), FPS), motion.duration, motion.duration)
    warped, times = warp_motion(motion, warp, motion.n_frames)
    assert warped.n_frames == motion.n_frames and np.all(np.diff(times) > 0)
    after = beat_alignment_score(music, motion_beats(warped.positions(), FPS))
    assert after > before + 0.1, (before, after)


@pytest.fixture(scope="module")
def small_db(default_db, default_graph):
    db = default_db
    return db, default_graph


def _embeddings(db, n_units, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_units, 32)), rng.normal(size=(n_units, 32)), db.style_embedding, db.rhythm_embedding


@pytest.mark.parametrize("time", [2.0, 5.37, 9.9])
def test_anchors_exact_after_the_warp(small_db, time):
    db, graph = small_db
    pose = unit_rotations(db, 42)[20]
    music = np.arange(0.4, 12.0, 0.48)
    result = synthesize(db, graph, *_embeddings(db, 6), [Anchor(time, pose)], SynthesisSettings(), music)
    assert result.beat_sync["matched"] > 0
    assert result.anchor_error_cm[0][1] < 1e-6


def test_the_report_says_how_hard_the_clock_worked(small_db):
    """A clock at rate 0.8 for a second, then 1.5: slowest, fastest and their ratio within 2 s, and
    rate 1 (nothing warped) swings by nothing. A real dance's report stays within the rate limit."""
    rate = np.concatenate([np.full(30, 0.8), np.full(90, 1.5)])
    clock = np.concatenate([[0.0], np.cumsum(rate) / FPS])
    summary = rate_summary(clock, FPS)
    assert summary["slowest"] == pytest.approx(0.8) and summary["fastest"] == pytest.approx(1.5)
    assert summary["swing"] == pytest.approx(1.5 / 0.8)
    assert rate_summary(np.arange(120) / FPS, FPS)["swing"] == pytest.approx(1.0)
    db, graph = small_db
    result = synthesize(db, graph, *_embeddings(db, 6), [], SynthesisSettings(), np.arange(0.4, 12.0, 0.48))
    sync = result.beat_sync
    assert 1 / RATE_LIMIT - 1e-6 <= sync["slowest"] <= sync["fastest"] <= RATE_LIMIT + 1e-6
    assert 1.0 <= sync["swing"] <= 2.0 + 1e-6


def test_a_narrower_speed_range_keeps_the_clock_within_it_and_the_report_says_so(small_db):
    """rate_limit 1.1 (the panel's Speed Range): the clock stays within 1/1.1 to 1.1, where the default
    goes beyond on the same beats, and describe_sync prints those rates."""
    from pcdance_addon.synthesis.beat_sync import describe_sync

    db, graph = small_db
    music = np.arange(0.4, 12.0, 0.48)
    wide = synthesize(db, graph, *_embeddings(db, 6), [], SynthesisSettings(), music).beat_sync
    narrow = synthesize(db, graph, *_embeddings(db, 6), [], SynthesisSettings(rate_limit=1.1), music).beat_sync
    assert 1 / 1.1 - 1e-6 <= narrow["slowest"] <= narrow["fastest"] <= 1.1 + 1e-6
    assert wide["fastest"] > 1.1 or wide["slowest"] < 1 / 1.1
    text = describe_sync(narrow)
    assert f"{narrow['matched']} of {narrow['music_beats']} beats with a step on them" in text
    assert f"played at {narrow['slowest']:.2f} to {narrow['fastest']:.2f} times its speed" in text


def test_beat_sync_off_is_the_plain_dance_and_no_beats_warns(small_db):
    db, graph = small_db
    emb = _embeddings(db, 6)
    music = np.arange(0.4, 12.0, 0.48)
    unlocked = SynthesisSettings(beat_sync=False, foot_lock=False)  # the lock is tested on its own
    plain = synthesize(db, graph, *emb, settings=unlocked, music_beats=music)
    composed = compose(db, plain.path, SynthesisSettings().blend_frames).motion
    assert np.abs(plain.motion.local_rot - composed.local_rot).max() < 1e-12 and plain.beat_sync == {}
    synced = synthesize(db, graph, *emb, settings=SynthesisSettings(), music_beats=music)
    assert np.abs(synced.motion.local_rot - composed.local_rot).max() > 1e-3
    silent = synthesize(db, graph, *emb, settings=SynthesisSettings(), music_beats=np.zeros(0))
    assert "no usable beats" in silent.beat_sync["warning"]
    assert silent.motion.n_frames == 6 * 60 and len(silent.path) == 6


def test_warp_motion_keeps_the_source_info():
    motion = CanonicalMotion(np.tile(np.eye(3), (90, 22, 1, 1)), np.zeros((90, 3)), FPS, {"name": "x"})
    warp = plan_warp(np.arange(0.5, 3.0, 0.5), np.arange(0.45, 3.0, 0.52), 3.0, 3.0)
    warped, _ = warp_motion(motion, warp, 90)
    assert warped.source["name"] == "x" and warped.source["beat_sync"]["matched"] == warp.matched


def test_the_tempo_term_picks_units_whose_pulse_fits_the_song(small_db):
    db, graph = small_db
    emb = _embeddings(db, 6)
    music = np.arange(0.4, 12.0, 0.55)
    need = music_intervals(usable_beats(music, 12.0), 6)

    def misfit(weight):
        settings = SynthesisSettings(cost=CostWeights(tempo=weight))
        path = synthesize(db, graph, *emb, settings=settings, music_beats=music).path
        # The search runs past the song on its last unit's costs (a faster dance needs more units).
        fits = [tempo_cost(db.beat_interval[[u]], need[[min(k, 5)]])[0, 0] for k, u in enumerate(path)]
        return float(np.mean(fits))

    # Measured: 1.08 without the term, 0.70 at the default 10, 0.08 at 100.
    assert misfit(100.0) < misfit(10.0) - 0.2 < misfit(0.0) - 0.2


def test_units_without_motion_beats_warn_and_keep_plain_units(small_db):
    db, graph = small_db
    still = copy.copy(db)
    still.beat_times = np.full_like(db.beat_times, -1.0)
    still.beat_confidence = np.zeros_like(db.beat_confidence)
    result = synthesize(still, graph, *_embeddings(db, 6), music_beats=np.arange(0.4, 12.0, 0.48))
    assert "no motion beats" in result.beat_sync["warning"]
    assert result.motion.n_frames == 6 * 60 and result.beat_sync["matched"] == 0


def test_the_warp_passes_through_fixed_knots():
    music = np.arange(0.5, 29.5, 0.5)
    motion = 0.13 + np.arange(0, 33, 0.53)
    fixed = [(7.31, 7.3), (20.0, 20.0)]
    warp = plan_warp(music, motion, 30.0, 33.0, fixed=fixed)
    t = np.arange(int(30 * FPS)) / FPS
    clock = warp.dance_times(t, FPS)
    for song_t, dance_t in fixed:
        assert abs(np.interp(song_t, t, clock) - dance_t) < 1e-3
    assert warp.matched >= 0.6 * len(music)
    rates = _rates(warp, 30.0)
    assert rates.min() >= RATE_BOUNDS[0] - 1e-9 and rates.max() <= RATE_BOUNDS[1] + 1e-9


@pytest.mark.parametrize(("fps", "frame"), [(24, 121), (24, 122), (25, 127), (60, 301)])
@pytest.mark.parametrize("beat_sync", [True, False])
def test_anchors_hold_at_off_grid_scene_frames(small_db, fps, frame, beat_sync):
    """A scene frame between two dance frames gets the pose too, after resampling to the scene's rate."""
    from pcdance_addon.synthesis.anchors import anchor_error_cm

    db, graph = small_db
    pose = unit_rotations(db, 42)[20]
    t = frame / fps
    assert abs(t * FPS - round(t * FPS)) > 1e-3  # off the 30-fps grid
    music = np.arange(0.4, 12.0, 0.48)
    settings = SynthesisSettings(beat_sync=beat_sync)
    result = synthesize(db, graph, *_embeddings(db, 6), [Anchor(t, pose)], settings, music)
    scene = result.motion.resampled(float(fps))
    assert anchor_error_cm(scene, frame, Anchor(t, pose)) < 0.01


def _reference_chain_steps(music, motion, gain, score, back, lookahead, lo_rate, hi_rate, rate_penalty):
    """The chain's programme as it ran in numpy before it was compiled: the reference."""
    n_music, n_motion = score.shape
    for i in range(1, n_music):
        for di in range(1, min(lookahead, i) + 1):
            span_song = music[i] - music[i - di]
            for dj in range(1, min(lookahead, n_motion - 1) + 1):
                with np.errstate(divide="ignore", invalid="ignore"):
                    log_rate = np.log((motion[dj:] - motion[:-dj]) / span_song)
                ok = (log_rate >= lo_rate) & (log_rate <= hi_rate)
                candidate = score[i - di, :-dj] + gain[dj:] - rate_penalty * np.abs(log_rate)
                candidate[~ok] = -np.inf
                better = candidate > score[i, dj:]
                cols = np.flatnonzero(better) + dj
                score[i, cols] = candidate[better]
                back[i, cols, 0] = i - di
                back[i, cols, 1] = cols - dj


def test_the_compiled_chain_programme_matches_the_numpy_one():
    """Random beat sets (steady, jittered, with duplicates and half-time pulses): the same scores
    and back-pointers as the numpy loop the compiled one replaced."""
    from pcdance_addon.synthesis import beat_sync

    rng = np.random.default_rng(7)
    lo, hi = np.log(beat_sync.KNOT_RATE[0]), np.log(beat_sync.KNOT_RATE[1])
    for case in range(12):
        period = rng.uniform(0.3, 0.7)
        music = np.cumsum(np.full(rng.integers(5, 60), period) * rng.uniform(0.9, 1.1, 1))
        motion = np.sort(rng.uniform(0.0, music[-1] * 1.2, rng.integers(3, 80)))
        if case % 3 == 0:
            motion = np.sort(np.r_[motion, motion[:3]])  # repeated motion beats: zero spans
        gain = rng.uniform(0.5, 1.0, len(motion))
        start = rng.uniform(-0.5, 1.0, (len(music), len(motion)))
        start[rng.random(start.shape) < 0.5] = -np.inf
        want_score, want_back = start.copy(), np.full((len(music), len(motion), 2), -1, dtype=np.int64)
        got_score, got_back = start.copy(), want_back.copy()
        args = (beat_sync.LOOKAHEAD, lo, hi, beat_sync.RATE_PENALTY)
        _reference_chain_steps(music, motion, gain, want_score, want_back, *args)
        beat_sync.chain_steps(music, motion, gain, got_score, got_back, *args)
        assert np.array_equal(np.isfinite(got_score), np.isfinite(want_score)), case
        finite = np.isfinite(want_score)
        assert np.allclose(got_score[finite], want_score[finite], rtol=0, atol=1e-12), case
        assert np.array_equal(got_back, want_back), case
