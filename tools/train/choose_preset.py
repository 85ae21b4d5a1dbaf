# SPDX-License-Identifier: GPL-3.0-or-later
"""Is there a weight set that dances better than the paper's? Asked on the validation split only.

    python -m tools.train.choose_preset [--resamples 200]

The same validation split as ``tools.train.choose_tempo_weight`` (25 training dances of Dance with Melody
as the database, 6 others as songs). Each candidate changes a few of the paper's weights; all run
with the shipped settings otherwise (beat sync on).

The rule, fixed before any run: a candidate beats the paper's weights when its FID_k and FID_g are
both lower than the paper's, its BAS and style accuracy no lower than the paper's minus 0.02, and
its skating no higher than the upper end of the paper's interval. Of those, the lowest FID_k wins and
would ship as a named preset; with none, none ships.
"""

import argparse
import sys

from pcdance_addon.synthesis.settings import CostWeights, SearchWeights
from tools.data.shared_data import needs_data
from tools.eval.harness import RESAMPLES, Harness, Row, reference_features
from tools.train.choose_tempo_weight import METRICS, cells, figures

CANDIDATES = {
    "the paper's": {},
    "smooth cuts (lambda4 10)": {"search": SearchWeights(lambda4=10.0)},
    "less stretch (lambda8 2)": {"cost": CostWeights(lambda8=2.0)},
    "both": {"search": SearchWeights(lambda4=10.0), "cost": CostWeights(lambda8=2.0)},
}


def beats_the_paper(row: dict, paper: dict) -> bool:
    """The rule of the module docstring."""
    lower_fid = row["FID_k"][0] < paper["FID_k"][0] and row["FID_g"][0] < paper["FID_g"][0]
    kept = all(row[m][0] >= paper[m][0] - 0.02 for m in ("BAS", "Style acc"))
    return lower_fid and kept and row["Skating (cm/s)"][0] <= paper["Skating (cm/s)"][2]


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resamples", type=int, default=RESAMPLES)
    args = parser.parse_args(argv)
    if args.resamples < 1:
        parser.error("--resamples must be at least 1")
    h = Harness(tiny=False, seeds=1, validation=True)
    reference = reference_features(h)
    print(f"validation songs: {', '.join(s.name for s in h.songs)}; database of {h.db.n_units} units")
    print("candidate                 " + "".join(f"{m:>24s}" for m in METRICS) + "  beats the paper's")
    results = {}
    for name, settings in CANDIDATES.items():
        results[name] = figures(h, [h.run_row(Row(name, "pcdance", settings=settings), 0)], reference, args.resamples)
        verdict = (
            "-"
            if name == "the paper's"
            else ("yes" if beats_the_paper(results[name], results["the paper's"]) else "no")
        )
        print(f"{name:26s}{cells(results[name])}  {verdict}")
        sys.stdout.flush()
    better = [n for n in results if n != "the paper's" and beats_the_paper(results[n], results["the paper's"])]
    print(
        f"chosen: {min(better, key=lambda n: results[n]['FID_k'][0])}" if better else "chosen: none; the paper's stay"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
