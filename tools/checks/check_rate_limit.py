# SPDX-License-Identifier: GPL-3.0-or-later
"""Does the warp's rate limit of sqrt(2) dance better than the earlier 1.25? Asked on validation songs only.

    python -m tools.checks.check_rate_limit [--seeds 3] [--resamples 200] [--record JSON]

sqrt(2) is derived, not tuned (``pcdance_addon.synthesis.beat_sync``: the narrowest limit at which a
unit of any pulse reaches a song of any tempo). This tool is its evidence, in two parts, neither of
which touches the test split or the songs of ``tools.checks.check_musicality``:

1. The validation split of ``tools.train.choose_tempo_weight`` (25 training dances of Dance with Melody as
   the database, 6 others as songs): FID_k, FID_g, BAS, style accuracy and skating over the seeds,
   with `make eval`'s 90 % bootstrap intervals over songs and seeds, and that tool's admissibility
   rule against beat sync off (no worse on the paired difference).
2. The shipped database on every Dance with Melody song outside the test split that has its audio
   (a minute of each, from 20 s in), danced with each limit over the seeds and measured as
   ``tools.checks.check_musicality`` measures (librosa's beats): per song the mean over the seeds of the
   difference, then a 90 % bootstrap interval over the songs of its mean. Also how hard each dance's
   clock works: the largest ratio of its fastest to its slowest rate within any 2 s (a bar at 120
   bpm), which the bounds cap at limit squared.
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from pcdance_addon.synthesis.settings import RATE_LIMIT
from tools.data.shared_data import SPLIT_FILE, needs_data
from tools.figures.measurements import record_argument, write_measurement

LIMITS = {"1.25 (before)": 1.25, "sqrt(2) (shipped)": RATE_LIMIT}
EXCERPT = (20.0, 60.0)  # s: where each song's minute starts, and how long it is
PAIRED = ("bas", "bas_shifted", "bas_own", "skating_cm_s", "jerk_at_cuts")


def validation_split(seeds: int, resamples: int) -> dict:
    """Part 1 of the module docstring, printed; returns its rows as ``choose_tempo_weight.compare`` does."""
    from tools.eval.harness import Harness, Row, reference_features
    from tools.train.choose_tempo_weight import BASELINE, compare, dance_records, print_compared

    h = Harness(tiny=False, seeds=seeds, validation=True)
    reference = reference_features(h)
    print(f"1. validation split: songs {', '.join(s.name for s in h.songs)}; database of {h.db.n_units} units")
    rows = {BASELINE: {"beat_sync": False}, **{f"limit {k}": {"rate_limit": v} for k, v in LIMITS.items()}}
    records = {
        name: dance_records(h, Row(name, "pcdance", settings=settings), seeds) for name, settings in rows.items()
    }
    compared = compare(records, reference, resamples)
    print_compared(compared, 24)
    return {"songs": [s.name for s in h.songs], "seeds": seeds, "rows": compared}


def excerpts(folder: Path) -> list[Path]:
    """A minute of every Dance with Melody song outside the test split, as WAV files in ``folder``."""
    import librosa
    import soundfile as sf

    from tools.data.shared_data import data_set

    split = json.loads(SPLIT_FILE.read_text())
    root = data_set("dance-with-melody")
    out = []
    for name in sorted(split["train"] + split["validation"]):
        mp3 = root / name / "audio.mp3"
        if mp3.exists():
            audio, rate = librosa.load(mp3, sr=44100, mono=True, offset=EXCERPT[0], duration=EXCERPT[1])
            sf.write(folder / f"{name}.wav", audio, rate)
            out.append(folder / f"{name}.wav")
    return out


def paired_interval(differences: np.ndarray, resamples: int) -> tuple[float, float]:
    """5th and 95th percentiles of the mean of ``differences`` (one per song) over song resamples."""
    rng = np.random.default_rng(0)
    means = [differences[rng.integers(0, len(differences), len(differences))].mean() for _ in range(resamples)]
    return tuple(float(v) for v in np.percentile(means, [5, 95]))


def shipped_database(seeds: int, resamples: int) -> dict:
    """Part 2 of the module docstring, printed; returns per limit the passes, the means and the clock's
    swing, and per figure the paired difference with its interval."""
    from pcdance_addon.synthesis.generate import generate
    from pcdance_addon.synthesis.settings import SynthesisSettings
    from tools.checks import check_musicality

    with tempfile.TemporaryDirectory() as tmp:
        songs = excerpts(Path(tmp))
        print(f"2. shipped database, {len(songs)} Dance with Melody songs outside the test split, seeds 0-{seeds - 1}")
        rows = {}
        for name, limit in LIMITS.items():
            for song in songs:
                for seed in range(seeds):
                    dance, _ = generate(song, None, settings=SynthesisSettings(seed=seed, rate_limit=limit))
                    row = check_musicality.measure_dance(song, dance)
                    row["swing"] = dance.result.beat_sync.get("swing", 1.0)
                    rows[name, song.stem, seed] = row
    before, after = LIMITS
    names = sorted({song for _, song, _ in rows})
    out = {"songs": len(names), "seeds": seeds, "limits": {}, "differences": {}}
    for name in LIMITS:
        mine = [r for (n, _, _), r in rows.items() if n == name]
        passed = sum(check_musicality.on_the_beat(r) for r in mine)
        means = {m: float(np.mean([r[m] for r in mine])) for m in PAIRED}
        swing = np.array([r["swing"] for r in mine])
        out["limits"][name] = {
            "passed": passed,
            "dances": len(mine),
            "means": means,
            "swing": {"median": np.median(swing), "p95": np.percentile(swing, 95), "most": swing.max()},
        }
        print(
            f"limit {name}: pass {passed}/{len(mine)}; "
            + ", ".join(f"{m} {v:.3f}" for m, v in means.items())
            + f"; fastest over slowest rate within 2 s: median {np.median(swing):.2f}, 95th percentile "
            f"{np.percentile(swing, 95):.2f}, most {swing.max():.2f}"
        )
    for m in PAIRED:
        d = np.array([np.mean([rows[after, s, k][m] - rows[before, s, k][m] for k in range(seeds)]) for s in names])
        lo, hi = paired_interval(d, resamples)
        out["differences"][m] = {"difference": float(d.mean()), "interval": [lo, hi]}
        print(f"  {m}: {after} - {before} = {d.mean():+.3f} [{lo:+.3f}, {hi:+.3f}]")
    return out


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--resamples", type=int, default=200)
    parser.add_argument("--record", type=record_argument, help="also write both parts as JSON there (make figures)")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.resamples < 1:
        parser.error("--seeds and --resamples must be at least 1")
    validation = validation_split(args.seeds, args.resamples)
    shipped = shipped_database(args.seeds, args.resamples)
    if args.record:
        write_measurement(args.record, {"validation": validation, "shipped": shipped, "limits": list(LIMITS)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
