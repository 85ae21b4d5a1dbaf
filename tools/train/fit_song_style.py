# SPDX-License-Identifier: GPL-3.0-or-later
"""Fit the song-style classifier the add-on shows (models/music_style_head.npz) and write its card.

    python -m tools.train.fit_song_style [--features build/style_songs.npz] [--split tools/data/split.json]
        [--out models]

Reads ``tools.train.style_song_features``'s file. Both stages of ``pcdance_addon.synthesis.song_style``
are fitted on the Dance with Melody songs outside the test split, exactly as
``tools.train.cross_validate_style`` fits them inside each fold:

1. the unit stage, a logistic regression (C 1, balanced) on the audible units' style embeddings;
2. the song stage, a logistic regression (balanced) on ``song_style.song_inputs``: the unit stage's
   pooled log-probabilities, each song's from a fit without it (so the song stage learns how far
   to trust them on songs it has not seen), the bar length and the tempo. Its C is chosen by
   leave-one-out among those songs.

The "unsure" threshold comes from the cross-validation's held-out songs. The card holds the
cross-validation, then the test songs, read once, through the add-on's own code on the written file.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from pcdance_addon.files import atomic_write, write_text_atomic
from pcdance_addon.synthesis import song_style
from tools.data.shared_data import REPO, SPLIT_FILE, needs_data
from tools.figures.markers import marked
from tools.figures.registry import figure_named
from tools.figures.write_figures import keep_record
from tools.train.cross_validate_style import (
    LETTERS,
    UNIT_C,
    choose_c,
    logistic,
    pooled_out_of_fold,
    run,
    song_units,
    standardisation,
)
from tools.train.style_song_features import DEFAULT_OUT as DEFAULT_FEATURES
from tools.train.style_song_features import load_features, test_split_songs


def fit(features, train: np.ndarray) -> dict:
    """Both stages fitted on the songs ``train``: the arrays the head file holds."""
    y = np.array([LETTERS.index(s) for s in features["styles"]])
    units = song_units(features)
    x_units = np.concatenate([u[a] for k, (u, a) in enumerate(units) if train[k]])
    t_units = np.concatenate([np.full(int(a.sum()), y[k]) for k, (u, a) in enumerate(units) if train[k]])
    unit_model = logistic(UNIT_C).fit(x_units, t_units)
    present = unit_model.classes_  # the styles the training songs hold, in LETTERS' order
    # Both stages over the same classes: the song stage reads one log-probability per class the units know.
    pooled = pooled_out_of_fold(units, y, train)[:, present]
    x = song_style.song_inputs(pooled, features["tempo_bpm"], features["bar_length"])
    c = choose_c(x, y, train)
    mean, scale = standardisation(x[train])
    song_model = logistic(c).fit((x[train] - mean) / scale, y[train])
    assert list(song_model.classes_) == list(present)
    return {
        "weight": unit_model.coef_.astype(np.float32),
        "bias": unit_model.intercept_.astype(np.float32),
        "classes": np.array([LETTERS[k] for k in present]),
        "song_weight": song_model.coef_.astype(np.float64),
        "song_bias": song_model.intercept_.astype(np.float64),
        "song_mean": mean,
        "song_scale": scale,
        "song_c": np.float64(c),
    }


def held_out_rows(features, test: np.ndarray, models_dir: Path) -> list[dict]:
    """The add-on's own song style (``song_style.song_style`` on the written file) for every test song."""
    song_style.load_head.cache_clear()
    song_style.load_song_model.cache_clear()
    units = song_units(features)
    rows = []
    for i in np.flatnonzero(test):
        embedding, audible = units[i]
        rhythm = np.where(audible, 0.0, -0.9)[:, None, None] * np.ones((1, 2, 200))  # audible as measured
        found = song_style.song_style(
            embedding,
            rhythm,
            int(features["n_beats"][i]),
            float(features["tempo_bpm"][i]),
            int(features["bar_length"][i]),
            models_dir=models_dir,
        )
        truth = song_style.STYLE_NAMES[str(features["styles"][i])]
        rows.append({"song": str(features["names"][i]), "truth": truth, "found": found})
    return rows


def card(arrays: dict, cv_block: str, rows: list[dict], train_count: int, head_path: Path) -> str:
    """The card's text; ``cv_block`` is the cross-validation's marked figure (``tools/figures``)."""
    import hashlib

    right = sum(r["found"].style == r["truth"] for r in rows)
    lines = [
        "# Song-style classifier",
        "",
        "`music_style_head.npz`: the style the Song panel shows, one of the training data's four ballroom",
        "styles (`pcdance_addon/synthesis/song_style.py`). Two stages:",
        "",
        "1. **Units**: a linear classifier (weights [4, 32]) on the music encoder's style embedding of each",
        "   2-s unit; its probabilities are averaged over the song's audible units.",
        "2. **Song**: a linear classifier (weights [4, 7]) on those averaged log-probabilities, the bar",
        "   length (3 or 4 beats, from the beat tracker's bar decoder) and the tempo with its octave folded",
        "   away (log2 of the bpm as an angle). Where the tracker decodes no bars (madmom's, librosa's), the",
        "   units decide alone.",
        "",
        f"- Data: the {train_count} Dance with Melody songs outside the test split, analysed as the add-on",
        "  analyses any song (`python -m tools.train.style_song_features`). The data never ships.",
        "- Fit: `python -m tools.train.fit_song_style` (in `make train`): logistic regressions with balanced class",
        f"  weights; units C = {UNIT_C:g} (scikit-learn's default, not tuned); song C = {float(arrays['song_c']):g},",
        "  chosen by leave-one-out among the training songs, on unit probabilities from fits that left each",
        "  song out.",
        f"- **Unsure** below {100 * float(arrays['unsure_below']):.0f} % confidence (chosen in the folds, below):",
        "  the panel then shows the two likeliest styles.",
        "- Tango has one song in the data. The classifier can name it, but nothing here measures how well.",
        "",
        cv_block,
        "",
        f"## Test songs (read once, for this card, through the add-on's code): {right} of {len(rows)} right",
        "",
        "| test song | style | shown |",
        "| --- | --- | --- |",
    ]
    for r in rows:
        lines.append(f"| {r['song']} | {r['truth']} | {r['found'].short()} |")
    digest = hashlib.sha256(head_path.read_bytes()).hexdigest()
    lines += ["", "## File", "", f"- `models/{song_style.HEAD_FILE}`: SHA-256 `{digest}`"]
    return "\n".join(lines) + "\n"


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--features", type=Path, default=DEFAULT_FEATURES)
    parser.add_argument("--split", type=Path, default=SPLIT_FILE)
    parser.add_argument("--out", type=Path, default=REPO / "models")
    args = parser.parse_args(argv)
    features = load_features(args.features)
    test_names = test_split_songs(args.split)
    test = np.array([str(n) in test_names for n in features["names"]])
    cv_text, threshold = run(features, sorted(test_names))
    # The cross-validation is the card's marked figure: kept as its record, so that `make figures`
    # and its check read the same figure make train wrote.
    figure = figure_named("style-cross-validation")
    record = keep_record(figure, {"report": cv_text, "unsure_below": threshold})
    cv_block = marked(figure.name, figure.render(record))
    arrays = fit(features, ~test)
    arrays["unsure_below"] = np.float64(threshold)
    head_path = args.out / song_style.HEAD_FILE
    with atomic_write(head_path) as tmp:
        np.savez(tmp, **arrays)
    rows = held_out_rows(features, test, args.out)
    text = card(arrays, cv_block, rows, int((~test).sum()), head_path)
    write_text_atomic(args.out / "music_style_head.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
