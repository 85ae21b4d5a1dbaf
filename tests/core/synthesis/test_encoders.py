# SPDX-License-Identifier: GPL-3.0-or-later
"""The shipped ONNX encoders: parity with PyTorch's outputs at export, batching, and bad files."""

import shutil

import numpy as np
import pytest

from pcdance_addon import MODELS_DIR
from pcdance_addon.errors import InputFileError
from pcdance_addon.synthesis.encoders import INPUT_SHAPES, embed_dance, embed_music, encoder_hash
from tools.data.shared_data import ENCODER_ARTIFACTS


@pytest.fixture(scope="module")
def reference():
    with np.load(ENCODER_ARTIFACTS / "encoder_reference_io.npz") as data:
        return {k: data[k] for k in data.files}


def test_onnx_matches_pytorch_reference(reference):
    style, rhythm = embed_music(reference["music_logmel"], reference["music_rhythm"])
    assert np.abs(style - reference["music_style"]).max() < 1e-4
    assert np.abs(rhythm - reference["music_rhythm_embedding"]).max() < 1e-4
    style, rhythm = embed_dance(reference["dance_rot6d"], reference["dance_rhythm"])
    assert np.abs(style - reference["dance_style"]).max() < 1e-4
    assert np.abs(rhythm - reference["dance_rhythm_embedding"]).max() < 1e-4


def test_batches_of_any_size(reference):
    logmel = np.concatenate([reference["music_logmel"]] * 80)  # 320 units: two batches
    rhythm = np.concatenate([reference["music_rhythm"]] * 80)
    style, _ = embed_music(logmel, rhythm)
    assert style.shape == (320, 32)
    assert np.abs(style[-4:] - reference["music_style"]).max() < 1e-4
    empty_style, empty_rhythm = embed_dance(reference["dance_rot6d"][:0], reference["dance_rhythm"][:0])
    assert empty_style.shape == (0, 32) and empty_rhythm.shape == (0, 32)


def test_bad_inputs_and_files(tmp_path, reference):
    with pytest.raises(ValueError, match="expected"):
        embed_music(reference["music_logmel"][:, :, :64], reference["music_rhythm"])
    bad = reference["dance_rot6d"].copy()
    bad[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        embed_dance(bad, reference["dance_rhythm"])
    with pytest.raises(InputFileError, match="not found"):
        embed_music(reference["music_logmel"], reference["music_rhythm"], models_dir=tmp_path)
    (tmp_path / "music_encoder.onnx").write_bytes(b"not a model at all")
    with pytest.raises(InputFileError, match="not a readable ONNX model"):
        embed_music(reference["music_logmel"], reference["music_rhythm"], models_dir=tmp_path)
    swapped = tmp_path / "swapped"
    swapped.mkdir()
    shutil.copy(MODELS_DIR / "dance_encoder.onnx", swapped / "music_encoder.onnx")
    with pytest.raises(InputFileError, match="model inputs"):
        embed_music(reference["music_logmel"], reference["music_rhythm"], models_dir=swapped)


def test_the_encoder_hash_is_the_files_sha256_and_changes_with_either_file(tmp_path):
    import hashlib
    import shutil

    names = sorted(INPUT_SHAPES)
    assert names == ["dance_encoder.onnx", "music_encoder.onnx"]
    want = hashlib.sha256(b"".join((MODELS_DIR / n).read_bytes() for n in names)).hexdigest()
    assert encoder_hash() == want
    for changed in names:
        copy = tmp_path / changed.replace(".", "_")
        copy.mkdir()
        for name in names:
            shutil.copy(MODELS_DIR / name, copy / name)
        data = bytearray((copy / changed).read_bytes())
        data[-1] ^= 1  # one bit of one file
        (copy / changed).write_bytes(bytes(data))
        assert encoder_hash(copy) != want


def test_shipped_database_carries_embeddings_of_the_shipped_encoders(tmp_path):
    from pcdance_addon import DEFAULT_DATABASE
    from pcdance_addon.formats.database import load_database, save_database
    from pcdance_addon.synthesis.encoders import checked_embeddings, embed_units

    db = load_database(DEFAULT_DATABASE)
    style, rhythm = checked_embeddings(db, DEFAULT_DATABASE)
    assert style.shape == (db.n_units, 32) and rhythm.shape == (db.n_units, 32)
    # They are the encoder's own output for the stored units.
    fresh_style, _ = embed_dance(db.rot6d[:8], db.rhythm[:8])
    assert np.abs(fresh_style - style[:8]).max() < 1e-4
    # A database embedded by other encoder files is refused, naming the file.
    db.encoder_sha256 = "0" * 64
    with pytest.raises(InputFileError, match="other encoder files"):
        checked_embeddings(db, DEFAULT_DATABASE)
    db.style_embedding = None
    with pytest.raises(InputFileError, match="no dance embeddings"):
        checked_embeddings(db, DEFAULT_DATABASE)
    # Embeddings survive a save and a load.
    db = embed_units(load_database(DEFAULT_DATABASE))
    back = load_database(save_database(db, tmp_path / "db.npz"))
    assert np.array_equal(back.style_embedding, db.style_embedding)
    assert back.encoder_sha256 == db.encoder_sha256
