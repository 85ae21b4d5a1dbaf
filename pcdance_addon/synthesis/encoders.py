# SPDX-License-Identifier: GPL-3.0-or-later
"""The M2D-Align encoders at inference: ONNX files run with onnxruntime, loaded once per process.

``music_encoder.onnx``: (logmel [N, 1, 96, 200], rhythm [N, 2, 200]) -> (style [N, 32], rhythm [N, 32]);
``dance_encoder.onnx``: (rot6d [N, 6, 22, 60], rhythm [N, 5, 60]) -> (style [N, 32], rhythm [N, 32]).
"""

import hashlib
from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import MODELS_DIR
from ..errors import InputFileError
from ..formats.database import MotionDatabase

INPUT_SHAPES = {
    "music_encoder.onnx": {"logmel": (1, 96, 200), "rhythm": (2, 200)},
    "dance_encoder.onnx": {"rot6d": (6, 22, 60), "rhythm": (5, 60)},
}
BATCH = 256


@lru_cache(maxsize=8)
def _session(path: str):
    import onnxruntime as ort

    p = Path(path)
    if not p.exists():
        raise InputFileError(p, "encoder model file not found (run make train, or reinstall the add-on)")
    try:
        session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own exception types for a corrupt file
        raise InputFileError(p, f"not a readable ONNX model ({type(exc).__name__}: {str(exc)[:200]})") from None
    expected = INPUT_SHAPES.get(p.name)
    if expected:
        got = {i.name: tuple(i.shape[1:]) for i in session.get_inputs()}
        if got != expected:
            raise InputFileError(p, f"model inputs {got}, this add-on feeds {expected}")
    return session


def _run(name: str, models_dir, **inputs) -> tuple[np.ndarray, np.ndarray]:
    path = str(Path(models_dir or MODELS_DIR) / name)
    session = _session(path)
    expected = INPUT_SHAPES[name]
    n = None
    for key, arr in inputs.items():
        if arr.shape[1:] != expected[key]:
            raise ValueError(f"{name}: input '{key}' has shape {arr.shape}, expected [N, {expected[key]}]")
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}: input '{key}' holds NaN or infinity")
        n = len(arr) if n is None else n
    styles, rhythms = [], []
    for lo in range(0, n, BATCH):
        feed = {k: np.ascontiguousarray(v[lo : lo + BATCH], dtype=np.float32) for k, v in inputs.items()}
        s, r = session.run(None, feed)
        styles.append(s)
        rhythms.append(r)
    if n == 0:
        return np.zeros((0, 32), np.float32), np.zeros((0, 32), np.float32)
    return np.concatenate(styles), np.concatenate(rhythms)


def embed_music(logmel: np.ndarray, rhythm: np.ndarray, models_dir=None):
    """Style and rhythm embeddings [N, 32] of music units."""
    return _run("music_encoder.onnx", models_dir, logmel=logmel, rhythm=rhythm)


def embed_dance(rot6d: np.ndarray, rhythm: np.ndarray, models_dir=None):
    """Style and rhythm embeddings [N, 32] of dance units."""
    return _run("dance_encoder.onnx", models_dir, rot6d=rot6d, rhythm=rhythm)


def encoder_hash(models_dir=None) -> str:
    """SHA-256 over both encoder files: what a database's embeddings are tied to."""
    digest = hashlib.sha256()
    for name in sorted(INPUT_SHAPES):
        digest.update((Path(models_dir or MODELS_DIR) / name).read_bytes())
    return digest.hexdigest()


def embed_units(db: MotionDatabase, models_dir=None) -> MotionDatabase:
    """The database with every unit's dance embeddings from the encoders in ``models_dir``."""
    db.style_embedding, db.rhythm_embedding = embed_dance(db.rot6d, db.rhythm, models_dir)
    db.encoder_sha256 = encoder_hash(models_dir)
    return db


def checked_embeddings(db: MotionDatabase, path="motion database", models_dir=None) -> tuple[np.ndarray, np.ndarray]:
    """The units' embeddings, refusing a database whose embeddings came from other encoder files."""
    if db.style_embedding is None:
        raise InputFileError(path, "has no dance embeddings: rebuild it with the encoders (make models)")
    if db.encoder_sha256 != encoder_hash(models_dir):
        raise InputFileError(
            path, "its embeddings come from other encoder files than the installed ones: rebuild it (make models)"
        )
    return db.style_embedding, db.rhythm_embedding
