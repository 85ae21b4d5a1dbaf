# SPDX-License-Identifier: GPL-3.0-or-later
"""music/features.py: the units' features, whole song or in chunks."""

import numpy as np
import soundfile as sf

from pcdance_addon.music.analysis import analyze
from pcdance_addon.music.decode import decode
from tests.core.music import CLIP
from tools.data.click_tracks import click_track


def test_beat_feature_ignores_phase(tmp_path):
    feats = []
    for offset in (0.5, 0.75):
        truth = np.arange(offset, 12.0, 0.5)
        path = tmp_path / f"c{offset}.wav"
        sf.write(path, click_track(truth, 12.0), 44100)
        feats.append(analyze(path).beat_feature[1:-1])
    assert np.abs(feats[0] - feats[1]).mean() < 0.1


def test_chunked_features_equal_a_whole_song_pass(monkeypatch):
    from pcdance_addon.music import features as music_features

    song = decode(CLIP, beat_rate=None)
    whole = music_features.song_frames(song.audio, 6)
    monkeypatch.setattr(music_features, "CHUNK_FRAMES", 170)  # not a divisor of the unit or the song
    chunked = music_features.song_frames(song.audio, 6)
    for key in ("logmel", "onset", "rms"):
        assert np.abs(whole[key] - chunked[key]).max() < 1e-4, key
