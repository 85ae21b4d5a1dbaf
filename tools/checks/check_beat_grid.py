# SPDX-License-Identifier: GPL-3.0-or-later
"""Does the Beat Grid put right a song the beat tracker hears wrongly? The beat rule with and without it.

    python -m tools.checks.check_beat_grid [--seeds N] [--record JSON]

The two `get-music.sh` songs whose default dances fail the beat rule in every seed (README, Variety):
foxrun, where BeatNet's beats fall half-way between essentia's and madmom's, and speeditup, where
BeatNet hears 200 bpm against madmom's 100. Each is danced with seeds 0 .. N-1 (default 5) on the
tracker's beats and on the grids a user would try after seeing the beat markers (Half a Beat Later
for foxrun; both Half Times for speeditup, since only one of them has the other trackers' phase),
the rest of the settings the shipped ones, and measured as ``check_variety`` measures it: BAS
against the medoid of librosa's, essentia's and madmom's beats beside its half-beat-shifted score,
foot skating and jerk at cuts. The grids are the user's remedy, named per song by ear; nothing
here chooses a default.
"""

import argparse
import sys

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.formats.database import load_database
from pcdance_addon.music.beat_grid import AS_TRACKED
from pcdance_addon.synthesis.settings import SynthesisSettings
from tools.checks.check_music import xmoto_tracks
from tools.checks.check_variety import measure, passes
from tools.data.shared_data import needs_data
from tools.figures.measurements import record_argument, write_measurement

# Each song with the grids tried on it, the tracker's own first.
CASES = {
    "foxrun": (AS_TRACKED, "half-beat-later"),
    "speeditup": (AS_TRACKED, "half", "half-other"),
}


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 per song and grid (default 5)")
    parser.add_argument("--record", type=record_argument, help="also write every dance's figures as JSON there")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds {args.seeds}: give a number of seeds, 1 or more")
    songs = {path.stem: path for path in xmoto_tracks()}
    missing = [name for name in CASES if name not in songs]
    if missing:
        print(f"error: {', '.join(missing)} not among the get-music.sh songs", file=sys.stderr)
        return 2
    db = load_database(DEFAULT_DATABASE)
    print("song        beat grid         seed  beats by    BAS   shifted  rule | skating  jerk@cuts")
    rows = []
    for name, grids in CASES.items():
        reference = None  # the song's medoid beats, the same for every grid: they are the judge's
        for grid in grids:
            for seed in range(args.seeds):
                row, reference = measure(songs[name], SynthesisSettings(seed=seed, beat_grid=grid), db, None, reference)
                row |= {"grid": grid, "pass": passes(row, "beat")}
                rows.append(row)
                print(
                    f"{name:11s} {grid:17s} {seed:4d}  {row['medoid']:9s} {row['bas_medoid']:6.3f} "
                    f"{row['bas_medoid_shifted']:8.3f}  {'pass' if row['pass'] else 'FAIL'} | "
                    f"{row['skating_cm_s']:7.2f} {row['jerk_at_cuts']:10.0f}"
                )
                sys.stdout.flush()
    for name, grids in CASES.items():
        for grid in grids:
            group = [r for r in rows if r["song"] == name and r["grid"] == grid]
            print(f"{name} on {grid}: the beat rule passes {sum(r['pass'] for r in group)} of {len(group)} dances")
    if args.record:
        write_measurement(args.record, {"seeds": args.seeds, "cases": CASES, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
