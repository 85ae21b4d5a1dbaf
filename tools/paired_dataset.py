# SPDX-License-Identifier: GPL-3.0-or-later
"""Music-dance unit pairs from Dance with Melody, for training the encoders (issue: M2D-Align).

    python -m tools.paired_dataset [--out build/pairs.npz] [--split tools/split.json] [--seed 0]

For each dance with a song: the dance's 2-s units on the canonical skeleton (rot6d [6, 22, 60],
rhythm [5, 60]) and the music units under them (log-mel [1, 96, 200], rhythm [2, 200], beat
feature [32]), paired through ``start_position`` (skeleton frame i plays at (start + i) / 25 s,
so dance unit u starts at music frame 4 start + 200 u of the 100-fps feature grid). Units past
the song's end are dropped. The split is by whole dances, stratified by style, seeded, and written
to a file that training and evaluation share.

Note (see tools/check_dance_alignment.py): read at 25 fps from ``start_position`` the dances do not
lock to their songs' beats; read with the set's clock correction recorded in
tools/dance_with_melody_alignment.json (frame i at start + 1.014 i / 25 s) their rise and fall does.
These pairs, which the shipped encoders were trained on, still use 25 fps: right at the scale of a
unit early in each excerpt, up to about 1 s (half a unit) off at its end. The next training should
read the alignment file.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from pcdance_addon.motion.units import cut_units
from pcdance_addon.music.beats import BEAT_RATES, beat_features, track
from pcdance_addon.music.decode import decode
from pcdance_addon.music.features import FRAME_RATE, FRAMES_PER_UNIT, song_frames, unit_count, unit_features
from tools.dance_with_melody import FPS as DANCE_FPS
from tools.dance_with_melody import load_dance
from tools.shared_data import REPO, data_set

STYLES = ("C", "R", "T", "W")
TEST_FRACTION = 0.2


def dance_pairs(folder: Path) -> dict[str, np.ndarray]:
    """The paired units of one ``DANCE_<S>_<n>`` folder that has an ``audio.mp3``."""
    dance = load_dance(folder)
    units = cut_units(dance.motion)
    # The shipped encoders' rhythm pseudo-labels were fitted on madmom's activation: training keeps
    # it so that `make train` reproduces them (training only; nothing shipped runs madmom by default).
    song = decode(folder / "audio.mp3", beat_rate=BEAT_RATES["madmom"])
    n_song_units, _ = unit_count(len(song.audio))
    frames = song_frames(song.audio, n_song_units)
    bt = track(song.beat_audio, frames["onset"], n_song_units * FRAMES_PER_UNIT, "madmom")
    offset = int(round((dance.start_position or 0) / DANCE_FPS * FRAME_RATE))
    available = (frames["onset"].shape[0] - offset) // FRAMES_PER_UNIT
    n = max(0, min(len(units.liveness), available))
    span = slice(offset, offset + n * FRAMES_PER_UNIT)
    logmel, rhythm = unit_features({k: v[..., span] for k, v in frames.items()}, n)
    style = folder.name.split("_")[1]
    return {
        "music_logmel": logmel,
        "music_rhythm": rhythm,
        "music_beat": beat_features(bt.activation[span], n, FRAMES_PER_UNIT),
        "dance_rot6d": units.rot6d[:n],
        "dance_rhythm": units.rhythm[:n],
        "style": np.full(n, STYLES.index(style), dtype=np.int64),
        "unit": np.arange(n, dtype=np.int64),
    }


def stratified_split(names: list[str], seed: int = 0, test_fraction: float = TEST_FRACTION) -> dict:
    """Whole dances per style: about ``test_fraction`` of each style held out (none of a style with one dance)."""
    rng = np.random.default_rng(seed)
    train, test = [], []
    for style in STYLES:
        group = sorted(n for n in names if n.split("_")[1] == style)
        n_test = int(round(test_fraction * len(group))) if len(group) > 1 else 0
        if len(group) > 1:
            n_test = max(n_test, 1)
        chosen = set(rng.choice(group, n_test, replace=False).tolist()) if n_test else set()
        test += sorted(chosen)
        train += [g for g in group if g not in chosen]
    return {"seed": seed, "test_fraction": test_fraction, "train": train, "test": test}


def build(folders: list[Path], seed: int = 0) -> tuple[dict[str, np.ndarray], dict]:
    """All pairs (with a 'dance' index per unit) and the split."""
    parts, names = [], []
    for k, folder in enumerate(folders):
        pairs = dance_pairs(folder)
        pairs["dance"] = np.full(len(pairs["unit"]), k, dtype=np.int64)
        parts.append(pairs)
        names.append(folder.name)
    data = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    data["dance_names"] = np.array(names)
    return data, stratified_split(names, seed)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "build" / "pairs.npz")
    parser.add_argument("--split", type=Path, default=REPO / "tools" / "split.json")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    folders = sorted(p for p in data_set("dance-with-melody").iterdir() if (p / "audio.mp3").exists())
    data, split = build(folders, args.seed)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, **data)
    args.split.write_text(json.dumps(split, indent=1) + "\n")
    counts = np.bincount(data["style"], minlength=len(STYLES))
    print(
        f"{args.out}: {len(data['unit'])} unit pairs from {len(folders)} dances; per style "
        f"{dict(zip(STYLES, counts.tolist(), strict=True))}"
    )
    print(f"{args.split}: {len(split['train'])} training dances, {len(split['test'])} held out: {split['test']}")


if __name__ == "__main__":
    main()
