# SPDX-License-Identifier: GPL-3.0-or-later
"""music/analysis.py: a song's units, beats and tracker, and songs without beats."""

import numpy as np
import pytest
import soundfile as sf

from pcdance_addon.music.analysis import analyze
from pcdance_addon.music.beats import BEAT_FEATURE_DIM
from pcdance_addon.music.trackers import BEATNET, LIBROSA
from tests.core.music import CLIP, f_measure
from tools.data.click_tracks import click_track


def test_fixture_analysis_shapes_and_ranges():
    a = analyze(CLIP)
    assert a.n_units == 6 and not a.last_unit_partial
    assert a.logmel.shape == (6, 1, 96, 200) and a.rhythm.shape == (6, 2, 200)
    assert a.beat_feature.shape == (6, BEAT_FEATURE_DIM)
    assert a.logmel.min() >= -1.0 and a.logmel.max() == pytest.approx(1.0)
    assert a.rhythm[:, 0].min() >= 0.0 and a.rhythm[:, 0].max() <= 2.0
    assert a.rhythm[:, 1].max() == pytest.approx(1.0)
    assert a.tracker == BEATNET and "CC BY 4.0" in a.tracker
    assert 60 < a.tempo_bpm < 200 and 15 < len(a.beats) < 45
    assert (a.beats >= 0).all() and (a.beats < a.duration).all()
    assert set(a.timings) == {"decode", "features", "beats"}


def test_last_partial_unit_is_padded_and_flagged(tmp_path):
    y, sr = sf.read(CLIP, dtype="float32", frames=int(5.0 * 44100))
    sf.write(tmp_path / "five.wav", y, sr)
    a = analyze(tmp_path / "five.wav")
    assert a.n_units == 3 and a.last_unit_partial
    assert a.duration == pytest.approx(5.0, abs=1e-3)
    # The padded second of the last unit is silence: the floor of the log-mel scale.
    assert np.allclose(a.logmel[2, 0, :, 110:], -1.0)


def test_librosa_fallback_says_so(tmp_path):
    truth = np.arange(0.5, 15.0, 0.5)
    path = tmp_path / "click.wav"
    sf.write(path, click_track(truth, 15.5), 44100)
    a = analyze(path, "librosa")
    assert a.tracker == LIBROSA
    assert a.tempo_bpm == pytest.approx(120, rel=0.03)
    assert f_measure(a.beats, truth)[0] > 0.8


def test_leading_digital_silence_still_tracks(tmp_path):
    truth = np.arange(6.0, 20.0, 0.5)
    y = click_track(truth, 20.5)  # six seconds of exact zeros first
    sf.write(tmp_path / "late.wav", y, 44100)
    a = analyze(tmp_path / "late.wav")
    assert f_measure(a.beats, truth)[0] >= 0.95


def test_a_steady_tone_has_no_beats_and_says_so(tmp_path):
    """Sound without a pulse: a warning and no beats to dance to, not an error."""
    t = np.arange(int(12 * 22050)) / 22050
    sf.write(tmp_path / "tone.wav", (0.3 * np.sin(2 * np.pi * 220 * t)).astype(np.float32), 22050)
    a = analyze(tmp_path / "tone.wav")
    assert len(a.beats) < 2
    assert any("no steady pulse" in w for w in a.warnings)
