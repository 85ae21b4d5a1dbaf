# SPDX-License-Identifier: GPL-3.0-or-later
"""Which figures are marked, where, and which tool measures each: the one list `make figures` and
its check test read."""

from collections.abc import Callable
from dataclasses import dataclass

from tools.figures import render


@dataclass(frozen=True)
class Figure:
    """A marked figure: its name (the markers' and the record's), the document that holds it
    (repository-relative), the tool's command (run with ``--record PATH`` added), what the tool
    needs, how the record is rendered, and whether `make figures` measures it (``by_make_train``:
    make train does, because the figure belongs to a model it fits)."""

    name: str
    document: str
    command: tuple[str, ...]
    render: Callable[[dict], str]
    needs: str
    by_make_train: bool = False


FIGURES = [
    Figure(
        "variety",
        "README.md",
        ("python", "-m", "tools.checks.check_variety", "--seeds", "5"),
        render.variety,
        "../shared (the get-music.sh songs and Dance with Melody), essentia, madmom, mir_eval",
    ),
    Figure(
        "eval-untrained",
        "README.md",
        ("python", "-m", "tools.eval.evaluate", "--untrained-only", "--out", "build/figures/eval"),
        render.evaluation,
        "../shared (Dance with Melody), essentia, madmom, mir_eval",
    ),
    Figure(
        "feet",
        "README.md",
        ("python", "-m", "tools.checks.check_feet"),
        render.feet,
        "../shared (the get-music.sh songs), essentia, madmom, mir_eval",
    ),
    Figure(
        "beat-grid",
        "README.md",
        ("python", "-m", "tools.checks.check_beat_grid"),
        render.beat_grid,
        "../shared (the get-music.sh songs), essentia, madmom, mir_eval",
    ),
    Figure(
        "beat-tracker",
        "README.md",
        ("python", "-m", "tools.checks.check_beat_tracker"),
        render.beat_tracker,
        "../shared (the get-music.sh songs and Dance with Melody), madmom, mir_eval",
    ),
    Figure(
        "musicality",
        "README.md",
        ("python", "-m", "tools.checks.check_musicality"),
        render.musicality,
        "../shared (the get-music.sh songs), essentia, madmom, mir_eval",
    ),
    # The On the Beat preset's Tempo Fit is this tool's choice: measured again, it may name another
    # weight, and then presets.py must follow (the preset test reads this record).
    Figure(
        "tempo-weight",
        "README.md",
        ("python", "-m", "tools.train.choose_tempo_weight"),
        render.tempo_weight,
        "../shared (Dance with Melody), essentia, madmom, mir_eval",
    ),
    Figure(
        "rate-limit",
        "README.md",
        ("python", "-m", "tools.checks.check_rate_limit"),
        render.rate_limit,
        "../shared (Dance with Melody), essentia, madmom, mir_eval",
    ),
    Figure(
        "bench-analysis",
        "README.md",
        ("python", "-m", "tools.checks.bench", "--only", "analysis"),
        render.analysis_bench,
        "../shared (the get-music.sh songs: batcave is cut to each length)",
    ),
    Figure(
        "bench-crowd",
        "README.md",
        ("python", "-m", "tools.checks.bench", "--only", "crowd"),
        render.crowd_bench,
        "nothing beyond the core (the 12-s fixture song and the default database)",
    ),
    Figure(
        "crowd-musicality",
        "README.md",
        ("python", "-m", "tools.checks.check_musicality", "--crowd", "5"),
        render.crowd_musicality,
        "../shared (the get-music.sh songs), essentia, madmom, mir_eval",
    ),
    Figure(
        "bench-search",
        "README.md",
        ("python", "-m", "tools.checks.bench", "--only", "search"),
        render.search_bench,
        "nothing beyond the core (random graphs and the default database)",
    ),
    # The shipped classifier's "unsure" threshold is chosen by this cross-validation, so the figure
    # is measured where the classifier is fitted (fit_song_style, in make train), never apart from it:
    # a figure measured again alone could describe a threshold the shipped file does not have.
    Figure(
        "style-cross-validation",
        "models/music_style_head.md",
        ("python", "-m", "tools.train.fit_song_style"),
        render.style_cross_validation,
        "build/style_songs.npz (python -m tools.train.style_song_features, from ../shared's Dance with Melody)",
        by_make_train=True,
    ),
]


def figure_named(name: str) -> Figure:
    """The registered figure ``name``; a ValueError naming the known ones otherwise."""
    for figure in FIGURES:
        if figure.name == name:
            return figure
    raise ValueError(f"no figure named '{name}': the marked figures are {', '.join(f.name for f in FIGURES)}")
