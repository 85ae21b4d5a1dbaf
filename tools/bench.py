# SPDX-License-Identifier: GPL-3.0-or-later
"""`make bench`: speed and memory figures measured on this machine, in one run.

- music analysis of a 60-s and a 5-min song (real xmoto music, looped), split into decode,
  features and beat tracking; each song in a fresh process ("cold": imports, numba's cached
  compilation, madmom's networks loading) and then again in the same process ("warm"), with
  the process's peak memory; ``--hour`` adds a one-hour song.
- the motion database build from the CMU clips.
"""

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tools.shared_data import REPO, shared_dir


def write_song(source: Path, seconds: float, out: Path) -> Path:
    """Loop ``source`` to ``seconds`` and write it as Ogg Vorbis in blocks (libsndfile 1.2.2 crashed
    writing a ~200-s Vorbis file in one call)."""
    import numpy as np
    import soundfile as sf

    music, rate = sf.read(source, dtype="float32", always_2d=True)
    total = int(seconds * rate)
    with sf.SoundFile(out, "w", rate, music.shape[1], format="OGG", subtype="VORBIS") as handle:
        done = 0
        while done < total:
            n = min(len(music), total - done, 10 * rate)
            start = done % len(music)
            n = min(n, len(music) - start)
            handle.write(np.ascontiguousarray(music[start : start + n]))
            done += n
    return out


def analyse_once(path: str) -> None:
    """Child process: analyse twice, print timings and peak memory as JSON."""
    from pcdance_addon.music import analyze

    t0 = time.perf_counter()
    cold = analyze(path)
    t1 = time.perf_counter()
    warm = analyze(path)
    t2 = time.perf_counter()
    print(
        json.dumps(
            {
                "duration": cold.duration,
                "cold": {**cold.timings, "total": t1 - t0},
                "warm": {**warm.timings, "total": t2 - t1},
                "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                "tracker": cold.tracker.split(" ")[0],
            }
        )
    )


def bench_analysis(hour: bool) -> None:
    from tools.check_music import music_dir

    source = music_dir() / "batcave.ogg"
    lengths = [60.0, 300.0] + ([3600.0] if hour else [])
    print("music analysis (s)      decode  features  beats   total | peak MB | s per audio minute")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seconds in lengths:
            song = write_song(source, seconds, Path(tmp) / f"song_{int(seconds)}.ogg")
            out = subprocess.run(
                [sys.executable, "-m", "tools.bench", "--analyse-one", str(song)],
                cwd=REPO,
                capture_output=True,
                text=True,
                check=True,
            )
            r = json.loads(out.stdout.strip().splitlines()[-1])
            rows.append(r)
            for kind in ("cold", "warm"):
                t = r[kind]
                print(
                    f"  {seconds:6.0f}-s song, {kind}: {t['decode']:6.2f}  {t['features']:8.2f}  {t['beats']:5.2f}  "
                    f"{t['total']:6.2f} | {r['peak_mb']:7.0f} | {60 * t['total'] / r['duration']:.2f}"
                )
    short, long = rows[0]["warm"]["total"], rows[1]["warm"]["total"]
    print(f"  warm 5-min / 60-s time ratio: {long / short:.2f} (linear would be {rows[1]['duration'] / 60:.2f})")
    print(f"  target: a 60-s song under 3 s warm: {'met' if short < 3.0 else 'NOT met'} ({short:.2f} s)")


def bench_database() -> None:
    from pcdance_addon.database import build_database, load_database, save_database
    from tools.build_default_db import load_default_motions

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


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hour", action="store_true", help="also analyse a one-hour song")
    parser.add_argument("--analyse-one", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.analyse_one:
        analyse_once(args.analyse_one)
        return
    if shared_dir() is None:
        print("../shared/data is not beside the repository: nothing to benchmark on")
        return
    bench_analysis(args.hour)
    bench_database()


if __name__ == "__main__":
    main()
