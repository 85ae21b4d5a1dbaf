# SPDX-License-Identifier: GPL-3.0-or-later
"""The Style setting: a style the user chooses drives the search's style term, instead of the music's."""

import shutil

import numpy as np
import pytest

from pcdance_addon import DEFAULT_DATABASE, MODELS_DIR
from pcdance_addon.errors import InputFileError, SettingError
from pcdance_addon.synthesis import song_style
from pcdance_addon.synthesis.costs import embedding_distance
from pcdance_addon.synthesis.generate import dance_for, prepare
from pcdance_addon.synthesis.settings import SynthesisSettings
from tests.conftest import FIXTURES

CLIP = FIXTURES / "xmoto_madeirastew_trim.ogg"


@pytest.fixture(scope="module")
def setup():
    return prepare(CLIP)


def test_the_shipped_prototypes_are_one_centre_per_style():
    centres = song_style.load_prototypes()
    assert set(centres) == set(song_style.STYLE_NAMES.values())
    stacked = np.stack(list(centres.values()))
    assert stacked.shape == (4, 32) and np.isfinite(stacked).all()
    # Four distinct points: a file of one centre repeated would make every choice the same.
    assert np.linalg.norm(stacked[:, None] - stacked[None], axis=-1)[~np.eye(4, dtype=bool)].min() > 0.1


def test_a_chosen_style_moves_the_songs_embeddings_onto_its_centre_and_keeps_their_differences(setup):
    music = setup.music_style.astype(np.float64)
    assert song_style.styled_music(music, "music") is not None
    assert np.array_equal(song_style.styled_music(music, "music"), music)
    moved = song_style.styled_music(music, "waltz")
    assert moved.mean(axis=0) == pytest.approx(song_style.load_prototypes()["waltz"], abs=1e-9)
    assert np.allclose(np.diff(moved, axis=0), np.diff(music, axis=0))


def test_a_chosen_style_other_than_the_detected_one_changes_the_dance_towards_that_style(setup):
    detected = song_style.analysis_style(setup.analysis).style
    chosen = next(s for s in ("waltz", "rumba") if s != detected)
    centre = song_style.load_prototypes()[chosen][None]
    heard = dance_for(setup, CLIP, SynthesisSettings())
    styled = dance_for(setup, CLIP, SynthesisSettings(style=chosen))
    assert not np.array_equal(heard.result.path, styled.result.path)

    def distance_to_chosen(dance):
        # How far the units the dance plays are from the chosen style's centre, in the style term's own distance.
        return float(embedding_distance(centre, setup.dance_style[dance.result.path]).mean())

    assert distance_to_chosen(styled) < distance_to_chosen(heard)


def test_an_unknown_style_is_refused_by_name():
    with pytest.raises(SettingError, match="style.*'foxtrot' is not one of music, cha-cha, rumba, tango, waltz"):
        SynthesisSettings(style="foxtrot").check()
    with pytest.raises(SettingError, match="'Waltz' is not one of"):
        song_style.styled_music(np.zeros((3, 32)), "Waltz")


def test_a_missing_or_damaged_prototype_file_is_named(tmp_path):
    shutil.copy(MODELS_DIR / song_style.HEAD_FILE, tmp_path / song_style.HEAD_FILE)
    with pytest.raises(InputFileError, match="style_prototypes.npz.*not found"):
        song_style.styled_music(np.zeros((3, 32)), "tango", models_dir=tmp_path)
    (tmp_path / song_style.PROTOTYPE_FILE).write_bytes(b"not a zip")
    with pytest.raises(InputFileError, match="style_prototypes.npz.*not a readable style prototype file"):
        song_style.styled_music(np.zeros((3, 32)), "tango", models_dir=tmp_path)
    np.savez(tmp_path / song_style.PROTOTYPE_FILE, centres=np.zeros((1, 32)), classes=np.array(["W"]))
    song_style.load_prototypes.cache_clear()
    with pytest.raises(InputFileError, match="has no centre for the style 'tango'"):
        song_style.styled_music(np.zeros((3, 32)), "tango", models_dir=tmp_path)
    song_style.load_prototypes.cache_clear()


def test_a_style_chosen_with_a_database_without_style_embeddings_is_refused(default_db, tmp_path):
    db = default_db
    with np.load(DEFAULT_DATABASE) as f:
        arrays = {k: f[k] for k in f.files if k not in ("style_embedding", "rhythm_embedding")}
    bare = tmp_path / "bare.npz"
    np.savez(bare, **arrays)
    assert db.style_embedding is not None
    with pytest.raises(InputFileError, match="bare.npz.*has no dance embeddings"):
        prepare(CLIP, bare)
