# SPDX-License-Identifier: GPL-3.0-or-later
"""Fit the 13 rhythm pseudo-label centroids (K-means, seeded) on the beat features of songs' units.

    python -m tools.train.fit_rhythm_centroids OUT.npz [--dances DANCE_W_1 ...] [--seed 0]

The encoder training fits them on its training split (pass its dances); without --dances every
Dance with Melody song is used, which is only right for inspection.
"""

import argparse
from pathlib import Path

import numpy as np

from tools.data.rhythm_labels import assign_labels, fit_centroids, save_centroids
from tools.data.shared_data import data_set
from tools.data.song_beats import cached_beat_features


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--dances", nargs="*", default=None)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    root = data_set("dance-with-melody")
    songs = sorted(root.glob("DANCE_*/audio.mp3"))
    if args.dances is not None:
        songs = [s for s in songs if s.parent.name in set(args.dances)]
    features = np.concatenate([cached_beat_features(s) for s in songs])
    centroids = fit_centroids(features, seed=args.seed)
    names = ", ".join(s.parent.name for s in songs)
    save_centroids(args.out, centroids, f"K-means seed {args.seed} on {len(features)} units of: {names}")
    sizes = np.bincount(assign_labels(features, centroids), minlength=len(centroids))
    print(f"{args.out}: {len(centroids)} centroids from {len(features)} units of {len(songs)} songs")
    print(f"  units per label: {sizes.tolist()}")


if __name__ == "__main__":
    main()
