# SPDX-License-Identifier: GPL-3.0-or-later
"""The song's dance style: which of the training data's four ballroom styles the music sounds like.

The music encoder's style embedding of every 2-s unit goes through a linear classifier
(``models/music_style_head.npz``, fitted by ``tools/fit_style_head.py`` on the training dances'
songs, with balanced class weights); the song's style is the class with the highest probability
averaged over its audible units. A song's style is stable over its units, so the average holds
where a single unit is often wrong (models/encoders.md has both figures). The per-unit embeddings
the search uses are not changed.

The classes are the ones Dance with Melody has (cha-cha, rumba, tango, waltz): any other music gets
the nearest of them. A song without a steady pulse, or without an audible unit, is "unknown"
rather than a guess.
"""

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import MODELS_DIR
from ..errors import InputFileError

HEAD_FILE = "music_style_head.npz"
STYLE_NAMES = {"C": "cha-cha", "R": "rumba", "T": "tango", "W": "waltz"}
UNKNOWN = "unknown"
# A unit counts when its loudest RMS frame is above this level (the rhythm input maps -80..0 dB
# relative to the song's loudest frame to -1..1, so -0.5 is 60 dB down: the beat filter's level).
AUDIBLE_LEVEL = -0.5


@dataclass
class SongStyle:
    """The song's style (a name from STYLE_NAMES, or "unknown"), the pooled probability of that
    class, every class's pooled probability, and why the style is unknown when it is."""

    style: str
    confidence: float
    probabilities: dict = field(default_factory=dict)
    reason: str = ""

    def describe(self) -> str:
        """One line for a report: the style with its confidence, and where the classes come from."""
        if self.style == UNKNOWN:
            return f"style unknown ({self.reason})"
        share = f"{100 * self.confidence:.0f} %"
        return f"style {self.style} ({share}; classes from the training data: four ballroom styles)"


@lru_cache(maxsize=4)
def load_head(models_dir: str | None = None) -> tuple[np.ndarray, np.ndarray, tuple]:
    """The classifier's weights [classes, 32], biases [classes] and class letters."""
    path = Path(models_dir or MODELS_DIR) / HEAD_FILE
    if not path.exists():
        raise InputFileError(path, "style classifier file not found (run make train, or reinstall the add-on)")
    try:
        with np.load(path) as f:
            weight, bias, classes = f["weight"].astype(np.float64), f["bias"].astype(np.float64), f["classes"]
    except Exception as exc:  # a damaged file: zip, pickle or key errors, whichever numpy meets first
        raise InputFileError(path, f"not a readable style classifier ({type(exc).__name__})") from None
    classes = tuple(str(c) for c in classes)
    if weight.shape != (len(classes), 32) or bias.shape != (len(classes),) or set(classes) - set(STYLE_NAMES):
        raise InputFileError(path, f"style classifier of shape {weight.shape} for classes {classes}, expected [n, 32]")
    return weight, bias, classes


def unit_probabilities(style_embedding: np.ndarray, models_dir=None) -> tuple[np.ndarray, tuple]:
    """Per unit, the probability of each class [N, classes], and the class letters."""
    weight, bias, classes = load_head(None if models_dir is None else str(models_dir))
    logits = np.asarray(style_embedding, dtype=np.float64) @ weight.T + bias
    logits -= logits.max(axis=1, keepdims=True)
    p = np.exp(logits)
    return p / p.sum(axis=1, keepdims=True), classes


def song_style(style_embedding: np.ndarray, rhythm: np.ndarray, n_beats: int, models_dir=None) -> SongStyle:
    """The style of a song from its units' music style embeddings [N, 32], their rhythm input
    [N, 2, 200] (RMS in channel 1) and the number of beats the analysis kept."""
    if n_beats < 2:
        return SongStyle(UNKNOWN, 0.0, reason="no steady pulse, so no dance style")
    audible = np.asarray(rhythm)[:, 1].max(axis=1) > AUDIBLE_LEVEL
    if not audible.any():
        return SongStyle(UNKNOWN, 0.0, reason="no audible unit")
    p, classes = unit_probabilities(np.asarray(style_embedding)[audible], models_dir)
    pooled = p.mean(axis=0)
    best = int(np.argmax(pooled))
    names = {STYLE_NAMES[c]: float(v) for c, v in zip(classes, pooled, strict=True)}
    return SongStyle(STYLE_NAMES[classes[best]], float(pooled[best]), names)


def analysis_style(analysis, models_dir=None) -> SongStyle:
    """``song_style`` of a MusicAnalysis: its units embedded with the shipped music encoder."""
    from .encoders import embed_music

    style, _ = embed_music(analysis.logmel, analysis.rhythm, models_dir)
    return song_style(style, analysis.rhythm, len(analysis.beats), models_dir)
