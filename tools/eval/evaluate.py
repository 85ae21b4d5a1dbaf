# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`: the paper's comparison (its Tables 2 and 3) on Dance with Melody's held-out dances.

    python -m tools.eval.evaluate [--out reports] [--seeds 3] [--tiny] [--untrained-only] [--record JSON]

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
    COLUMNS,
    RESAMPLES,
    ROWS,
    Harness,
    aggregate,
    bootstrap_draws,
    dance_record,
    finite_mean,
    reference_features,
    row_intervals,
    songs_without_dances,
    style_baselines,
)
from tools.eval.report import claim_results, eval_record, real_ceiling, write_report
from tools.figures.measurements import record_argument, write_measurement


def run(out_dir: Path, seeds: int, tiny: bool, untrained_only: bool = False, record: Path | None = None) -> dict:
    """Every row of ROWS (with ``untrained_only``, those that need no encoders of make train's seeds)
    on the held-out songs; writes eval.md and the figures into ``out_dir``, and with ``record`` what
    `make figures` keeps of the run (``report.eval_record``) as JSON there."""
    start = time.perf_counter()
    h = Harness(tiny, seeds)
    ref = reference_features(h)
    results, dances_by_row, records = {}, {}, {}
    for row in ROWS:
        if untrained_only and row.training_seeds:
            continue
        per_seed = []
        for seed in h.seeds if row.seeded else [0]:
            dances = h.run_row(row, seed)
            per_seed.append([dance_record(h, d) for d in dances])
            dances_by_row.setdefault(row.name, dances)
        records[row.name] = per_seed
        results[row.name] = [aggregate(r, ref) for r in per_seed]
        print(f"{row.name}: {results[row.name][0]}", file=sys.stderr)
    # One bootstrap for every row, over the songs and the seeds within them, with the same draws for
    # all rows, so that every difference between two rows is paired.
    draws = bootstrap_draws(records, ref, 20 if tiny else RESAMPLES)
    estimates = {name: {c: finite_mean([r[c] for r in rows]) for c in COLUMNS} for name, rows in results.items()}
    intervals = {name: row_intervals(estimates[name], draws[name]) for name in results}
    unseen = songs_without_dances(h, tiny)
    elapsed = time.perf_counter() - start
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = write_figures(h, dances_by_row, results, out_dir)
    baselines = style_baselines(h)
    # Judged once, for the report and the record alike.
    claims, ceiling = claim_results(results, estimates, draws), real_ceiling(h)
    write_report(h, results, intervals, figures, out_dir, elapsed, tiny, unseen, claims, baselines, ceiling)
    if record is not None:
        write_measurement(record, eval_record(h, results, intervals, estimates, draws, baselines, claims, ceiling))
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "reports")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tiny", action="store_true", help="4 training dances, 2 short songs, 1 seed")
    parser.add_argument(
        "--untrained-only",
        action="store_true",
        help="only the rows that use the shipped encoders (no make train needed; the encoder ablation is left out)",
    )
    parser.add_argument(
        "--record", type=record_argument, help="also write the run's figures as JSON there (make figures)"
    )
    args = parser.parse_args(argv)
    run(args.out, args.seeds, args.tiny, args.untrained_only, args.record)
    print(f"wrote {args.out / 'eval.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
