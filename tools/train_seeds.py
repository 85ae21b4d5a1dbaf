# SPDX-License-Identifier: GPL-3.0-or-later
"""Train every encoder variant with several seeds (issue: encoders that hold), and ship one.

    python -m tools.train_seeds [--seeds 0 1 2] [--variants full no_triplet no_rhythm untrained]
        [--jobs 2] [--ship] [--missing-only]

Each run is ``python -m tools.train_encoders`` on one thread (so a run's result does not depend
on how many run beside it), into build/train/<variant>/seed<k>/ (both ONNX files and report.json).
``--ship`` copies the full model of the first seed into models/ and writes its rhythm centroids
and parity reference into tools/encoder_artifacts/: the shipped model is fixed in advance as seed
0's, not picked among the seeds by a test figure.
"""

import argparse
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from tools.shared_data import ENCODER_ARTIFACTS, REPO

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


def command(variant: str, seed: int, artifacts: bool) -> list[str]:
    out = run_dir(variant, seed)
    cmd = [sys.executable, "-m", "tools.train_encoders", "--seed", str(seed), "--threads", "1"]
    cmd += [*VARIANTS[variant], "--out", str(out), "--report", str(out / "report.json")]
    return cmd + (["--artifacts", str(ENCODER_ARTIFACTS)] if artifacts else [])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--ship", action="store_true", help="copy the first seed's full model into models/")
    parser.add_argument("--missing-only", action="store_true", help="skip runs whose report exists")
    args = parser.parse_args(argv)
    shipped = ("full", args.seeds[0]) if args.ship else None
    runs = [(v, s) for s in args.seeds for v in args.variants]
    if args.missing_only:
        runs = [r for r in runs if not (run_dir(*r) / "report.json").exists()]

    def one(run):
        variant, seed = run
        out = run_dir(variant, seed)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "train.log", "w") as log:
            code = subprocess.call(command(variant, seed, run == shipped), stdout=log, stderr=subprocess.STDOUT)
        log_path = out / "train.log"
        print(f"{variant} seed {seed}: " + ("done" if code == 0 else f"failed ({code}), see {log_path}"), flush=True)
        return code

    with ThreadPoolExecutor(args.jobs) as pool:
        codes = list(pool.map(one, runs))
    if any(codes):
        return 1
    if shipped:
        for name in ("music_encoder.onnx", "dance_encoder.onnx"):
            shutil.copyfile(run_dir(*shipped) / name, REPO / "models" / name)
        print(f"shipped {run_dir(*shipped)} into models/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
