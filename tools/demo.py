# SPDX-License-Identifier: GPL-3.0-or-later
"""`make demo`: the main job on the embedded defaults.

Builds the default motion database from the CMU motion capture in ../shared/data, prints its
summary and checks it against the one that ships in models/ (without ../shared, prints the shipped
one's summary); then generates a dance for the committed xmoto clip with the shipped encoders and
database, written to build/demo/dance.bvh with the path summary beside it.
"""

import sys
import time

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.__main__ import _print_summary
from pcdance_addon.database import load_database, save_database
from tools import build_default_db
from tools.shared_data import REPO, shared_dir


def demo_dance() -> None:
    from pcdance_addon.__main__ import main as cli

    song = REPO / "tests" / "fixtures" / "xmoto_madeirastew_trim.ogg"
    out = REPO / "build" / "demo" / "dance.bvh"
    print(f"\nGenerating a dance for {song.name} (12 s of X-Moto's MadeiraStew, GPL-2+):")
    if cli(["generate", "--audio", str(song), "--out", str(out)]) != 0:
        raise SystemExit(1)


def main() -> int:
    shipped = load_database(DEFAULT_DATABASE)
    if shared_dir() is None:
        print("../shared/data is not beside the repository: showing the database that ships in models/")
        _print_summary(shipped.summary(), DEFAULT_DATABASE)
        demo_dance()
        return 0
    start = time.perf_counter()
    db, errors = build_default_db.build(progress=lambda msg: print(msg, file=sys.stderr))
    out = save_database(db, REPO / "build" / "default_motion_db.npz")
    print(f"Built in {time.perf_counter() - start:.1f} s from the CMU sets in {shared_dir() / 'data'}")
    _print_summary(db.summary(), out)
    worst = max(errors, key=errors.get)
    print(f"  largest round-trip error: {1000 * errors[worst]:.2g} mm ({worst})")
    same = db.n_units == shipped.n_units and db.sources == shipped.sources
    verdict = "same units and sources" if same else "DIFFERS: run make models"
    print(f"  shipped database {DEFAULT_DATABASE.name}: {verdict}")
    demo_dance()
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
