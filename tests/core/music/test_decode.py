# SPDX-License-Identifier: GPL-3.0-or-later
"""music/decode.py: every format and rate to 16-kHz mono, bad audio named, memory."""

import tracemalloc

import numpy as np
import pytest
import soundfile as sf

from pcdance_addon.errors import InputFileError
from pcdance_addon.music import beats as beats_module
from pcdance_addon.music.analysis import analyze
from pcdance_addon.music.decode import decode
from tests.core.music import CLIP
from tools.data.click_tracks import click_track


@pytest.mark.parametrize(
    "name, rate, channels, fmt",
    [("a.wav", 22050, 1, "WAV"), ("b.flac", 48000, 2, "FLAC"), ("c.ogg", 32000, 2, "OGG"), ("d.mp3", 44100, 2, "MP3")],
)
def test_formats_and_rates_decode_to_16k_mono(tmp_path, name, rate, channels, fmt):
    t = np.arange(int(3.0 * rate)) / rate
    tone = 0.3 * np.sin(2 * np.pi * 440 * t).astype(np.float32)
    data = np.stack([tone] * channels, axis=1) if channels > 1 else tone
    sf.write(tmp_path / name, data, rate, format=fmt)
    song = decode(tmp_path / name)
    assert song.source_rate == rate and song.channels == channels
    assert len(song.audio) == pytest.approx(3.0 * 16000, abs=2000)  # MP3 adds encoder padding
    spectrum = np.abs(np.fft.rfft(song.audio[4000:20000]))
    assert np.fft.rfftfreq(16000, 1 / 16000)[np.argmax(spectrum)] == pytest.approx(440, abs=2)


def test_bad_audio_inputs(tmp_path):
    with pytest.raises(InputFileError, match="not found"):
        analyze(tmp_path / "missing.mp3")
    (tmp_path / "empty.wav").write_bytes(b"")
    with pytest.raises(InputFileError, match="empty file"):
        analyze(tmp_path / "empty.wav")
    (tmp_path / "notes.mp3").write_text("these are not sounds\n" * 50)
    with pytest.raises(InputFileError, match="not an audio file") as info:
        analyze(tmp_path / "notes.mp3")
    assert "notes.mp3" in str(info.value)
    sf.write(tmp_path / "silence.wav", np.zeros(16000 * 5, np.float32), 16000)
    with pytest.raises(InputFileError, match="silent"):
        analyze(tmp_path / "silence.wav")
    sf.write(tmp_path / "short.wav", click_track([0.2, 0.7], 1.5), 44100)
    with pytest.raises(InputFileError, match="shorter than one 2-s unit"):
        analyze(tmp_path / "short.wav")
    with pytest.raises(InputFileError, match="folder"):
        analyze(tmp_path)
    nan = np.full(16000 * 3, np.nan, np.float32)
    sf.write(tmp_path / "nan.wav", nan, 16000, subtype="FLOAT")
    with pytest.raises(InputFileError, match="NaN"):
        analyze(tmp_path / "nan.wav")


def test_truncated_mp3(tmp_path):
    y, sr = sf.read(CLIP, dtype="float32")
    sf.write(tmp_path / "whole.mp3", y, sr, format="MP3")
    data = (tmp_path / "whole.mp3").read_bytes()
    (tmp_path / "cut.mp3").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputFileError, match="truncated") as info:
        analyze(tmp_path / "cut.mp3")
    assert "cut.mp3" in str(info.value)


def test_decode_memory_stays_near_the_output_size(tmp_path):
    minutes = 4
    rng = np.random.default_rng(0)
    noise = (0.1 * rng.standard_normal((44100 * 60 * minutes, 2))).astype(np.float32)
    path = tmp_path / "long.wav"
    sf.write(path, noise, 44100, subtype="PCM_16")
    del noise
    calls = []
    tracemalloc.start()
    song = decode(path, beat_rate=beats_module.BEAT_SR, progress=lambda done, total: calls.append(done / total))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    output = song.audio.nbytes + song.beat_audio.nbytes
    # Decoding all of it at once as float32 stereo would need 2 x the 44.1 kHz output on top.
    assert peak < output * 1.35 + 30e6
    assert len(calls) >= minutes * 6 and calls[-1] == pytest.approx(1.0)
