# SPDX-License-Identifier: GPL-3.0-or-later
"""Pairing music and dance units, on a Dance with Melody-format folder the test writes itself."""

import json

import numpy as np
import pytest
import soundfile as sf

from pcdance_addon.errors import InputFileError, SettingError
from pcdance_addon.formats.bvh import load_bvh
from pcdance_addon.rig.canonicalize import canonicalize
from tests.core.tools.test_dance_with_melody import _points_from_canonical, _write_dance
from tools.data import paired_dataset
from tools.data.click_tracks import click_track
from tools.data.paired_dataset import (
    build,
    cross_validation_folds,
    dance_tables,
    load_pairs,
    original_pairs,
    split_masks,
    stratified_split,
)
from tools.data.shared_data import SPLIT_FILE

SCALE, OFFSET = 1.05, 0.25  # a clock correction and an offset large enough to change what pairs


@pytest.fixture
def aligned(monkeypatch):
    monkeypatch.setattr(paired_dataset, "clock_alignment", lambda: (SCALE, {"DANCE_R_1": OFFSET}))


def _folder(tmp_path, salsa_bvh, name="DANCE_R_1", start=50, frames=298, song_s=20.0):
    clip = canonicalize(load_bvh(salsa_bvh))
    folder = tmp_path / name
    points = _points_from_canonical(clip.motion.positions() * 100.0)[:frames]
    _write_dance(folder, points, start=start)
    y = click_track(np.arange(0.5, song_s - 0.5, 0.5), song_s)
    sf.write(folder / "audio.mp3", y, 44100, format="MP3")
    return folder


def _clicks_at(onset, frames, tolerance=3) -> bool:
    """The onset curve peaks within ``tolerance`` frames of each of ``frames`` and is low halfway between."""
    peaks = all(onset[max(0, f - tolerance) : f + tolerance + 1].max() > 0.5 for f in frames)
    between = [(a + b) // 2 for a, b in zip(frames, frames[1:], strict=False)]
    return peaks and all(onset[f] < 0.3 for f in between)


def test_pairs_on_the_corrected_clock_and_offset(tmp_path, salsa_bvh, aligned):
    tables = dance_tables(_folder(tmp_path, salsa_bvh))  # starts 2.0 s + 0.25 s offset into the song
    original = (tables["music_rate"] == 1.0) & (tables["music_pitch"] == 0.0)
    # 298 frames at 25 fps are 11.92 s: 5 units at 25 fps, 6 on the 1.05-times slower song clock.
    assert original.sum() == 6 and tables["style"] == 1
    # Music unit 0 is the song's 2.25-4.25 s: clicks 0.25, 0.75 and 1.25 s into it.
    assert _clicks_at(tables["music_rhythm"][np.flatnonzero(original)[0], 0], [25, 75, 125])


def test_time_stretch_keeps_a_pair_a_pair(tmp_path, salsa_bvh, aligned):
    tables = dance_tables(_folder(tmp_path, salsa_bvh))
    fast = np.flatnonzero(tables["music_rate"] == np.float32(1.08))
    slow = np.flatnonzero(tables["music_rate"] == np.float32(0.92))
    # The dance lasts 12.52 s on the song clock: 11.6 s played 8 % faster, 13.6 s played 8 % slower.
    assert len(fast) == 5 and len(slow) == 6
    # Played 8 % faster, the excerpt starts at 2.25 / 1.08 s and the clicks come every 0.463 s from 2.5 / 1.08.
    assert _clicks_at(tables["music_rhythm"][fast[0], 0], [23, 69, 116, 162])
    assert _clicks_at(tables["music_rhythm"][slow[0], 0], [27, 82, 136])  # every 0.543 s from 2.5 / 0.92
    # Each copy's first dance unit starts on the dance's first frame, as the original's does.
    first = {r: tables["dance_rot6d"][tables["music_dance_row"][rows[0], 0], ..., 0] for r, rows in
             ((1.08, fast), (0.92, slow), (1.0, np.flatnonzero(tables["music_rate"] == 1.0)))}  # fmt: skip
    np.testing.assert_allclose(first[1.08], first[1.0], atol=1e-5)
    np.testing.assert_allclose(first[0.92], first[1.0], atol=1e-5)


def test_pitch_copies_and_mirror_images_share_their_partners(tmp_path, salsa_bvh, aligned):
    tables = dance_tables(_folder(tmp_path, salsa_bvh))
    rate1 = tables["music_rate"] == 1.0
    plain = np.flatnonzero(rate1 & (tables["music_pitch"] == 0.0))
    for semitones in (-2.0, 2.0):
        shifted = np.flatnonzero(rate1 & (tables["music_pitch"] == semitones))
        # The same dance units under a pitch-shifted song: the same rows, other log-mel.
        assert (tables["music_dance_row"][shifted] == tables["music_dance_row"][plain]).all()
        assert np.abs(tables["music_logmel"][shifted] - tables["music_logmel"][plain]).mean() > 0.01
    rows = tables["music_dance_row"][plain]
    assert (rows[:, 1] != rows[:, 0]).all()
    assert np.abs(tables["dance_rot6d"][rows[:, 1]] - tables["dance_rot6d"][rows[:, 0]]).mean() > 0.01


def test_build_load_and_original_pairs(tmp_path, salsa_bvh, aligned):
    folders = [_folder(tmp_path, salsa_bvh, "DANCE_R_1"), _folder(tmp_path, salsa_bvh, "DANCE_W_2", start=0)]
    data, split = build(folders)
    pairs = original_pairs(data)
    # DANCE_W_2 has no offset: 11.92 s x 1.05 from the song's start, 6 units; DANCE_R_1 6 after its start.
    assert pairs["dance"].tolist() == [0] * 6 + [1] * 6 and pairs["unit"].tolist() == list(range(6)) * 2
    assert pairs["style"].tolist() == [1] * 6 + [3] * 6
    # Dance rows point into the whole table: the second dance's rows come after the first's.
    assert (
        data["dance_of_music"][data["music_dance"] == 1].min()
        >= (data["dance_of_music"][data["music_dance"] == 0]).max()
    )
    np.savez(tmp_path / "pairs.npz", **data)
    (tmp_path / "split.json").write_text(json.dumps({"train": ["DANCE_W_2"], "validation": [], "test": ["DANCE_R_1"]}))
    loaded, masks = load_pairs(tmp_path / "pairs.npz", tmp_path / "split.json")
    assert (masks["train"] == (loaded["music_dance"] == 1)).all() and not masks["validation"].any()
    pm = split_masks(loaded, masks)
    assert pm["test"].tolist() == [True] * 6 + [False] * 6


def test_three_splits_by_whole_dances():
    names = [f"DANCE_W_{i}" for i in range(12)] + [f"DANCE_C_{i}" for i in range(5)] + ["DANCE_T_1", "DANCE_R_1"]
    names += ["DANCE_R_2"]
    split = stratified_split(names, seed=3)
    parts = [set(split[k]) for k in ("train", "validation", "test")]
    assert set().union(*parts) == set(names) and sum(map(len, parts)) == len(names)
    assert sum(n.startswith("DANCE_W") for n in split["test"]) == 2
    assert sum(n.startswith("DANCE_W") for n in split["validation"]) == 2
    # Cha-cha: one test dance, then one of the four left for validation; rumba: two dances, one
    # tested, the other too few to validate on; tango's single dance only trains.
    assert sum(n.startswith("DANCE_C") for n in split["validation"]) == 1
    assert not any(n.startswith(("DANCE_R", "DANCE_T")) for n in split["validation"])
    assert "DANCE_T_1" in split["train"]
    assert stratified_split(names, seed=3) == split


def test_the_split_file_is_what_the_split_function_draws():
    """tools/data/split.json, which training and evaluation share, is the function's draw of its dances."""
    stored = json.loads(SPLIT_FILE.read_text())
    names = stored["train"] + stored["validation"] + stored["test"]
    assert stratified_split(names, seed=stored["seed"]) == stored


def test_cross_validation_folds_deal_each_style_round():
    names = [f"DANCE_W_{i}" for i in range(7)] + [f"DANCE_C_{i}" for i in range(3)] + ["DANCE_T_1", "DANCE_R_1"]
    folds = cross_validation_folds(names, k=3)
    assert len(folds) == 3 and not set(folds[0]) & set(folds[1])
    # Every fold holds out one cha-cha dance and two or three waltzes; tango and the lone rumba always train.
    assert [sum(n.startswith("DANCE_C") for n in f) for f in folds] == [1, 1, 1]
    assert sorted(sum(n.startswith("DANCE_W") for n in f) for f in folds) == [2, 2, 3]
    assert not any(n in f for f in folds for n in ("DANCE_T_1", "DANCE_R_1"))
    assert cross_validation_folds(names, k=3) == folds


@pytest.mark.slow
def test_load_pairs_holds_out_a_fold(tmp_path, salsa_bvh, aligned):
    folders = [_folder(tmp_path, salsa_bvh, "DANCE_R_1"), _folder(tmp_path, salsa_bvh, "DANCE_W_2", start=0)]
    folders.append(_folder(tmp_path, salsa_bvh, "DANCE_W_3", start=0))
    data, _ = build(folders)
    np.savez(tmp_path / "pairs.npz", **data)
    split = {"train": ["DANCE_W_2", "DANCE_W_3"], "validation": [], "test": ["DANCE_R_1"], "folds": [["DANCE_W_3"]]}
    (tmp_path / "split.json").write_text(json.dumps(split))
    _, final = load_pairs(tmp_path / "pairs.npz", tmp_path / "split.json")
    _, fold = load_pairs(tmp_path / "pairs.npz", tmp_path / "split.json", fold=0)
    dance = data["music_dance"]
    assert (final["train"] == (dance > 0)).all() and not final["validation"].any()
    assert (fold["train"] == (dance == 1)).all() and (fold["validation"] == (dance == 2)).all()
    assert (fold["test"] == (dance == 0)).all()


def test_bad_pairs_and_split_files_are_named(tmp_path):
    split = tmp_path / "split.json"
    split.write_text(json.dumps({"train": [], "test": [], "folds": [[]]}))
    with pytest.raises(InputFileError, match="paired units file not found"):
        load_pairs(tmp_path / "missing.npz", split)
    with pytest.raises(InputFileError, match="is a folder"):
        load_pairs(tmp_path, split)
    (tmp_path / "junk.npz").write_bytes(b"not numpy")
    with pytest.raises(InputFileError, match="not a paired units file"):
        load_pairs(tmp_path / "junk.npz", split)
    np.savez(tmp_path / "old.npz", music_logmel=np.zeros((1, 1, 96, 200)), dance_names=np.array(["DANCE_W_1"]))
    with pytest.raises(InputFileError, match="older layout"):
        load_pairs(tmp_path / "old.npz", split)
    np.savez(tmp_path / "new.npz", dance_of_music=np.zeros((0, 2), int), dance_names=np.array(["DANCE_W_1"]),
             music_dance=np.zeros(0, int))  # fmt: skip
    with pytest.raises(InputFileError, match="split file not found"):
        load_pairs(tmp_path / "new.npz", tmp_path / "nope.json")
    (tmp_path / "bad.json").write_text(json.dumps({"train": "DANCE_W_1"}))
    with pytest.raises(InputFileError, match="'train' and 'test' lists"):
        load_pairs(tmp_path / "new.npz", tmp_path / "bad.json")
    with pytest.raises(SettingError, match="fold.*1 cross-validation folds"):
        load_pairs(tmp_path / "new.npz", split, fold=3)
