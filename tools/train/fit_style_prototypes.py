# SPDX-License-Identifier: GPL-3.0-or-later
"""Each style's centre in the music encoder's style space, for the Style setting (models/style_prototypes.npz).

    python -m tools.train.fit_style_prototypes [--features build/style_songs.npz] [--out models]

Reads the song features of ``tools.train.style_song_features``. A style's centre is the mean, over the
Dance with Melody songs of that style outside the test split (tools/data/split.json: training and
validation songs), of each song's mean style embedding over its audible units: every song counts
once, however long it is. ``song_style.styled_music`` moves a song's embeddings onto the chosen
style's centre. Nothing here is tuned. The card gives each centre's song count and how far the
centres are from one another, against how far the songs of one style lie from their own centre.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from pcdance_addon.files import atomic_write, write_text_atomic
from pcdance_addon.synthesis.song_style import PROTOTYPE_FILE, STYLE_NAMES
from tools.data.shared_data import REPO, SPLIT_FILE, needs_data
from tools.train.style_song_features import DEFAULT_OUT as DEFAULT_FEATURES
from tools.train.style_song_features import load_features, test_split_songs


def song_means(features) -> np.ndarray:
    """Each song's mean style embedding over its audible units (over all units when none is), [songs, 32]."""
    bounds = np.concatenate([[0], np.cumsum(features["unit_counts"])])
    means = []
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        units, audible = features["style_embedding"][lo:hi], features["audible"][lo:hi]
        means.append((units[audible] if audible.any() else units).mean(axis=0))
    return np.asarray(means, dtype=np.float64)


def centres(means: np.ndarray, styles: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, tuple]:
    """Per style letter with a kept song, the mean of its kept songs' means: [classes, 32] and the letters."""
    letters = tuple(c for c in STYLE_NAMES if (keep & (styles == c)).any())
    return np.stack([means[keep & (styles == c)].mean(axis=0) for c in letters]), letters


def card(letters, counts, table, spread) -> str:
    lines = [
        "# Style prototypes",
        "",
        "`style_prototypes.npz`: each ballroom style's centre (classes, centres [4, 32]) in the music encoder's",
        "style space. With the *Style* setting on a style instead of *From the Music*, the search hears the",
        "song's unit embeddings moved as a whole onto that centre (`pcdance_addon/synthesis/song_style.py`,",
        "`styled_music`): the graph's song similarity (eq. 10) and the style distance (eq. 12) then ask for",
        "that style's material.",
        "",
        "- Data: the Dance with Melody songs outside the test split (`tools/data/split.json`), analysed as the",
        "  add-on analyses any song (`python -m tools.train.style_song_features`); the data never ships.",
        "- Fit: `python -m tools.train.fit_style_prototypes`. A centre is the mean of its songs' mean embeddings",
        "  (audible units), so each song counts once. Nothing is tuned.",
        "- Tango has one song here (DANCE_T_5): its centre is that song's.",
        "",
        "Distance between centres (Euclidean), and the median distance of a style's songs from their own centre:",
        "",
        "| style | songs | " + " | ".join(STYLE_NAMES[c] for c in letters) + " | own songs |",
        "| --- | ---: | " + " | ".join("---:" for _ in letters) + " | ---: |",
    ]
    for k, c in enumerate(letters):
        cells = " | ".join(f"{table[k, j]:.2f}" for j in range(len(letters)))
        lines.append(f"| {STYLE_NAMES[c]} | {counts[k]} | {cells} | {spread[k]:.2f} |")
    return "\n".join(lines) + "\n"


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--features", type=Path, default=DEFAULT_FEATURES)
    parser.add_argument("--split", type=Path, default=SPLIT_FILE)
    parser.add_argument("--out", type=Path, default=REPO / "models")
    args = parser.parse_args(argv)
    features = load_features(args.features)
    test = test_split_songs(args.split)
    names, styles = features["names"], features["styles"]
    keep = np.array([n not in test for n in names])
    means = song_means(features)
    table_centres, letters = centres(means, styles, keep)
    counts = [int((keep & (styles == c)).sum()) for c in letters]
    table = np.linalg.norm(table_centres[:, None] - table_centres[None], axis=-1)
    spread = [
        float(np.median(np.linalg.norm(means[keep & (styles == c)] - table_centres[k], axis=1)))
        for k, c in enumerate(letters)
    ]
    with atomic_write(args.out / PROTOTYPE_FILE) as tmp:
        np.savez(tmp, centres=table_centres.astype(np.float32), classes=np.array(letters))
    write_text_atomic(args.out / "style_prototypes.md", card(letters, counts, table, spread))
    print(card(letters, counts, table, spread))
    return 0


if __name__ == "__main__":
    sys.exit(main())
