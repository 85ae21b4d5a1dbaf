# SPDX-License-Identifier: GPL-3.0-or-later
"""Motion beats per unit, and the tempo term that tells the search which units can reach the song's beats."""

import numpy as np

from pcdance_addon.motion.beats import RISE_FALL, SPEED_MINIMA, clip_beats, unit_beats
from pcdance_addon.synthesis.beat_sync import RATE_BOUNDS, music_intervals, path_beats, tempo_cost

FPS = 30.0


def _pulsing(period: float, seconds: float, bob: float = 0.0) -> np.ndarray:
    """22 joints whose hands swing with a speed that drops to zero every ``period`` s, and whose
    whole body bobs by ``bob`` m with that period."""
    t = np.arange(int(seconds * FPS)) / FPS
    pos = np.zeros((len(t), 22, 3))
    pos[:, :, 1] = 1.0 + bob * np.cos(2 * np.pi * t / period)[:, None]
    # Half a swing per period: the hands stop at each end of the swing, once per period.
    pos[:, 20:, 0] += 0.3 * np.cos(np.pi * t / period)[:, None]
    return pos


def test_speed_minima_beats_keep_the_pulse():
    times, confidence, kind = clip_beats(_pulsing(0.6, 12.0), FPS)
    assert kind == SPEED_MINIMA
    assert np.allclose(np.diff(times), 0.6, atol=0.04) and (confidence > 0.5).all()


def test_gliding_motion_takes_the_rise_and_fall():
    pos = _pulsing(0.8, 12.0, bob=0.05)
    pos[:, 20:, 0] = 0.0  # no swing: the body glides, rising and falling
    pos[:, :, 2] = np.arange(len(pos))[:, None] / FPS  # walking forward at 1 m/s, never still
    times, _, kind = clip_beats(pos, FPS)
    assert kind == RISE_FALL and np.allclose(np.diff(times), 0.8, atol=0.04)


def test_unit_beats_are_relative_to_the_unit_and_know_the_pulse():
    times = np.arange(0.25, 10.0, 0.5)
    beat_times, confidence, interval = unit_beats(times, np.ones(len(times)), np.array([0, 60, 120]), 60, FPS)
    assert np.allclose(beat_times[1, :4], [0.25, 0.75, 1.25, 1.75]) and (beat_times[1, 4:] == -1).all()
    assert (confidence[1, :4] == 1).all() and (confidence[1, 4:] == 0).all()
    assert np.allclose(interval, 0.5)
    # Weak beats do not count towards the pulse; a unit with no strong beat around it has none.
    _, _, none = unit_beats(times, np.full(len(times), 0.02), np.array([0]), 60, FPS)
    assert none[0] == 0


def test_path_beats_play_the_units_one_after_another():
    beat_times = np.array([[0.5, 1.5, -1.0], [0.2, -1.0, -1.0]])
    confidence = np.array([[1.0, 0.5, 0.0], [0.8, 0.0, 0.0]])
    times, conf = path_beats(beat_times, confidence, np.array([1, 0, 1]))
    assert np.allclose(times, [0.2, 2.5, 3.5, 4.2]) and np.allclose(conf, [0.8, 1.0, 0.5, 0.8])


def test_tempo_cost():
    song = np.array([0.5])
    bound = RATE_BOUNDS[1]
    unit = np.array([0.5, 0.25, 1.0, 0.5 * bound, 0.5 * bound**1.2, 0.0, 0.32])
    cost = tempo_cost(unit, song)[0]
    assert np.allclose(cost[:5], [0.0, 0.0, 0.5, 1.0, 1.2])  # on the beat, double time, half time, bound, beyond
    assert cost[5] == 2.0  # no pulse: as bad as it gets
    assert 0.0 < cost[6] < 1.0  # 0.32 s: between the beat and double time, within the bound of double time


def test_tempo_cost_leaves_no_pulse_out_of_reach_at_the_default_limit():
    """Between double time (0.25 s a step under a 0.5-s beat) and half time (1 s), every pulse is
    within the rate limit of some level at sqrt(2): none costs more than 1.25. At the earlier limit
    of 1.25, pulses near 0.75 s were out of reach of all three (cost 1.8)."""
    pulses = np.linspace(0.25, 1.0, 400)
    assert tempo_cost(pulses, np.array([0.5]))[0].max() <= 1.25 + 1e-3
    assert tempo_cost(pulses, np.array([0.5]), rate_limit=1.25)[0].max() > 1.75


def test_music_intervals_follow_a_tempo_change():
    beats = np.concatenate([np.arange(0.3, 10.0, 0.5), np.arange(10.1, 20.0, 0.4)])
    intervals = music_intervals(beats, 10)
    assert np.allclose(intervals[:4], 0.5) and np.allclose(intervals[-4:], 0.4)
