# SPDX-License-Identifier: GPL-3.0-or-later
"""The song's style: the shipped classifier over the music encoder, pooled over the song's units."""

import json

import numpy as np
import pytest
import soundfile as sf

from pcdance_addon import MODELS_DIR
from pcdance_addon.errors import InputFileError
from pcdance_addon.music.analysis import analyze
from pcdance_addon.synthesis import song_style
from pcdance_addon.synthesis.encoders import embed_music
from tests.conftest import FIXTURES

CLIP = FIXTURES / "xmoto_madeirastew_trim.ogg"


def test_the_shipped_classifier_has_the_training_data_classes():
    weight, bias, classes = song_style.load_head()
    assert classes == ("C", "R", "T", "W") and weight.shape == (4, 32) and bias.shape == (4,)
    assert np.isfinite(weight).all() and np.abs(weight).max() > 0


def test_a_song_gets_one_of_the_four_styles_from_its_sound_bars_and_tempo():
    analysis = analyze(CLIP)
    found = song_style.analysis_style(analysis)
    assert found.style in song_style.STYLE_NAMES.values()
    assert sum(found.probabilities.values()) == pytest.approx(1.0)
    assert found.confidence == max(found.probabilities.values())
    assert analysis.beats_per_bar in (3, 4)
    assert f"{analysis.beats_per_bar} beats a bar" in found.describe()
    # The units' stage alone is the mean of the units' own probabilities, not of a single unit's.
    embedding, _ = embed_music(analysis.logmel, analysis.rhythm)
    per_unit, classes = song_style.unit_probabilities(embedding)
    alone = song_style.song_style(embedding, analysis.rhythm, len(analysis.beats), analysis.tempo_bpm, 0)
    assert alone.probabilities == pytest.approx(
        {song_style.STYLE_NAMES[c]: v for c, v in zip(classes, per_unit.mean(axis=0), strict=True)}
    )
    # The song stage moves them (the probabilities differ by more than rounding).
    assert max(abs(found.probabilities[k] - alone.probabilities[k]) for k in found.probabilities) > 0.01
    assert "ballroom" in found.describe() and found.style in found.describe()


def test_units_without_sound_do_not_vote():
    """Units more than 60 dB below the song's loudest frame are left out of the average."""
    rng = np.random.default_rng(0)
    weight, bias, classes = song_style.load_head()
    # One unit the classifier reads as the first class, two that it reads as the last.
    first, last = weight[0] - weight.mean(0), weight[-1] - weight.mean(0)
    embedding = np.stack([first, last, last]) * 20 + 0.01 * rng.normal(size=(3, 32))
    loud = np.zeros((3, 2, 200))
    assert song_style.song_style(embedding, loud, n_beats=8).style == song_style.STYLE_NAMES[classes[-1]]
    quiet_last = loud.copy()
    quiet_last[1:, 1] = -0.9
    assert song_style.song_style(embedding, quiet_last, n_beats=8).style == song_style.STYLE_NAMES[classes[0]]
    all_quiet = np.full((3, 2, 200), -0.9)
    found = song_style.song_style(embedding, all_quiet, n_beats=8)
    assert found.style == song_style.UNKNOWN and "audible" in found.reason


def test_a_song_without_a_pulse_is_unknown_not_a_guess(tmp_path):
    t = np.arange(int(12 * 22050)) / 22050
    sf.write(tmp_path / "tone.wav", (0.3 * np.sin(2 * np.pi * 220 * t)).astype(np.float32), 22050)
    found = song_style.analysis_style(analyze(tmp_path / "tone.wav"))
    assert found.style == song_style.UNKNOWN and found.confidence == 0.0
    assert "pulse" in found.describe()


def test_a_damaged_or_wrong_classifier_file_is_named(tmp_path):
    for name in ("music_encoder.onnx", "dance_encoder.onnx"):
        (tmp_path / name).write_bytes((MODELS_DIR / name).read_bytes())
    embedding = np.zeros((2, 32))
    rhythm = np.zeros((2, 2, 200))
    with pytest.raises(InputFileError, match="style classifier file not found"):
        song_style.song_style(embedding, rhythm, 8, models_dir=tmp_path)
    (tmp_path / song_style.HEAD_FILE).write_bytes(b"not a zip")
    song_style.load_head.cache_clear()
    with pytest.raises(InputFileError, match="music_style_head.npz.*not a readable style classifier"):
        song_style.song_style(embedding, rhythm, 8, models_dir=tmp_path)
    song_style.load_head.cache_clear()
    with open(tmp_path / song_style.HEAD_FILE, "wb") as f:
        np.savez(f, weight=np.zeros((4, 16)), bias=np.zeros(4), classes=np.array(["C", "R", "T", "W"]))
    with pytest.raises(InputFileError, match="expected \\[n, 32\\]"):
        song_style.song_style(embedding, rhythm, 8, models_dir=tmp_path)
    song_style.load_head.cache_clear()


@pytest.mark.slow
def test_analyze_prints_the_style_and_its_classes():
    from tests.core.test_cli import _run

    out = _run("analyze", str(CLIP), "--json")
    assert out.returncode == 0, out.stderr
    style = json.loads(out.stdout)["style"]
    assert style["style"] in song_style.STYLE_NAMES.values()
    assert sum(style["probabilities"].values()) == pytest.approx(1.0, abs=0.01)
    assert "ballroom" in style["classes"] and "beats a bar" in style["basis"] and style["unsure"] in (True, False)
    text = _run("analyze", str(CLIP))
    assert style["style"] in text.stdout and "training data" in text.stdout and "a bar" in text.stdout


def test_the_song_stage_reads_the_meter_and_the_tempo_whatever_its_octave():
    """The clip's own sound with bars of 3 at a waltz's tempo and with bars of 4 at a cha-cha's: the
    bar length and the tempo move the style, and a tracker locked on double the tempo gives the same
    answer."""
    analysis = analyze(CLIP)
    sound, _ = embed_music(analysis.logmel, analysis.rhythm)
    three = song_style.song_style(sound, analysis.rhythm, 40, tempo_bpm=88.0, beats_per_bar=3)
    four = song_style.song_style(sound, analysis.rhythm, 40, tempo_bpm=125.0, beats_per_bar=4)
    assert three.probabilities["waltz"] > four.probabilities["waltz"] + 0.2
    assert four.probabilities["cha-cha"] > three.probabilities["cha-cha"] + 0.2
    assert "3 beats a bar and 88 bpm" in three.describe()
    doubled = song_style.song_style(sound, analysis.rhythm, 40, tempo_bpm=176.0, beats_per_bar=3)
    assert doubled.probabilities == pytest.approx(three.probabilities, abs=1e-9)
    alone = song_style.song_style(sound, analysis.rhythm, 40, tempo_bpm=88.0, beats_per_bar=0)
    assert "sound alone" in alone.describe()


def test_below_the_cards_threshold_the_style_is_unsure_and_shows_the_two_likeliest():
    threshold = song_style.load_song_model()["unsure_below"]
    assert 0.25 < threshold < 1.0
    rng = np.random.default_rng(1)
    loud = np.zeros((4, 2, 200))
    seen = set()
    for _ in range(40):
        found = song_style.song_style(
            rng.normal(size=(4, 32)), loud, 40, tempo_bpm=rng.uniform(70, 140), beats_per_bar=int(rng.choice([3, 4]))
        )
        assert found.unsure == (found.confidence < threshold)
        seen.add(found.unsure)
        if found.unsure:
            other, p = found.runner_up()
            assert found.short() == f"unsure: {found.style} {100 * found.confidence:.0f} % or {other} {100 * p:.0f} %"
            assert p == sorted(found.probabilities.values())[-2]
        else:
            assert found.short() == f"{found.style} ({100 * found.confidence:.0f} %)"
    assert seen == {True, False}  # both cases came up


def test_an_older_classifier_file_without_the_song_stage_is_named(tmp_path):
    with np.load(MODELS_DIR / song_style.HEAD_FILE) as f:
        units_only = {k: f[k] for k in ("weight", "bias", "classes")}
    np.savez(tmp_path / song_style.HEAD_FILE, **units_only)
    song_style.load_song_model.cache_clear()
    with pytest.raises(InputFileError, match="music_style_head.npz.*has no song-level classifier"):
        song_style.song_style(np.zeros((2, 32)), np.zeros((2, 2, 200)), 8, 100.0, 4, models_dir=tmp_path)
    song_style.load_song_model.cache_clear()
    # One with the song stage's weights but not the rest: named, not a KeyError.
    with np.load(MODELS_DIR / song_style.HEAD_FILE) as f:
        partial = {k: f[k] for k in f.files if k != "unsure_below"}
    np.savez(tmp_path / song_style.HEAD_FILE, **partial)
    song_style.load_head.cache_clear()
    with pytest.raises(InputFileError, match="music_style_head.npz.*not a readable song-level classifier"):
        song_style.song_style(np.zeros((2, 32)), np.zeros((2, 2, 200)), 8, 100.0, 4, models_dir=tmp_path)
    song_style.load_song_model.cache_clear()
    song_style.load_head.cache_clear()
