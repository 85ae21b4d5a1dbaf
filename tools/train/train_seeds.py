# SPDX-License-Identifier: GPL-3.0-or-later
"""Train every encoder variant with several seeds (issue: encoders that hold), and ship one.

    python -m tools.train.train_seeds [--seeds 0 1 2] [--variants full no_triplet no_rhythm untrained]
        [--jobs 2] [--ship] [--missing-only]

First the epoch count: the full model (seed 0) trains 60 epochs on each of the 3 cross-validation
folds of tools/data/split.json with the fold held out (build/train/folds/fold<k>/); the count is the
epoch of the lowest mean validation loss over the folds (build/train/epochs.json). Then the final
fits: every variant with every seed, on all dances outside the test split, for that many epochs
(the untrained floor for none), into build/train/<variant>/seed<k>/ (both ONNX files and
report.json). Each run is ``python -m tools.train.train_encoders`` on one thread, so a run's result does
not depend on how many run beside it. ``--ship`` copies the full model of the first seed into
models/ and writes its rhythm centroids and parity reference into tools/train/encoder_artifacts/: the
shipped model is fixed in advance as seed 0's, not picked among the seeds by a test figure.
"""

import argparse
import json
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from tools.data.paired_dataset import FOLDS
from tools.data.shared_data import ENCODER_ARTIFACTS, REPO
from tools.train.training_batches import EPOCHS

TRAIN_DIR = REPO / "build" / "train"
VARIANTS = {
    "full": [],
    "no_triplet": ["--no-triplet"],
    "no_rhythm": ["--no-rhythm"],
    "untrained": ["--epochs", "0"],  # the floor: the networks as initialised
}
SEEDS = (0, 1, 2)


def run_dir(variant: str, seed: int) -> Path:
    """Where one run's encoders and report are."""
    return TRAIN_DIR / variant / f"seed{seed}"


def fold_dir(fold: int) -> Path:
    return TRAIN_DIR / "folds" / f"fold{fold}"


def command(variant: str, seed: int, epochs: int, artifacts: bool = False, fold: int | None = None) -> list[str]:
    out = run_dir(variant, seed) if fold is None else fold_dir(fold)
    cmd = [sys.executable, "-m", "tools.train.train_encoders", "--seed", str(seed), "--threads", "1"]
    cmd += ["--epochs", str(epochs), "--report", str(out / "report.json")]
    if variant == "untrained":
        cmd[cmd.index("--epochs") + 1] = "0"
    else:
        cmd += VARIANTS[variant]
    if fold is not None:
        return cmd + ["--fold", str(fold)]
    return cmd + ["--out", str(out)] + (["--artifacts", str(ENCODER_ARTIFACTS)] if artifacts else [])


def chosen_epochs(reports: list[dict]) -> dict:
    """The epoch count of the lowest mean validation loss over the folds' curves."""
    curves = np.array([r["validation_loss"] for r in reports])
    mean = curves.mean(axis=0)
    return {"epochs": int(np.argmin(mean)) + 1, "mean_validation_loss": mean.round(4).tolist(),
            "per_fold": curves.tolist()}  # fmt: skip


def run_all(jobs: int, runs: list[tuple[list[str], Path]]) -> bool:
    """Run the commands ``jobs`` at a time, each logging into its folder; True when all succeed."""

    def one(run):
        cmd, out = run
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "train.log", "w") as log:
            code = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        log_path = out / "train.log"
        print(
            f"{out.relative_to(TRAIN_DIR)}: " + ("done" if code == 0 else f"failed ({code}), see {log_path}"),
            flush=True,
        )
        return code

    with ThreadPoolExecutor(jobs) as pool:
        return not any(pool.map(one, runs))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--ship", action="store_true", help="copy the first seed's full model into models/")
    parser.add_argument("--missing-only", action="store_true", help="skip runs whose report exists")
    args = parser.parse_args(argv)
    shipped = ("full", args.seeds[0]) if args.ship else None
    folds = [f for f in range(FOLDS) if not (args.missing_only and (fold_dir(f) / "report.json").exists())]
    if not run_all(args.jobs, [(command("full", 0, EPOCHS, fold=f), fold_dir(f)) for f in folds]):
        return 1
    choice = chosen_epochs([json.loads((fold_dir(f) / "report.json").read_text()) for f in range(FOLDS)])
    (TRAIN_DIR / "epochs.json").write_text(json.dumps(choice, indent=1) + "\n")
    print(f"epochs: {choice['epochs']} (lowest mean validation loss over {FOLDS} folds)", flush=True)
    runs = [(v, s) for s in args.seeds for v in args.variants]
    if args.missing_only:
        runs = [r for r in runs if not (run_dir(*r) / "report.json").exists()]
    final = [(command(v, s, choice["epochs"], artifacts=(v, s) == shipped), run_dir(v, s)) for v, s in runs]
    if not run_all(args.jobs, final):
        return 1
    if shipped:
        for name in ("music_encoder.onnx", "dance_encoder.onnx"):
            shutil.copyfile(run_dir(*shipped) / name, REPO / "models" / name)
        print(f"shipped {run_dir(*shipped)} into models/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
