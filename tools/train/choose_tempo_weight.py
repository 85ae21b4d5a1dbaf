# SPDX-License-Identifier: GPL-3.0-or-later
"""Choose beat sync's tempo weight on the validation split, never the test split.

    python -m tools.train.choose_tempo_weight [--weights 0 3 10 30 100] [--seeds 3] [--resamples 200]

Dance with Melody's training dances are split once more (``eval_data.validation_split``): the
database is made of 25 of them, and the other 6 are the songs. Every weight is run with beat sync
on, beside beat sync off (the paper's plain units), with synthesis seeds 0 .. seeds-1 (seed 0 is the
best dance, the others variations near it): each figure is the mean over the seeds, and bootstrap
over the songs of the seed-averaged dances gives it a 90 % interval. One seed was the default until
2026-12-15; with three the rule picked another weight (README, On the beat).

The rule, fixed before any run: a weight is admissible when its FID_k, FID_g and foot skating are
no worse than the upper end of beat sync off's interval, and its style accuracy no lower than beat
sync off's minus 0.02. The admissible weight with the highest BAS is chosen; the table and the
choice are printed for the README.
"""

import argparse
import sys

import numpy as np

from pcdance_addon.synthesis.settings import CostWeights
from tools.data.shared_data import needs_data
from tools.eval.harness import RESAMPLES, Harness, Row, reference_features, row_metrics, song_intervals

METRICS = ("FID_k", "FID_g", "BAS", "Style acc", "Skating (cm/s)")


def figures(h: Harness, per_seed, reference, resamples: int) -> dict:
    """metric -> (its value over all songs averaged over the seeds, and its 5th and 95th percentile
    over the songs' bootstrap). ``per_seed``: one list of dances per seed, the same songs in order."""
    whole = [row_metrics(h, dances, reference) for dances in per_seed]
    spread = song_intervals(h, per_seed, reference, resamples)
    return {m: (float(np.mean([w[m] for w in whole])), *spread[m]) for m in METRICS}


def cells(result: dict) -> str:
    """A row of ``figures`` as printed: each value with its interval."""
    return "".join(f"{v:9.3g} [{lo:5.3g}, {hi:5.3g}]" for v, lo, hi in result.values())


def admissible(row: dict, baseline: dict) -> bool:
    """The rule of the module docstring."""
    for metric in ("FID_k", "FID_g", "Skating (cm/s)"):
        if row[metric][0] > baseline[metric][2]:
            return False
    return row["Style acc"][0] >= baseline["Style acc"][0] - 0.02


def choose(results: dict) -> str | None:
    """The admissible row (beside "beat sync off", the baseline) with the highest BAS, or None."""
    baseline = results["beat sync off"]
    chosen = [n for n in results if n != "beat sync off" and admissible(results[n], baseline)]
    return max(chosen, key=lambda n: results[n]["BAS"][0]) if chosen else None


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=float, nargs="+", default=[0.0, 3.0, 10.0, 30.0, 100.0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--resamples", type=int, default=RESAMPLES)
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
    rows = {"beat sync off": Row("beat sync off", "pcdance", settings={"beat_sync": False})}
    for w in args.weights:
        rows[f"tempo {w:g}"] = Row(f"tempo {w:g}", "pcdance", settings={"cost": CostWeights(tempo=w)})
    results = {}
    print("row            " + "".join(f"{m:>24s}" for m in METRICS) + "  admissible")
    for name, row in rows.items():
        results[name] = figures(h, [h.run_row(row, k) for k in range(args.seeds)], reference, args.resamples)
        ok = (
            "-" if name == "beat sync off" else ("yes" if admissible(results[name], results["beat sync off"]) else "no")
        )
        print(f"{name:15s}{cells(results[name])}  {ok}")
        sys.stdout.flush()
    best = choose(results)
    print(f"chosen: {best} (highest BAS of the admissible weights)" if best else "chosen: none admissible")
    return 0


if __name__ == "__main__":
    sys.exit(main())
