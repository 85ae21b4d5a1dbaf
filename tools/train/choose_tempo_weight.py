# SPDX-License-Identifier: GPL-3.0-or-later
"""Choose beat sync's tempo weight on the validation split, never the test split.

    python -m tools.train.choose_tempo_weight [--weights 0 3 10 30 100] [--seeds 3] [--resamples 200]
                                              [--record JSON]

Dance with Melody's training dances are split once more (``eval_data.validation_split``): the
database is made of 25 of them, and the other 6 are the songs. Every weight is run with beat sync
on, beside beat sync off (the paper's plain units), with synthesis seeds 0 .. seeds-1 (seed 0 is the
best dance, the others variations near it). Each figure is the mean over the seeds, with the 90 %
interval of `make eval`'s bootstrap (``harness.bootstrap_draws``: songs with replacement, then seeds
within each song, the same draws for every row), so that a weight is compared with beat sync off
draw by draw: on the paired difference.

The rule (2026-12-22; it replaces the rule of 2026-12-15, which compared each weight's point figure
with the upper end of beat sync off's own interval and so admitted a weight up to that interval's
width worse): a weight is admissible when it is no worse than beat sync off on FID_k, FID_g, foot
skating and style accuracy, each judged as `make eval` judges "no worse" (``report.claim_verdict``:
the paired difference's worse end within ``NO_WORSE_MARGIN`` of beat sync off's figure). The
admissible weight with the highest BAS by the beat rule (the medoid of three independent trackers)
is chosen; the table and the choice are printed for the README, and with ``--record`` kept for
`make figures`.
"""

import argparse
import sys

import numpy as np

from pcdance_addon.synthesis.settings import CostWeights
from tools.data.shared_data import needs_data
from tools.eval.harness import (
    RESAMPLES,
    Harness,
    Row,
    aggregate,
    bootstrap_draws,
    dance_record,
    difference_interval,
    finite_mean,
    interval,
    reference_features,
    row_metrics,
    song_intervals,
)
from tools.eval.report import NO_WORSE, claim_verdict
from tools.figures.measurements import record_argument, write_measurement

METRICS = ("FID_k", "FID_g", "BAS", "Style acc", "Skating (cm/s)")
BASELINE = "beat sync off"
# What a weight must not be worse at than beat sync off, and whether lower is better there.
KEPT = {"FID_k": True, "FID_g": True, "Skating (cm/s)": True, "Style acc": False}
CHOSEN_BY = "BAS rule"  # the beat rule's BAS, against trackers independent of the add-on's
TABLE = ("FID_k", "FID_g", "BAS rule", "BAS", "Style acc", "Skating (cm/s)")


def figures(h: Harness, per_seed, reference, resamples: int) -> dict:
    """metric -> (its value over all songs averaged over the seeds, and its 5th and 95th percentile
    over the songs' bootstrap). ``per_seed``: one list of dances per seed, the same songs in order.
    (For tools that judge one row at a time; this tool's rule is paired: ``compare``.)"""
    whole = [row_metrics(h, dances, reference) for dances in per_seed]
    spread = song_intervals(h, per_seed, reference, resamples)
    return {m: (float(np.mean([w[m] for w in whole])), *spread[m]) for m in METRICS}


def cells(result: dict) -> str:
    """A row of ``figures`` (or ``compare``'s figures) as printed: each value with its interval."""
    return "".join(f"{v:9.3g} [{lo:5.3g}, {hi:5.3g}]" for v, lo, hi in result.values())


def compare(records: dict, reference, resamples: int, baseline: str = BASELINE) -> dict:
    """Every row's figures and intervals, and every other row against ``baseline`` on the paired
    difference (``judge``). ``records``: {row: [per seed: [per song: dance_record]]}, the same songs in
    order in every row."""
    draws = bootstrap_draws(records, reference, resamples)
    estimates = {
        name: {m: finite_mean([f[m] for f in (aggregate(r, reference) for r in per_seed)]) for m in TABLE}
        for name, per_seed in records.items()
    }
    return judge(estimates, draws, baseline)


def judge(estimates: dict, draws: dict, baseline: str = BASELINE) -> dict:
    """The rule of the module docstring. ``estimates``: {row: {metric: figure}}; ``draws``: {row: [per
    bootstrap draw: {metric: figure}]}, the same draws for every row (paired).

    Returns {row: {"figures": {metric: [value, low, high]}, "against": {metric: {"difference",
    "interval", "verdict"}} and "admissible" (not for the baseline)}}."""
    out = {}
    for name, estimate in estimates.items():
        out[name] = {"figures": {m: [estimate[m], *interval(estimate[m], [d[m] for d in draws[name]])] for m in TABLE}}
    base = estimates[baseline]
    for name, row in out.items():
        if name == baseline:
            continue
        row["against"] = {}
        for metric, lower in KEPT.items():
            difference, span = difference_interval(
                estimates[name][metric], base[metric], draws[name], draws[baseline], metric
            )
            verdict = claim_verdict(difference, span, lower, NO_WORSE, base[metric])
            row["against"][metric] = {"difference": difference, "interval": list(span), "verdict": verdict}
        row["admissible"] = all(v["verdict"].startswith("holds") for v in row["against"].values())
    return out


def admissible(row: dict) -> bool:
    """The rule of the module docstring, on a row of ``compare``."""
    return bool(row.get("admissible"))


def choose(compared: dict) -> str | None:
    """The admissible row of ``compare`` with the highest BAS by the beat rule, or None."""
    chosen = [n for n, row in compared.items() if admissible(row)]
    return max(chosen, key=lambda n: compared[n]["figures"][CHOSEN_BY][0]) if chosen else None


def why_not(row: dict) -> str:
    """The metrics a row is not shown no worse at, for the table."""
    return ", ".join(m for m, v in row["against"].items() if not v["verdict"].startswith("holds"))


def dance_records(h: Harness, row: Row, seeds: int) -> list[list[dict]]:
    """``row`` danced on every song with seeds 0 .. seeds-1: per seed, per song, its dance_record
    (what ``compare`` takes for a row)."""
    return [[dance_record(h, d) for d in h.run_row(row, k)] for k in range(seeds)]


def print_compared(compared: dict, width: int) -> None:
    """The table of ``compare``'s rows, each name in ``width`` characters: figures with their
    intervals, and whether the row is admissible (and where not)."""
    print(f"{'row':{width}s}" + "".join(f"{m:>24s}" for m in TABLE) + "  admissible")
    for name, row in compared.items():
        ok = "-" if name == BASELINE else "yes" if admissible(row) else f"no ({why_not(row)})"
        print(f"{name:{width}s}{cells(row['figures'])}  {ok}", flush=True)


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=float, nargs="+", default=[0.0, 3.0, 10.0, 30.0, 100.0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--resamples", type=int, default=RESAMPLES)
    parser.add_argument("--record", type=record_argument, help="also write the table as JSON there (make figures)")
    args = parser.parse_args(argv)
    bad = [w for w in args.weights if not (np.isfinite(w) and w >= 0)]
    if bad or args.resamples < 1 or args.seeds < 1:
        parser.error(f"--weights must be finite and zero or positive (got {bad}), --seeds and --resamples at least 1")
    h = Harness(tiny=False, seeds=args.seeds, validation=True)
    reference = reference_features(h)
    print(
        f"validation songs: {', '.join(s.name for s in h.songs)}; database of {h.db.n_units} units; "
        f"seeds 0-{args.seeds - 1}"
    )
    rows = {BASELINE: Row(BASELINE, "pcdance", settings={"beat_sync": False})}
    for w in args.weights:
        rows[f"tempo {w:g}"] = Row(f"tempo {w:g}", "pcdance", settings={"cost": CostWeights(tempo=w)})
    records = {}
    for name, row in rows.items():
        records[name] = dance_records(h, row, args.seeds)
        print(f"  {name}: danced", flush=True)
    compared = compare(records, reference, args.resamples)
    print_compared(compared, 15)
    best = choose(compared)
    print(f"chosen: {best} (highest {CHOSEN_BY} of the admissible weights)" if best else "chosen: none admissible")
    if args.record:
        songs = [s.name for s in h.songs]
        write_measurement(args.record, {"songs": songs, "seeds": args.seeds, "rows": compared, "chosen": best})
    return 0


if __name__ == "__main__":
    sys.exit(main())
