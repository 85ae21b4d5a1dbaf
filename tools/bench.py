# SPDX-License-Identifier: GPL-3.0-or-later
"""`make bench`: speed figures measured on this machine, in one run.

Motion database stage: reading and mapping the CMU clips, cutting units, saving and loading the
database, as seconds and as a ratio to the motion's own duration.
"""

import tempfile
import time
from pathlib import Path

from pcdance_addon.database import build_database, load_database, save_database
from tools.build_default_db import load_default_motions
from tools.shared_data import shared_dir


def bench_database() -> None:
    t0 = time.perf_counter()
    motions, _ = load_default_motions(progress=lambda msg: None)
    t1 = time.perf_counter()
    db = build_database(motions)
    t2 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = save_database(db, Path(tmp) / "db.npz")
        t3 = time.perf_counter()
        load_database(path)
        t4 = time.perf_counter()
    seconds_of_motion = sum(m.duration for m in motions)
    print(f"database: {len(motions)} clips, {seconds_of_motion / 60:.1f} min of motion, {db.n_units} units")
    print(f"  read + map onto the canonical skeleton: {t1 - t0:6.2f} s")
    print(f"  resample + cut + features:              {t2 - t1:6.2f} s")
    print(f"  save: {t3 - t2:.2f} s   load: {t4 - t3:.2f} s")
    print(f"  build speed: {seconds_of_motion / (t2 - t0):.0f} x real time")


def main():
    if shared_dir() is None:
        print("../shared/data is not beside the repository: no database benchmark")
        return
    bench_database()


if __name__ == "__main__":
    main()
