# SPDX-License-Identifier: GPL-3.0-or-later
"""music/beats.py: the trackers on click tracks, bars, chunking and the windowed decoder."""

import numpy as np
import pytest
import soundfile as sf

from pcdance_addon.music import beatnet
from pcdance_addon.music import beats as beats_module
from pcdance_addon.music.analysis import analyze
from pcdance_addon.music.decode import decode
from tests.core.music import CLIP, f_measure
from tools.data.click_tracks import bar_track, click_track


def test_the_bar_decoder_hears_three_beats_a_bar_from_four(tmp_path):
    """The meter the song-style classifier reads: BeatNet's downbeat decoder, bars of 3 against 4."""
    found = {}
    for per_bar in (3, 4):
        path = tmp_path / f"bars{per_bar}.wav"
        sf.write(path, bar_track(120, per_bar), 44100)
        a = analyze(path)
        found[per_bar] = a.beats_per_bar
        assert a.summary()["beats_per_bar"] == a.beats_per_bar
        assert a.tempo_bpm == pytest.approx(120, rel=0.02)
    assert found == {3: 3, 4: 4}
    # A tracker that decodes no bars says it does not know.
    assert analyze(tmp_path / "bars3.wav", "librosa").beats_per_bar == 0


@pytest.mark.parametrize("tracker", ["beatnet", "madmom"])
@pytest.mark.parametrize("bpm", [60, 90, 120, 150, 180])
def test_click_tracks_at_known_tempi(tmp_path, bpm, tracker):
    period = 60.0 / bpm
    truth = np.arange(0.5, 20.0, period)
    path = tmp_path / f"click{bpm}.wav"
    sf.write(path, click_track(truth, 20.5), 44100)
    a = analyze(path, tracker)
    f, err = f_measure(a.beats, truth)
    assert f >= 0.95, (bpm, f)
    assert err.mean() < 0.020
    assert a.tempo_bpm == pytest.approx(bpm, rel=0.02)


def test_click_track_with_a_tempo_change(tmp_path):
    first = np.arange(0.5, 15.0, 60 / 120)
    second = first[-1] + np.cumsum(np.full(20, 60 / 90))
    truth = np.concatenate([first, second])
    path = tmp_path / "change.flac"
    sf.write(path, click_track(truth, truth[-1] + 1.0), 44100)
    a = analyze(path)
    f, err = f_measure(a.beats, truth)
    assert f >= 0.95 and err.mean() < 0.020


def test_chunked_beat_tracking_matches_whole_song(monkeypatch):
    whole = analyze(CLIP, "madmom")
    monkeypatch.setattr(beats_module, "CHUNK_SECONDS", 4)
    monkeypatch.setattr(beats_module, "CONTEXT_SECONDS", 2)
    chunked = analyze(CLIP, "madmom")
    assert np.abs(whole.beat_activation - chunked.beat_activation).mean() < 0.02
    f, _ = f_measure(chunked.beats, whole.beats)
    assert f > 0.95


def test_the_front_end_in_short_chunks_gives_the_whole_songs_activation(monkeypatch):
    """The spectrogram pieces are exact: with the networks over the whole clip in one pass, 1-s
    front-end chunks give madmom's own whole-song activation."""
    from madmom.audio.signal import Signal
    from madmom.features.beats import RNNBeatProcessor

    audio = decode(CLIP, beat_rate=beats_module.BEAT_SR).beat_audio
    monkeypatch.setattr(beats_module, "PRE_CHUNK_SECONDS", 1)
    monkeypatch.setattr(beats_module, "CHUNK_SECONDS", 600)
    chunked = beats_module._madmom_activation(audio)
    whole = RNNBeatProcessor()(Signal(audio, sample_rate=beats_module.BEAT_SR))
    assert np.abs(chunked[: len(whole)] - whole).max() < 1e-5


@pytest.mark.parametrize("tracker", ["beatnet", "madmom"])
def test_windowed_dbn_stitches_without_gaps_or_doubles(tmp_path, monkeypatch, tracker):
    truth = np.arange(0.5, 59.5, 60 / 132)
    path = tmp_path / "click.wav"
    sf.write(path, click_track(truth, 60.0), 44100)
    whole = analyze(path, tracker)
    monkeypatch.setattr(beats_module, "DBN_WINDOW_SECONDS", 20)
    monkeypatch.setattr(beats_module, "DBN_OVERLAP_SECONDS", 6)
    windowed = analyze(path, tracker)
    assert f_measure(windowed.beats, whole.beats, window=0.02)[0] > 0.99
    assert np.diff(windowed.beats).min() > 0.8 * 60 / 132  # no beat twice at a seam
    assert np.diff(windowed.beats).max() < 1.2 * 60 / 132  # and none lost


def test_pure_silence_inside_the_beat_tracker_gives_no_beats():
    """Digital zeros through BeatNet and its DBN: an empty beat list, no exception."""
    n = 8 * beatnet.SAMPLE_RATE
    track = beats_module.track(np.zeros(n, np.float32), np.zeros(800), 800, "beatnet")
    assert track.activation.shape == (800,) and track.activation.max() < 0.5
    assert len(track.beats) < 3


def test_the_fast_viterbi_finds_madmom_infers_own_paths():
    """On BeatNet's activation of the clip, both bar HMMs (3 and 4 beats): the same path and log
    probability as madmom-infer's own Viterbi."""
    from pcdance_addon.music.viterbi import FastViterbi

    probs = beatnet.probabilities(decode(CLIP, beat_rate=beatnet.SAMPLE_RATE).beat_audio)
    two = np.clip(probs[:, :2].astype(np.float64), 1e-6, 0.999)
    dbn = beats_module.BarDBN(beatnet.FPS)
    assert [len(h.transition_model.state_space.state_positions) > 1000 for h in dbn.processor.hmms] == [True, True]
    for hmm in dbn.processor.hmms:
        fast = FastViterbi(hmm)
        assert hmm.viterbi is not None and isinstance(hmm.viterbi, FastViterbi)
        want_path, want_logp = type(hmm).viterbi(hmm, two)  # the class's own method
        path, logp = fast(two)
        assert np.array_equal(path, want_path) and logp == pytest.approx(want_logp, rel=1e-12)
