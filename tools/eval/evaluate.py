# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`: the paper's comparison (its Tables 2 and 3) on Dance with Melody's held-out dances.

    python -m tools.eval.evaluate [--out reports] [--seeds 3] [--tiny]

Every row dances the same held-out songs from the same database (the training split's dances);
rows with randomness run with several seeds and report mean and spread. The encoder rows (full,
without triplet loss, without rhythm alignment) run once per training seed: seed k dances seed 0's
best path with the encoders trained with seed k (build/train, `make train` or `make eval`), and
their intervals draw the songs once for all seeds. With --tiny (the test's setting: 4 training
dances, 2 songs of 12 s, 1 seed) rows whose encoders are missing use the shipped ones and say so.

Writes reports/eval.md (tables, settings, the command) and PNG figures beside it.
"""

import argparse
import sys
import time
from pathlib import Path

from tools.data.shared_data import REPO
from tools.eval.figures import write_figures
from tools.eval.harness import (
    RESAMPLES,
    ROWS,
    Harness,
    reference_features,
    row_metrics,
    song_intervals,
    songs_without_dances,
)
from tools.eval.report import write_report


def run(out_dir: Path, seeds: int, tiny: bool) -> dict:
    start = time.perf_counter()
    h = Harness(tiny, seeds)
    ref = reference_features(h)
    results, dances_by_row, intervals = {}, {}, {}
    for row in ROWS:
        per_seed, seeds_dances = [], []
        for seed in h.seeds if row.seeded else [0]:
            dances = h.run_row(row, seed)
            per_seed.append(row_metrics(h, dances, ref))
            dances_by_row.setdefault(row.name, dances)
            seeds_dances.append(dances)
        results[row.name] = per_seed
        # Training seeds are the spread the claims are about: their intervals draw songs for all seeds.
        drawn = seeds_dances if row.training_seeds else seeds_dances[:1]
        intervals[row.name] = song_intervals(h, drawn, ref, 20 if tiny else RESAMPLES)
        print(f"{row.name}: {per_seed[0]}", file=sys.stderr)
    unseen = songs_without_dances(h, tiny)
    elapsed = time.perf_counter() - start
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = write_figures(h, dances_by_row, results, out_dir)
    write_report(h, results, intervals, figures, out_dir, elapsed, tiny, unseen)
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "reports")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tiny", action="store_true", help="4 training dances, 2 short songs, 1 seed")
    args = parser.parse_args(argv)
    run(args.out, args.seeds, args.tiny)
    print(f"wrote {args.out / 'eval.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
