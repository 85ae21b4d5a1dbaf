# SPDX-License-Identifier: GPL-3.0-or-later
"""The song's dance style: which of the training data's four ballroom styles the music sounds like.

Two stages, both in ``models/music_style_head.npz`` (fitted by ``tools/train/fit_song_style.py`` on the
Dance with Melody songs outside the test split, balanced class weights):

1. the units: a linear classifier on the music encoder's style embedding of every 2-s unit, its
   probabilities averaged over the song's audible units (what the music sounds like);
2. the song: a linear classifier on those pooled log-probabilities, the bar length (3 or 4 beats,
   from the beat tracker's bar decoder) and the tempo with its octave folded away (``song_inputs``).
   Ballroom styles differ by meter and tempo as much as by sound (the ISMIR 2004 ballroom
   studies); the card's leave-one-dance-out cross-validation measures what each input adds.

Where the tracker decodes no bars (madmom's, librosa's), the song stage cannot run, and the style is
the units' alone. Below the card's threshold, chosen in the folds, the style is shown as unsure,
with the two likeliest. The classes are the ones Dance with Melody has (cha-cha, rumba, tango,
waltz): any other music gets the nearest of them. A song without a steady pulse, or without an
audible unit, is "unknown" rather than a guess. The per-unit embeddings the search uses are not
changed.
"""

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import MODELS_DIR
from ..errors import InputFileError
from .style_choice import FROM_MUSIC, STYLE_NAMES, check_style_choice

HEAD_FILE = "music_style_head.npz"
PROTOTYPE_FILE = "style_prototypes.npz"
UNKNOWN = "unknown"
# A unit counts when its loudest RMS frame is above this level (the rhythm input maps -80..0 dB
# relative to the song's loudest frame to -1..1, so -0.5 is 60 dB down: the beat filter's level).
AUDIBLE_LEVEL = -0.5


@dataclass
class SongStyle:
    """The song's style (a name from STYLE_NAMES, or "unknown"), the probability of that class,
    every class's probability, why the style is unknown when it is, whether the confidence is below
    the card's threshold (``unsure``), and what the style was told from (``basis``)."""

    style: str
    confidence: float
    probabilities: dict = field(default_factory=dict)
    reason: str = ""
    unsure: bool = False
    basis: str = ""

    def runner_up(self) -> tuple[str, float]:
        """The second likeliest style and its probability."""
        ranked = sorted(self.probabilities.items(), key=lambda kv: -kv[1])
        return ranked[1] if len(ranked) > 1 else ("", 0.0)

    def short(self) -> str:
        """The style for a panel line: "waltz (92 %)", or "unsure: rumba 48 % or cha-cha 31 %"."""
        if self.style == UNKNOWN:
            return f"unknown ({self.reason})"
        if self.unsure:
            other, p = self.runner_up()
            return f"unsure: {self.style} {100 * self.confidence:.0f} % or {other} {100 * p:.0f} %"
        return f"{self.style} ({100 * self.confidence:.0f} %)"

    def describe(self) -> str:
        """One line for a report: the style with its confidence, and where the classes come from."""
        if self.style == UNKNOWN:
            return f"style unknown ({self.reason})"
        return f"style {self.short()}; from {self.basis}; classes from the training data: four ballroom styles"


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


@lru_cache(maxsize=4)
def load_song_model(models_dir: str | None = None) -> dict:
    """The song stage: weight [classes, classes + 3], bias, the inputs' mean and scale, and the "unsure" threshold."""
    path = Path(models_dir or MODELS_DIR) / HEAD_FILE
    _, _, classes = load_head(models_dir)  # the file's own checks first
    keys = ("song_weight", "song_bias", "song_mean", "song_scale", "unsure_below")
    try:
        with np.load(path) as f:
            if "song_weight" not in f.files:
                raise InputFileError(path, "has no song-level classifier (an older file: run make train, or reinstall)")
            model = {k: f[k].astype(np.float64) for k in keys}
    except InputFileError:
        raise
    except Exception as exc:  # a key missing or a damaged array, whichever numpy meets first
        raise InputFileError(path, f"not a readable song-level classifier ({type(exc).__name__})") from None
    model["unsure_below"] = float(model["unsure_below"])
    n, width = len(classes), len(classes) + SONG_EXTRA_INPUTS
    shapes_ok = model["song_weight"].shape == (n, width) and model["song_mean"].shape == (width,)
    if not shapes_ok or not all(np.isfinite(v).all() for v in model.values()):
        raise InputFileError(
            path, f"song-level classifier of shape {model['song_weight'].shape}, expected [{n}, {width}]"
        )
    return model


def tempo_angle(tempo_bpm) -> np.ndarray:
    """log2 of the tempo as a point on a circle, [songs, 2]: 60, 120 and 240 bpm are one point, so a
    tracker that locks on half or double the tempo gives the same input (the octave folded away)."""
    angle = 2 * np.pi * np.log2(np.maximum(np.atleast_1d(np.asarray(tempo_bpm, dtype=np.float64)), 1.0))
    return np.stack([np.cos(angle), np.sin(angle)], axis=1)


def bars_of_three(beats_per_bar) -> np.ndarray:
    """1 for bars of 3 beats, 0 for bars of 4, [songs, 1]."""
    return (np.atleast_1d(beats_per_bar) == 3).astype(np.float64)[:, None]


SONG_EXTRA_INPUTS = 3  # beside the classes' log-probabilities: bars of three, and the tempo's angle (2)


def song_inputs(pooled, tempo_bpm, beats_per_bar) -> np.ndarray:
    """The song stage's inputs [songs, classes + 3]: the units' pooled log-probabilities (one per
    class), bars of three (1) and the tempo's angle (2)."""
    pooled = np.atleast_2d(np.asarray(pooled, dtype=np.float64))
    return np.hstack([np.log(np.clip(pooled, 1e-3, None)), bars_of_three(beats_per_bar), tempo_angle(tempo_bpm)])


def song_style(
    style_embedding: np.ndarray,
    rhythm: np.ndarray,
    n_beats: int,
    tempo_bpm: float = float("nan"),
    beats_per_bar: int = 0,
    models_dir=None,
) -> SongStyle:
    """The style of a song from its units' music style embeddings [N, 32], their rhythm input
    [N, 2, 200] (RMS in channel 1), the number of beats the analysis kept, its tempo and its bar
    length (3 or 4; 0 where the tracker decodes no bars, which leaves the units alone to decide)."""
    if n_beats < 2:
        return SongStyle(UNKNOWN, 0.0, reason="no steady pulse, so no dance style")
    audible = np.asarray(rhythm)[:, 1].max(axis=1) > AUDIBLE_LEVEL
    if not audible.any():
        return SongStyle(UNKNOWN, 0.0, reason="no audible unit")
    p, classes = unit_probabilities(np.asarray(style_embedding)[audible], models_dir)
    probabilities = p.mean(axis=0)
    model = load_song_model(None if models_dir is None else str(models_dir))
    if beats_per_bar in (3, 4) and np.isfinite(tempo_bpm):
        x = (song_inputs(probabilities, tempo_bpm, beats_per_bar)[0] - model["song_mean"]) / model["song_scale"]
        logits = model["song_weight"] @ x + model["song_bias"]
        probabilities = np.exp(logits - logits.max())
        probabilities /= probabilities.sum()
        basis = f"its sound, {beats_per_bar} beats a bar and {tempo_bpm:.0f} bpm"
    else:
        basis = "its sound alone (the beat tracker decodes no bars)"
    best = int(np.argmax(probabilities))
    names = {STYLE_NAMES[c]: float(v) for c, v in zip(classes, probabilities, strict=True)}
    confidence = float(probabilities[best])
    return SongStyle(
        STYLE_NAMES[classes[best]], confidence, names, unsure=confidence < model["unsure_below"], basis=basis
    )


def analysis_style(analysis, models_dir=None) -> SongStyle:
    """``song_style`` of a MusicAnalysis: its units embedded with the shipped music encoder."""
    from .encoders import embed_music

    style, _ = embed_music(analysis.logmel, analysis.rhythm, models_dir)
    return song_style(
        style, analysis.rhythm, len(analysis.beats), analysis.tempo_bpm, analysis.beats_per_bar, models_dir
    )


@lru_cache(maxsize=4)
def load_prototypes(models_dir: str | None = None) -> dict:
    """Each style's centre in the music encoder's style space: style name -> [32], the mean over the
    training songs of that style of their units' mean embedding (``tools/train/fit_style_prototypes.py``)."""
    path = Path(models_dir or MODELS_DIR) / PROTOTYPE_FILE
    if not path.exists():
        raise InputFileError(path, "style prototype file not found (run make train, or reinstall the add-on)")
    try:
        with np.load(path) as f:
            centres, classes = f["centres"].astype(np.float64), [str(c) for c in f["classes"]]
    except Exception as exc:  # a damaged file: zip, pickle or key errors, whichever numpy meets first
        raise InputFileError(path, f"not a readable style prototype file ({type(exc).__name__})") from None
    if centres.shape != (len(classes), 32) or set(classes) - set(STYLE_NAMES) or not np.isfinite(centres).all():
        raise InputFileError(path, f"style prototypes of shape {centres.shape} for classes {classes}, expected [n, 32]")
    return {STYLE_NAMES[c]: centres[k] for k, c in enumerate(classes)}


def styled_music(music_style: np.ndarray, style: str, models_dir=None) -> np.ndarray:
    """The song's unit style embeddings [N, 32] as the search should hear them under the Style
    setting: unchanged for FROM_MUSIC; for a chosen style, moved as a whole so that their mean is
    that style's centre (``load_prototypes``). The units keep how they differ from one another
    (what changes through the song), and the song as a whole sounds like the chosen style, for
    both the graph's song similarity (eq. 10) and the style distance (eq. 12)."""
    check_style_choice(style)
    music_style = np.asarray(music_style, dtype=np.float64)
    if style == FROM_MUSIC:
        return music_style
    centres = load_prototypes(None if models_dir is None else str(models_dir))
    if style not in centres:
        raise InputFileError(Path(models_dir or MODELS_DIR) / PROTOTYPE_FILE, f"has no centre for the style '{style}'")
    return music_style - music_style.mean(axis=0, keepdims=True) + centres[style]
