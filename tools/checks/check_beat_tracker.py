# SPDX-License-Identifier: GPL-3.0-or-later
"""`make check-beats`: how close the default tracker (BeatNet) comes to madmom's beats.

    python -m tools.checks.check_beat_tracker [--out reports/beat_tracker.md] [--record JSON]

On every real song here: the 7 GPL songs of ``../shared/data/get-music.sh`` and the Dance with
Melody songs (each once; split named, since BeatNet's delay was measured on the training split).
madmom's beats are the reference. The F-measure is mir_eval's (MIREX's 70-ms window, one-to-one
matching, the first 5 s trimmed as mir_eval does), an implementation independent of this code.
Beside it: both tempi and their ratio, which names octave errors (BeatNet at half or double
madmom's tempo), and the F-measure against madmom's beats at the tempo BeatNet chose (every other
madmom beat, both phases) so an octave error is told apart from a wrong phase. Then the click
tracks of ``tests/core/music/test_beats.py`` against their true beats. ``--record`` also writes the
figures as JSON (`make figures` renders the README's table from it).
"""

import argparse
import json
from pathlib import Path

import numpy as np

from pcdance_addon.files import write_text_atomic
from pcdance_addon.music.analysis import analyze
from tools.checks.check_music import music_dir
from tools.data.shared_data import REPO, SPLIT_FILE, data_set
from tools.figures.measurements import record_argument, write_measurement

GOOD_F = 0.85  # a song "reaches" this F-measure against madmom's beats


def is_octave_apart(ratio: float) -> bool:
    """BeatNet's tempo over madmom's is outside 0.8 to 1.25: one heard half or double the other."""
    return not 0.8 < ratio < 1.25


def summary(rows: list[dict], clicks: list[dict]) -> dict:
    """Per song group: songs, mean F, how many reach GOOD_F, how many an octave apart, and the songs
    short of GOOD_F (name, F, both tempi); the click tracks' F range."""
    groups = []
    for group in sorted({r["group"] for r in rows}):
        g = [r for r in rows if r["group"] == group]
        groups.append(
            {
                "group": group,
                "songs": len(g),
                "mean_f": float(np.mean([r["f"] for r in g])),
                "good": sum(r["f"] >= GOOD_F for r in g),
                "octave_apart": sum(is_octave_apart(r["ratio"]) for r in g),
                "mean_f_at_its_tempo": float(np.mean([r["f_at_its_tempo"] for r in g])),
                "short": [
                    {k: r[k] for k in ("song", "f", "bpm_beatnet", "bpm_madmom", "f_at_its_tempo")}
                    | {"octave_apart": is_octave_apart(r["ratio"])}
                    for r in g
                    if r["f"] < GOOD_F
                ],
            }
        )
    f_clicks = [c["f"] for c in clicks]
    return {"good_f": GOOD_F, "groups": groups, "clicks": clicks, "clicks_f": [min(f_clicks), max(f_clicks)]}


def f_measure(reference: np.ndarray, estimate: np.ndarray) -> float:
    import mir_eval

    return float(mir_eval.beat.f_measure(mir_eval.beat.trim_beats(reference), mir_eval.beat.trim_beats(estimate)))


def octave_f(reference: np.ndarray, estimate: np.ndarray, ratio: float) -> float:
    """F against the reference thinned (ratio near 1/2) or doubled (near 2) to the estimate's tempo."""
    if 0.4 < ratio < 0.6:
        return max(f_measure(reference[0::2], estimate), f_measure(reference[1::2], estimate))
    if 1.7 < ratio < 2.3:
        mids = (reference[1:] + reference[:-1]) / 2
        return f_measure(np.sort(np.r_[reference, mids]), estimate)
    return f_measure(reference, estimate)


def songs() -> list[tuple[str, str, Path]]:
    split = json.loads(SPLIT_FILE.read_text())
    which = {name: part for part in ("train", "validation", "test") for name in split.get(part, [])}
    rows = [("GPL", p.stem, p) for p in sorted(music_dir().glob("*.ogg"))]
    dwm = data_set("dance-with-melody")
    for folder in sorted(dwm.glob("DANCE_*")):
        if (folder / "audio.mp3").is_file():
            rows.append((f"DwM {which.get(folder.name, 'unused')}", folder.name, folder / "audio.mp3"))
    return rows


def check_songs() -> list[dict]:
    out = []
    for group, name, path in songs():
        ours, ref = analyze(path, "beatnet"), analyze(path, "madmom")
        ratio = ours.tempo_bpm / ref.tempo_bpm
        row = {
            "group": group,
            "song": name,
            "seconds": ours.duration,
            "f": f_measure(ref.beats, ours.beats),
            "f_at_its_tempo": octave_f(ref.beats, ours.beats, ratio),
            "bpm_beatnet": ours.tempo_bpm,
            "bpm_madmom": ref.tempo_bpm,
            "ratio": ratio,
        }
        out.append(row)
        print(
            f"{group:10s} {name:12s} F {row['f']:.3f}  at its tempo {row['f_at_its_tempo']:.3f}  "
            f"{row['bpm_beatnet']:6.1f} / {row['bpm_madmom']:6.1f} bpm",
            flush=True,
        )
    return out


def check_clicks(tmp: Path) -> list[dict]:
    import soundfile as sf

    from tools.data.click_tracks import click_track

    cases = {f"{bpm} bpm": np.arange(0.5, 20.0, 60 / bpm) for bpm in (60, 90, 120, 150, 180)}
    first = np.arange(0.5, 15.0, 0.5)
    cases["120 then 90 bpm"] = np.r_[first, first[-1] + np.cumsum(np.full(20, 60 / 90))]
    rows = []
    for name, truth in cases.items():
        path = tmp / f"{name.replace(' ', '_')}.wav"
        sf.write(path, click_track(truth, truth[-1] + 1.0), 44100)
        rows.append({"click track": name, "f": f_measure(truth, analyze(path, "beatnet").beats)})
        print(f"click track {name:16s} F {rows[-1]['f']:.3f}", flush=True)
    return rows


def report(rows: list[dict], clicks: list[dict]) -> str:
    lines = [
        "# BeatNet against madmom (`make check-beats`)",
        "",
        "F-measure at 70 ms (mir_eval) of the default tracker's beats with madmom's as the reference.",
        "*At its tempo*: against madmom's beats thinned or doubled to BeatNet's tempo, when the two differ",
        "by an octave. Written by `python -m tools.checks.check_beat_tracker`.",
        "",
        "| set | song | s | F | F at its tempo | BeatNet bpm | madmom bpm |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {r['group']} | {r['song']} | {r['seconds']:.0f} | {r['f']:.3f} | {r['f_at_its_tempo']:.3f} | "
            f"{r['bpm_beatnet']:.1f} | {r['bpm_madmom']:.1f} |"
        )
    lines += [
        "",
        f"| group | songs | mean F | F >= {GOOD_F:g} | octave apart | mean F at its tempo |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for g in summary(rows, clicks)["groups"]:
        lines.append(
            f"| {g['group']} | {g['songs']} | {g['mean_f']:.3f} | {g['good']} | {g['octave_apart']} | "
            f"{g['mean_f_at_its_tempo']:.3f} |"
        )
    lines += ["", "| click track | F |", "| --- | ---: |"]
    lines += [f"| {c['click track']} | {c['f']:.3f} |" for c in clicks]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=REPO / "reports" / "beat_tracker.md")
    parser.add_argument("--record", type=record_argument, help="also write the figures as JSON there (make figures)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        clicks = check_clicks(Path(tmp))
    rows = check_songs()
    write_text_atomic(args.out, report(rows, clicks))
    print(f"wrote {args.out}")
    if args.record:
        write_measurement(args.record, summary(rows, clicks) | {"rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
