# SPDX-License-Identifier: GPL-3.0-or-later
"""The style cross-validation and the shipped classifier's fit, on songs with known answers."""

import numpy as np
import pytest

from pcdance_addon.synthesis import song_style
from tools.train import cross_validate_style as cv
from tools.train.fit_song_style import fit, held_out_rows

STYLE_TEMPO = {"C": 124.0, "R": 100.0, "W": 86.0}


def synthetic_songs(per_style=4, units=6, sound=0.0, seed=0):
    """Songs whose bar length and tempo give their style away (waltz in 3, cha-cha fast, rumba slow),
    and whose unit embeddings are noise plus ``sound`` times a direction per style."""
    rng = np.random.default_rng(seed)
    direction = {c: rng.normal(size=32) for c in STYLE_TEMPO}
    names, styles, embedding, tempo, bars = [], [], [], [], []
    for c, bpm in STYLE_TEMPO.items():
        for k in range(per_style):
            names.append(f"DANCE_{c}_{k}")
            styles.append(c)
            embedding.append(rng.normal(size=(units, 32)) + sound * direction[c])
            tempo.append(bpm * rng.uniform(0.98, 1.02) * (2.0 if k == 0 else 1.0))  # one song at double tempo
            bars.append(3 if c == "W" else 4)
    n = len(names)
    return {
        "names": np.array(names),
        "styles": np.array(styles),
        "unit_counts": np.full(n, units),
        "style_embedding": np.concatenate(embedding).astype(np.float32),
        "audible": np.ones(n * units, dtype=bool),
        "tempo_bpm": np.array(tempo),
        "n_beats": np.full(n, 40),
        "bar_length": np.array(bars),
    }


def _balanced(result, name):
    pred = result["probabilities"][name].argmax(axis=1)
    return cv.balanced(pred, result["y"], sorted(set(result["y"].tolist())))


@pytest.mark.slow
def test_meter_and_tempo_tell_styles_apart_when_the_sound_cannot():
    features = synthetic_songs(sound=0.0)
    result = cv.cross_validate(features, progress=lambda _: None)
    # The octave folded away: the double-tempo songs are read like the others.
    assert _balanced(result, "meter + tempo") == 1.0
    assert _balanced(result, "embedding") < 0.7  # noise: near chance (1/3)
    # Noise beside them costs the combined model little, with 11 songs to fit on.
    assert _balanced(result, "embedding + meter + tempo") >= 0.75
    # Leave-one-out on a balanced set: the held-out song's style is always the rarest among the rest.
    assert _balanced(result, "majority") == 0.0


@pytest.mark.slow
def test_the_sound_tells_styles_apart_when_meter_and_tempo_cannot():
    features = synthetic_songs(sound=3.0, seed=1)
    features["bar_length"][:] = 4
    features["tempo_bpm"][:] = 110.0
    result = cv.cross_validate(features, progress=lambda _: None)
    assert _balanced(result, "embedding") == 1.0 and _balanced(result, "embedding + meter + tempo") == 1.0
    assert _balanced(result, "meter + tempo") < 0.7


def test_the_unsure_threshold_is_the_lowest_confidence_above_which_nine_in_ten_are_right():
    confidence = np.array([0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95, 0.95, 0.95, 0.95])
    right = np.array([0, 0, 1, 0, 1, 1, 1, 1, 1, 1], dtype=bool)
    # At 0.4: 7 of 9 right; at 0.5: 7 of 8; at 0.6: 6 of 7; at 0.7: 6 of 6.
    assert cv.unsure_threshold(confidence, right) == 0.7
    assert cv.unsure_threshold(confidence, np.ones(10, dtype=bool)) == cv.UNSURE_GRID[0]


def test_the_shipped_fit_round_trips_through_the_add_ons_own_code(tmp_path):
    features = synthetic_songs(per_style=5, sound=0.5, seed=2)
    test = np.zeros(len(features["names"]), dtype=bool)
    test[[4, 9, 14]] = True  # one song of each style, never fitted on
    arrays = fit(features, ~test)
    arrays["unsure_below"] = np.float64(0.5)
    np.savez(tmp_path / song_style.HEAD_FILE, **arrays)
    rows = held_out_rows(features, test, tmp_path)
    assert [r["found"].style for r in rows] == [r["truth"] for r in rows] == ["cha-cha", "rumba", "waltz"]
    assert all("beats a bar" in r["found"].basis for r in rows)
    song_style.load_head.cache_clear()
    song_style.load_song_model.cache_clear()


def test_a_missing_folder_or_junk_features_file_is_named_with_exit_status_2(tmp_path, capsys):
    junk = tmp_path / "junk.npz"
    junk.write_text("junk")
    for path, message in ((tmp_path / "none.npz", "not found"), (tmp_path, "not a song features file"),
                          (junk, "not a song features file")):  # fmt: skip
        assert cv.main(["--features", str(path), "--out", str(tmp_path / "cv.md")]) == 2
        err = capsys.readouterr().err
        assert f"{path}: {message}" in err and "Traceback" not in err
    assert not (tmp_path / "cv.md").exists()
