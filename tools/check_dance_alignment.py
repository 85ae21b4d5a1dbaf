# SPDX-License-Identifier: GPL-3.0-or-later
"""Do the Dance with Melody dances move on their songs' beats, and is ``start_position`` right?

    python -m tools.check_dance_alignment [--limit N]

Per dance with a song: the beat alignment score (Bailando's BAS, motion beats = minima of the
mean joint speed) of the song's madmom beats against the dance's motion beats, placed with
``start_position`` (skeleton frame i plays at (start + i) / 25 s); the same dance against every
other song (each placed with its own start), averaged: the chance level; the offset within half a
beat that maximises the score, with the score there; and the phase locking R (the length of the
mean of exp(2 pi i phase) of the motion beats on the song's beat grid: 1 when every motion beat
falls at the same point of the beat, about 1 / sqrt(count) when they fall anywhere), which does
not depend on a constant offset.
"""

import argparse
import json
from dataclasses import dataclass

import numpy as np

from pcdance_addon.dance_with_melody import FPS, read_points
from pcdance_addon.motion_beats import beat_alignment_score, motion_beats
from tools.shared_data import REPO, data_set
from tools.song_beats import cached_beats

OFFSETS_FILE = REPO / "tools" / "dance_with_melody_offsets.json"
OFFSET_STEP = 0.01


@dataclass
class AlignmentCheck:
    name: str
    bas_real: float
    bas_shuffled: float
    best_offset: float
    bas_best: float
    tempo: float
    locking: float
    locking_shuffled: float


def _dances():
    folders = sorted(p for p in data_set("dance-with-melody").iterdir() if (p / "audio.mp3").exists())
    out = []
    for folder in folders:
        start = json.loads((folder / "config.json").read_text())["start_position"] / FPS
        points = read_points(folder / "skeletons.json") / 100.0
        beats, tempo = cached_beats(folder / "audio.mp3")
        out.append((folder.name, start, motion_beats(points, FPS), len(points) / FPS, beats, tempo))
    return out


def _score(music_beats, start, dance_beats, length, offset=0.0):
    """BAS of music beats shifted into dance time, over the beats inside the dance."""
    t = music_beats - start + offset
    return beat_alignment_score(t[(t > 0.5) & (t < length - 0.5)], dance_beats)


def phase_locking(music_beats, start, dance_beats) -> float:
    """Phase locking R of motion beats on the music beat grid (see the module docstring)."""
    t = np.sort(music_beats - start)
    inside = dance_beats[(dance_beats > t[0]) & (dance_beats < t[-1])] if len(t) > 1 else []
    if len(inside) == 0:
        return 0.0
    idx = np.searchsorted(t, inside) - 1
    phase = (inside - t[idx]) / (t[idx + 1] - t[idx])
    return float(np.abs(np.mean(np.exp(2j * np.pi * phase))))


def check_all(limit=None) -> list[AlignmentCheck]:
    dances = _dances()[:limit] if limit else _dances()
    checks = []
    for k, (name, start, dance_beats, length, beats, tempo) in enumerate(dances):
        real = _score(beats, start, dance_beats, length)
        others = [_score(b, s, dance_beats, length) for j, (_, s, _, _, b, _) in enumerate(dances) if j != k]
        half_beat = 30.0 / tempo
        n_steps = int(half_beat / OFFSET_STEP)
        grid = np.arange(-n_steps, n_steps + 1) * OFFSET_STEP  # symmetric, so offset 0 is on it
        scores = [_score(beats, start, dance_beats, length, d) for d in grid]
        best = int(np.argmax(scores))
        lock = phase_locking(beats, start, dance_beats)
        lock_others = [phase_locking(b, s, dance_beats) for j, (_, s, _, _, b, _) in enumerate(dances) if j != k]
        checks.append(
            AlignmentCheck(
                name, real, float(np.mean(others)), float(grid[best]), scores[best], tempo, lock, np.mean(lock_others)
            )
        )
    return checks


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--write-offsets", action="store_true", help=f"record the offsets in {OFFSETS_FILE.name}")
    args = parser.parse_args(argv)
    checks = check_all(args.limit)
    print("| dance | tempo (bpm) | BAS real | BAS shuffled | best offset (s) | BAS at best | R real | R shuffled |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for c in checks:
        print(
            f"| {c.name} | {c.tempo:.1f} | {c.bas_real:.3f} | {c.bas_shuffled:.3f} | {c.best_offset:+.2f} | "
            f"{c.bas_best:.3f} | {c.locking:.3f} | {c.locking_shuffled:.3f} |"
        )
    real = np.array([c.bas_real for c in checks])
    shuffled = np.array([c.bas_shuffled for c in checks])
    offsets = np.array([c.best_offset for c in checks])
    print(
        f"\n{len(checks)} dances: BAS real {real.mean():.3f} vs shuffled {shuffled.mean():.3f} "
        f"(real higher in {int((real > shuffled).sum())} of {len(checks)}); best offsets median "
        f"{np.median(offsets):+.2f} s, |offset| <= 0.05 s in {int((np.abs(offsets) <= 0.05).sum())}; "
        f"phase locking R real {np.mean([c.locking for c in checks]):.3f} vs shuffled "
        f"{np.mean([c.locking_shuffled for c in checks]):.3f}"
    )
    if args.write_offsets:
        table = {c.name: round(c.best_offset, 2) for c in checks}
        OFFSETS_FILE.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n")
        print(f"wrote {OFFSETS_FILE}")


if __name__ == "__main__":
    main()
