# SPDX-License-Identifier: GPL-3.0-or-later
"""Pairing music and dance units, on a Dance with Melody-format folder the test writes itself."""

import numpy as np
import soundfile as sf

from pcdance_addon.formats.bvh import load_bvh
from pcdance_addon.rig.canonicalize import canonicalize
from tests.core.test_dance_with_melody import _points_from_canonical, _write_dance
from tests.core.test_music import click_track
from tools.paired_dataset import build, dance_pairs, stratified_split


def _folder(tmp_path, salsa_bvh, name="DANCE_R_1", start=50):
    clip = canonicalize(load_bvh(salsa_bvh))
    folder = tmp_path / name
    _write_dance(folder, _points_from_canonical(clip.motion.positions() * 100.0), start=start)
    y = click_track(np.arange(0.5, 9.5, 0.5), 10.0)
    sf.write(folder / "audio.mp3", y, 44100, format="MP3")
    return folder


def test_pairs_line_up_with_start_position(tmp_path, salsa_bvh):
    folder = _folder(tmp_path, salsa_bvh, start=50)  # the dance starts 2.0 s into the song
    pairs = dance_pairs(folder)
    assert pairs["dance_rot6d"].shape[1:] == (6, 22, 60) and pairs["music_logmel"].shape[1:] == (1, 96, 200)
    # The dance is 12 s (300 frames at 25 fps) but the song has only 8 s after the start: 4 pairs.
    assert len(pairs["unit"]) == 4 and pairs["style"].tolist() == [1] * 4
    # Music unit 0 is the song's 2.0-4.0 s: its onset curve peaks at the clicks of 2.5, 3.0, 3.5 s.
    onset = pairs["music_rhythm"][0, 0]
    peaks = np.sort(np.argsort(onset)[-4:])
    assert any(abs(p - 50) <= 3 for p in peaks) and any(abs(p - 100) <= 3 for p in peaks)


def test_stratified_split_by_whole_dances():
    names = [f"DANCE_W_{i}" for i in range(10)] + [f"DANCE_C_{i}" for i in range(5)] + ["DANCE_T_1"]
    split = stratified_split(names, seed=3)
    assert set(split["train"]) | set(split["test"]) == set(names)
    assert not set(split["train"]) & set(split["test"])
    assert sum(n.startswith("DANCE_W") for n in split["test"]) == 2
    assert sum(n.startswith("DANCE_C") for n in split["test"]) == 1
    assert "DANCE_T_1" in split["train"]
    assert stratified_split(names, seed=3) == split


def test_build_concatenates_dances(tmp_path, salsa_bvh):
    folders = [_folder(tmp_path, salsa_bvh, "DANCE_R_1"), _folder(tmp_path, salsa_bvh, "DANCE_W_2", start=0)]
    data, split = build(folders)
    assert data["dance"].tolist() == [0] * 4 + [1] * 5
    assert data["dance_names"].tolist() == ["DANCE_R_1", "DANCE_W_2"]
    assert set(split["train"]) | set(split["test"]) == {"DANCE_R_1", "DANCE_W_2"}
