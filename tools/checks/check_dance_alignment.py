# SPDX-License-Identifier: GPL-3.0-or-later
"""Do the Dance with Melody dances move on their songs' beats, and is ``start_position`` right?

    python -m tools.checks.check_dance_alignment [--limit N] [--write]

Two kinds of motion beat: the minima of the mean joint speed (Bailando's, made for street dance)
and the lowest points of the body's rise and fall (``rise_fall_beats``: ballroom dancers glide
through the beat, but go down on it). Two measures against the song's madmom beats, with the dance
placed by ``start_position`` (frame i at (start + s i) / 25 s):

- phase locking R: the length of the mean of exp(2 pi i phase) of the motion beats on the song's
  beat grid; 1 when every motion beat falls at the same point of the beat, about 1 / sqrt(count)
  when they fall anywhere. It ignores a constant offset but not a wrong rate: a dance whose clock
  runs 1 % off drifts by a beat within a minute and locks to nothing.
- Bailando's beat alignment score (BAS) at the offset within half a beat that maximises it.

Chance levels come from the same dance against every other song (each placed with its own
start), given the same freedom (scale, offset). The check scans the time scale s per dance, takes
the median over dances as the set's clock correction, then the offset per dance, and with
``--write`` records both in tools/data/dance_with_melody_alignment.json.
"""

import argparse
import json
from dataclasses import dataclass

import numpy as np

from pcdance_addon.motion.beats import beat_alignment_score, motion_beats, rise_fall_beats
from tools.data.dance_with_melody import ALIGNMENT_FILE, FPS, read_points
from tools.data.shared_data import data_set
from tools.data.song_beats import cached_beats

SCALES = np.round(np.arange(0.96, 1.0401, 0.002), 4)
OFFSET_STEP = 0.01


@dataclass
class Dance:
    name: str
    start: float  # s, from start_position
    length: float  # s of motion
    speed_beats: np.ndarray  # s, dance time
    fall_beats: np.ndarray
    beats: np.ndarray  # s, song time
    tempo: float


def load_dances() -> list[Dance]:
    out = []
    for folder in sorted(p for p in data_set("dance-with-melody").iterdir() if (p / "audio.mp3").exists()):
        start = json.loads((folder / "config.json").read_text())["start_position"] / FPS
        points = read_points(folder / "skeletons.json") / 100.0
        beats, tempo = cached_beats(folder / "audio.mp3")
        out.append(
            Dance(
                folder.name, start, len(points) / FPS, motion_beats(points, FPS), rise_fall_beats(points, FPS),
                beats, tempo,
            )
        )  # fmt: skip
    return out


def phase_locking(music_beats, start, dance_beats, scale=1.0) -> float:
    """Phase locking R of motion beats (dance time, scaled) on the music beat grid (song time)."""
    t = np.sort(music_beats - start)
    d = np.asarray(dance_beats) * scale
    inside = d[(d > t[0]) & (d < t[-1])] if len(t) > 1 else []
    if len(inside) == 0:
        return 0.0
    idx = np.searchsorted(t, inside) - 1
    phase = (inside - t[idx]) / (t[idx + 1] - t[idx])
    return float(np.abs(np.mean(np.exp(2j * np.pi * phase))))


def bas(music_beats, start, dance_beats, length, scale=1.0, offset=0.0) -> float:
    """BAS of the music beats inside the dance, in scaled dance time shifted by ``offset``."""
    t = (music_beats - start) + offset
    return beat_alignment_score(t[(t > 0.5) & (t < scale * length - 0.5)], np.asarray(dance_beats) * scale)


def best_offset(d: Dance, beats, start, scale) -> tuple[float, float]:
    """The offset within half a beat (of this song) that maximises BAS, and the BAS there."""
    half = 30.0 / d.tempo
    grid = np.arange(-int(half / OFFSET_STEP), int(half / OFFSET_STEP) + 1) * OFFSET_STEP
    scores = [bas(beats, start, d.fall_beats, d.length, scale, o) for o in grid]
    k = int(np.argmax(scores))
    return float(grid[k]), float(scores[k])


def check(dances: list[Dance]) -> dict:
    others = [[e for e in dances if e is not d] for d in dances]
    rows = []
    for d, rest in zip(dances, others, strict=True):
        scan = [phase_locking(d.beats, d.start, d.fall_beats, s) for s in SCALES]
        rows.append({"name": d.name, "tempo": d.tempo, "best_scale": float(SCALES[int(np.argmax(scan))])})
        for kind, beats in (("speed", d.speed_beats), ("fall", d.fall_beats)):
            rows[-1][f"R_{kind}"] = phase_locking(d.beats, d.start, beats)
            rows[-1][f"R_{kind}_shuffled"] = float(np.mean([phase_locking(e.beats, e.start, beats) for e in rest]))
    scale = float(np.median([r["best_scale"] for r in rows]))
    for d, rest, row in zip(dances, others, rows, strict=True):
        row["R_fall_scaled"] = phase_locking(d.beats, d.start, d.fall_beats, scale)
        row["R_fall_scaled_shuffled"] = float(
            np.mean([phase_locking(e.beats, e.start, d.fall_beats, scale) for e in rest])
        )
        row["offset"], row["BAS_best"] = best_offset(d, d.beats, d.start, scale)
        row["BAS_at_start"] = bas(d.beats, d.start, d.fall_beats, d.length, scale)
        row["BAS_best_shuffled"] = float(np.mean([best_offset(d, e.beats, e.start, scale)[1] for e in rest[:8]]))
    return {"scale": scale, "rows": rows}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--write", action="store_true", help=f"record scale and offsets in {ALIGNMENT_FILE.name}")
    args = parser.parse_args(argv)
    dances = load_dances()[: args.limit] if args.limit else load_dances()
    result = check(dances)
    rows, scale = result["rows"], result["scale"]
    print("| dance | tempo | R speed (shuffled) | R fall (shuffled) | best scale | R fall at set scale (shuffled) "
          "| offset (s) | BAS at best offset (shuffled) |")  # fmt: skip
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(
            f"| {r['name']} | {r['tempo']:.1f} | {r['R_speed']:.3f} ({r['R_speed_shuffled']:.3f}) | "
            f"{r['R_fall']:.3f} ({r['R_fall_shuffled']:.3f}) | {r['best_scale']:.3f} | "
            f"{r['R_fall_scaled']:.3f} ({r['R_fall_scaled_shuffled']:.3f}) | {r['offset']:+.2f} | "
            f"{r['BAS_best']:.3f} ({r['BAS_best_shuffled']:.3f}) |"
        )

    def mean(key):
        return float(np.mean([r[key] for r in rows]))

    wins = sum(r["R_fall_scaled"] > r["R_fall_scaled_shuffled"] for r in rows)
    bas_wins = sum(r["BAS_best"] > r["BAS_best_shuffled"] for r in rows)
    print(
        f"\n{len(rows)} dances. Phase locking at start_position and 25 fps: speed minima R {mean('R_speed'):.3f} "
        f"vs shuffled {mean('R_speed_shuffled'):.3f}; rise-and-fall R {mean('R_fall'):.3f} vs "
        f"{mean('R_fall_shuffled'):.3f}.\nClock: the best time scale per dance has median {scale:.3f} "
        f"(frame i at start + {scale:.3f} i / 25 s, i.e. {FPS / scale:.2f} fps); at that scale rise-and-fall R "
        f"{mean('R_fall_scaled'):.3f} vs shuffled {mean('R_fall_scaled_shuffled'):.3f} (real higher in {wins} of "
        f"{len(rows)}).\nOffset: BAS at start_position {mean('BAS_at_start'):.3f}, at the best offset within half a "
        f"beat {mean('BAS_best'):.3f} vs shuffled with the same freedom {mean('BAS_best_shuffled'):.3f} (real "
        f"higher in {bas_wins} of {len(rows)}); "
        f"median offset {np.median([r['offset'] for r in rows]):+.2f} s."
    )
    if args.write:
        table = {
            "time_scale": scale,
            "offsets": {r["name"]: round(r["offset"], 2) for r in rows},
            "best_scale_per_dance": {r["name"]: r["best_scale"] for r in rows},
        }
        ALIGNMENT_FILE.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n")
        print(f"wrote {ALIGNMENT_FILE}")


if __name__ == "__main__":
    main()
