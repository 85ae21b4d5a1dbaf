# SPDX-License-Identifier: GPL-3.0-or-later
"""The Beat Grid setting: the tracker's beats moved half a beat, to double or to half time, and a
dance that steps on the moved beats."""

import numpy as np
import pytest
import soundfile as sf

from pcdance_addon.errors import SettingError
from pcdance_addon.motion.beats import beat_alignment_score, motion_beats
from pcdance_addon.music.analysis import analyze_cached
from pcdance_addon.music.beat_grid import AS_TRACKED, BEAT_GRIDS, check_beat_grid, describe_grid, regrid
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.settings import SynthesisSettings
from tools.data.click_tracks import click_track

BEATS = np.array([0.5, 1.0, 1.5, 2.0, 2.5])


@pytest.mark.parametrize(
    "grid, expected",
    [
        (AS_TRACKED, BEATS),
        ("half-beat-later", [0.75, 1.25, 1.75, 2.25, 2.75]),
        ("double", [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75]),
        ("half", [0.5, 1.5, 2.5]),
        ("half-other", [1.0, 2.0]),
    ],
)
def test_each_grid_moves_the_beats_as_it_says(grid, expected):
    assert np.allclose(regrid(BEATS, grid, duration=10.0), expected)


def test_no_beat_lands_past_the_song_and_too_few_beats_are_left_as_they_are():
    # The half-beat past the last beat (2.75) is after a song that ends at 2.6 s.
    assert np.allclose(regrid(BEATS, "half-beat-later", duration=2.6), [0.75, 1.25, 1.75, 2.25])
    assert np.allclose(regrid([1.0], "double", duration=10.0), [1.0])
    assert regrid([], "half", duration=10.0).size == 0


def test_an_unknown_grid_is_refused_by_name():
    with pytest.raises(SettingError, match="setting 'beat_grid': 'triple' is not one of as-tracked"):
        check_beat_grid("triple")
    with pytest.raises(SettingError, match="beat_grid"):
        SynthesisSettings(beat_grid="off-beat").check()
    for grid in BEAT_GRIDS:
        SynthesisSettings(beat_grid=grid).check()


@pytest.fixture(scope="module")
def clicks(tmp_path_factory):
    """A 20-s click track at 100 bpm and its click times."""
    times = np.arange(0.3, 19.8, 0.6)
    path = tmp_path_factory.mktemp("grid") / "clicks.wav"
    sf.write(path, click_track(times, 20.0), 44100)
    return path, times


def test_the_analysis_on_a_grid_has_its_tempo_and_leaves_the_cached_one_alone(clicks):
    path, _ = clicks
    tracked = analyze_cached(str(path))
    before = tracked.beats.copy()
    double, half = tracked.on_grid("double"), tracked.on_grid("half")
    assert double.tempo_bpm == pytest.approx(2 * tracked.tempo_bpm, rel=0.02)
    assert half.tempo_bpm == pytest.approx(tracked.tempo_bpm / 2, rel=0.02)
    assert tracked.on_grid(AS_TRACKED) is tracked and np.array_equal(analyze_cached(str(path)).beats, before)
    assert "Double Time" in describe_grid("double", double.beats, double.tempo_bpm)
    with pytest.raises(ValueError, match="already on the grid 'half'"):
        half.on_grid("double")


def test_a_dance_half_a_beat_later_steps_on_the_off_beats(clicks):
    """The tracker's beats are the clicks: the default dance's motion beats land on them, and with
    Half a Beat Later on the points half-way between them instead (planted defect this catches: a
    setting that reached the panel but not the beats the warp reads)."""
    path, times = clicks
    off_beats = times + 0.3
    scores = {}
    for grid in (AS_TRACKED, "half-beat-later"):
        dance, _ = generate(str(path), settings=SynthesisSettings(beat_grid=grid))
        motion = dance.result.motion
        found = motion_beats(motion.positions(), motion.fps)
        scores[grid] = (beat_alignment_score(times, found), beat_alignment_score(off_beats, found))
    on, later = scores[AS_TRACKED], scores["half-beat-later"]
    assert on[0] > on[1] + 0.1, scores
    assert later[1] > later[0] + 0.1, scores
