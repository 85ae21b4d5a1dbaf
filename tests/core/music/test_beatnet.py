# SPDX-License-Identifier: GPL-3.0-or-later
"""music/beatnet.py: BeatNet's network, its front end and its decoding."""

import numpy as np
import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.music import beatnet
from pcdance_addon.music import beats as beats_module
from pcdance_addon.music.decode import decode
from tests.core.music import CLIP


def test_beatnet_pieces_equal_the_whole_song(monkeypatch):
    """BeatNet's front end in 1-s pieces gives its whole-clip frames, and the network in 0.5-s
    pieces (its LSTM state carried) its whole-clip output."""
    audio = decode(CLIP, beat_rate=beatnet.SAMPLE_RATE).beat_audio
    whole = beatnet.front_end(audio)
    monkeypatch.setattr(beatnet, "FRONT_END_SECONDS", 1)
    pieces = beatnet.front_end_in_pieces(audio)
    assert whole.shape == pieces.shape == (int(np.ceil(len(audio) / beatnet.HOP)), beatnet.FEATURES)
    assert np.abs(whole - pieces).max() < 1e-5
    session = beatnet.session()
    once = beatnet.run_network(session, whole, piece_frames=len(whole))
    stepped = beatnet.run_network(session, whole, piece_frames=25)
    assert np.abs(once - stepped).max() < 1e-5
    assert np.allclose(once.sum(axis=1), 1.0, atol=1e-5)  # softmax over beat, downbeat, none


def test_beatnet_front_end_is_madmoms():
    """madmom-infer's processors give what BeatNet's own madmom pipeline gives (log_spect.py)."""
    from madmom.audio.signal import FramedSignalProcessor, Signal
    from madmom.audio.spectrogram import (
        FilteredSpectrogramProcessor,
        LogarithmicSpectrogramProcessor,
        SpectrogramDifferenceProcessor,
    )
    from madmom.audio.stft import ShortTimeFourierTransformProcessor

    audio = decode(CLIP, beat_rate=beatnet.SAMPLE_RATE).beat_audio
    data = Signal(audio, sample_rate=beatnet.SAMPLE_RATE, num_channels=1)
    for step in (
        FramedSignalProcessor(frame_size=1411, hop_size=441),
        ShortTimeFourierTransformProcessor(),
        FilteredSpectrogramProcessor(num_bands=24, fmin=30, fmax=17000, norm_filters=True),
        LogarithmicSpectrogramProcessor(mul=1, add=1),
        SpectrogramDifferenceProcessor(diff_ratio=0.5, positive_diffs=True, stack_diffs=np.hstack),
    ):
        data = step(data)
    assert np.abs(np.asarray(data) - beatnet.front_end(audio)).max() < 1e-5


def test_a_corrupt_or_wrong_beat_model_is_named(tmp_path):
    bad = tmp_path / "beat_tracker.onnx"
    bad.write_bytes(b"\x08\x07 this is not a model" * 10)
    with pytest.raises(InputFileError, match="corrupt") as info:
        beatnet.session(bad)
    assert str(bad) in str(info.value)
    with pytest.raises(InputFileError, match="not found"):
        beatnet.session(tmp_path / "missing.onnx")
    other = sorted((beatnet.MODEL_PATH.parent).glob("music_encoder.onnx"))[0]
    with pytest.raises(InputFileError, match="not the beat tracking model"):
        beatnet.session(other)


def test_beatnets_decoding_reports_progress_from_inside_and_can_be_stopped_there():
    """The DBN takes about as long as the network on a long song: it reports every few frames, so a
    cancel raised from progress acts within it, not after it."""
    from pcdance_addon.errors import Cancelled

    audio = decode(CLIP, beat_rate=beatnet.SAMPLE_RATE).beat_audio
    seen = []
    beats_module.track(audio, np.zeros(1200), 1200, "beatnet", progress=seen.append)
    inside = [f for f in seen if beats_module.NETWORK_SHARE < f < 1.0]
    assert len(inside) >= 2  # ticks from inside the Viterbi, between the network and the end

    def stop_in_dbn(fraction):
        if fraction > beats_module.NETWORK_SHARE + 0.01:
            raise Cancelled("beats")

    with pytest.raises(Cancelled):
        beats_module.track(audio, np.zeros(1200), 1200, "beatnet", progress=stop_in_dbn)
