# SPDX-License-Identifier: GPL-3.0-or-later
"""Music-dance unit pairs from Dance with Melody, for training the encoders (issue: M2D-Align).

    python -m tools.data.paired_dataset [--out build/pairs.npz] [--split tools/data/split.json] [--jobs 2]

For each dance with a song: the dance's 2-s units on the canonical skeleton (rot6d [6, 22, 60],
rhythm [5, 60]) and the music units under them (log-mel [1, 96, 200], rhythm [2, 200], beat
feature [32]). The dance is placed on the song's clock with the set's clock correction and the
dance's offset (tools/data/dance_with_melody_alignment.json): skeleton frame i plays at song time
start + scale i / 25 + offset, start from ``start_position``, scale 1.014 (the dances lock to their
songs' beats at 24.65 fps, not 25; tools/checks/check_dance_alignment.py). Units past the song's end are
dropped.

Augmented copies that keep a pair a pair, made here once so that training only draws among them:
- time-stretch of both by the same playback rate (0.92 and 1.08): the song through librosa's phase
  vocoder (``VOCODER_FFT``), the dance resampled onto the stretched clock; both are cut into units again;
- pitch shift of the song (-2 and +2 semitones, librosa), at rate 1, under the same dance units;
- the dance's left-right mirror image, under every music unit.
A per-unit gain is drawn during training (tools/train/train_encoders.py): a whole-song gain would be
normalised away by the features, which are relative to the song's loudest frame.

The madmom beat activation (the rhythm pseudo-labels' input) is computed once per song; a stretched
copy reads it on the stretched clock, a pitch-shifted copy keeps it (the beats do not move).

The file holds a table of music units (one row per dance, rate, pitch and unit) and a table of dance
units (per dance, rate, mirror and unit); ``dance_of_music[m, k]`` is the dance row under music
row m, k = 1 for the mirror image. ``original_pairs`` gives the unaugmented pairs.

The split is by whole dances, stratified by style, seeded, written to a file that training and
evaluation share: a test split; from the rest, a validation split for choosing synthesis settings
(tools/eval/evaluate.py, choose_tempo_weight, choose_preset) and 3 cross-validation folds for choosing
the encoders' epochs (with four cha-cha dances, a single validation split leaves two to train on).
"""

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from pcdance_addon.errors import InputFileError, SettingError
from pcdance_addon.files import read_json
from pcdance_addon.motion.mirror import mirrored
from pcdance_addon.motion.units import cut_units
from pcdance_addon.music.beats import BEAT_RATES, beat_features, track
from pcdance_addon.music.decode import FEATURE_SR, decode
from pcdance_addon.music.features import FRAME_RATE, FRAMES_PER_UNIT, song_frames, unit_count, unit_features
from pcdance_addon.timing import TARGET_FPS
from tools.data.dance_with_melody import FPS as DANCE_FPS
from tools.data.dance_with_melody import clock_alignment, load_dance, on_song_clock
from tools.data.shared_data import REPO, SPLIT_FILE, data_set

STYLES = ("C", "R", "T", "W")
TEST_FRACTION = 0.2
VALIDATION_FRACTION = 0.2
VALIDATION_SEED = 1
FOLDS = 3  # cross-validation folds for the encoders' epochs: each holds out one of the 3 cha-cha dances
RATES = (1.0, 0.92, 1.08)  # playback rates of the time-stretched copies; 1.0 (the original) first
PITCHES = (-2.0, 2.0)  # semitones of the pitch-shifted copies
# The phase vocoder's FFT, the features' own (32 ms at 16 kHz): librosa's default 2048 (128 ms)
# smears a click by up to 90 ms in onset strength, a sizeable part of a beat; 512 keeps it within 10 ms.
VOCODER_FFT = 512


def dance_tables(folder: Path, rates=RATES, pitches=PITCHES) -> dict[str, np.ndarray]:
    """The music and dance unit tables of one ``DANCE_<S>_<n>`` folder that has an ``audio.mp3``
    (row indices local to the dance)."""
    import librosa

    dance = load_dance(folder)
    scale, offsets = clock_alignment()
    t_start = (dance.start_position or 0) / DANCE_FPS + offsets.get(folder.name, 0.0)
    # The shipped encoders' rhythm pseudo-labels are fitted on madmom's activation: training keeps
    # it (training only; nothing shipped runs madmom by default).
    song = decode(folder / "audio.mp3", beat_rate=BEAT_RATES["madmom"])
    n_song, _ = unit_count(len(song.audio))
    base_frames = song_frames(song.audio, n_song)
    activation = track(song.beat_audio, base_frames["onset"], n_song * FRAMES_PER_UNIT, "madmom").activation
    music = {k: [] for k in ("logmel", "rhythm", "beat", "rate", "pitch", "unit", "dance_row")}
    dance_t = {k: [] for k in ("rot6d", "rhythm")}
    n_dance_rows = 0
    for rate in rates:
        # Played at `rate`, song time t is heard at t / rate: the dance runs rate times faster too.
        motion, t0 = on_song_clock(dance.motion, scale / rate, t_start / rate, TARGET_FPS)
        units = [cut_units(motion), cut_units(mirrored(motion))]
        if rate == 1.0:
            audio, frames, act = song.audio, base_frames, activation
        else:
            audio = librosa.effects.time_stretch(song.audio, rate=rate, n_fft=VOCODER_FFT)
            frames = song_frames(audio, unit_count(len(audio))[0])
            grid = np.arange(frames["onset"].shape[-1]) * rate
            act = np.interp(grid, np.arange(len(activation)), activation).astype(np.float32)
        first = int(round(t0 * FRAME_RATE))
        n = max(0, min(len(units[0].liveness), (frames["onset"].shape[-1] - first) // FRAMES_PER_UNIT))
        span = slice(first, first + n * FRAMES_PER_UNIT)
        beat = beat_features(act[span], n, FRAMES_PER_UNIT)
        versions = [(0.0, frames)]
        if rate == 1.0:
            for semitones in pitches:
                shifted = librosa.effects.pitch_shift(audio, sr=FEATURE_SR, n_steps=semitones, n_fft=VOCODER_FFT)
                versions.append((semitones, song_frames(shifted, unit_count(len(shifted))[0])))
        for semitones, fr in versions:
            logmel, rhythm = unit_features({k: v[..., span] for k, v in fr.items()}, n)
            music["logmel"].append(logmel)
            music["rhythm"].append(rhythm)
            music["beat"].append(beat)
            music["rate"].append(np.full(n, rate, np.float32))
            music["pitch"].append(np.full(n, semitones, np.float32))
            music["unit"].append(np.arange(n))
            music["dance_row"].append(n_dance_rows + np.stack([np.arange(n), n + np.arange(n)], axis=1))
        for u in units:
            dance_t["rot6d"].append(u.rot6d[:n])
            dance_t["rhythm"].append(u.rhythm[:n])
        n_dance_rows += 2 * n
    out = {f"music_{k}": np.concatenate(v) for k, v in music.items()}
    out.update({f"dance_{k}": np.concatenate(v) for k, v in dance_t.items()})
    out["style"] = STYLES.index(folder.name.split("_")[1])
    return out


def build(folders: list[Path], jobs: int = 1) -> tuple[dict[str, np.ndarray], dict]:
    """Both tables of every dance (each row with its dance's index) and the split."""
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            tables = list(pool.map(dance_tables, folders))
    else:
        tables = [dance_tables(f) for f in folders]
    dance_offset = 0
    parts = {k: [] for k in tables[0] if k != "style"}
    music_dance, style_of_music = [], []
    for k, t in enumerate(tables):
        n_music, n_dance = len(t["music_unit"]), len(t["dance_rot6d"])
        for key in parts:
            value = t[key] + dance_offset if key == "music_dance_row" else t[key]
            parts[key].append(value)
        music_dance.append(np.full(n_music, k, np.int64))
        style_of_music.append(np.full(n_music, t["style"], np.int64))
        dance_offset += n_dance
    data = {key: np.concatenate(v) for key, v in parts.items()}
    data["dance_of_music"] = data.pop("music_dance_row").astype(np.int64)
    data["music_dance"] = np.concatenate(music_dance)
    data["music_style"] = np.concatenate(style_of_music)
    names = [f.name for f in folders]
    data["dance_names"] = np.array(names)
    return data, stratified_split(names)


def original_rows(data: dict[str, np.ndarray]) -> np.ndarray:
    """The music rows of the unaugmented pairs: rate 1, no pitch shift."""
    return np.flatnonzero((data["music_rate"] == 1.0) & (data["music_pitch"] == 0.0))


def original_pairs(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The unaugmented pairs (rate 1, no pitch shift, not mirrored), one per unit, in the arrays the
    evaluation of the encoders reads: music_logmel, music_rhythm, music_beat, dance_rot6d,
    dance_rhythm, style, dance, unit and dance_names."""
    rows = original_rows(data)
    dance_rows = data["dance_of_music"][rows, 0]
    return {
        "music_logmel": data["music_logmel"][rows],
        "music_rhythm": data["music_rhythm"][rows],
        "music_beat": data["music_beat"][rows],
        "dance_rot6d": data["dance_rot6d"][dance_rows],
        "dance_rhythm": data["dance_rhythm"][dance_rows],
        "style": data["music_style"][rows],
        "dance": data["music_dance"][rows],
        "unit": data["music_unit"][rows],
        "dance_names": data["dance_names"],
    }


def load_pairs(pairs_path: Path, split_path: Path, fold: int | None = None) -> tuple[dict, dict]:
    """The pairs file and masks over its music rows (with the copies) for 'train', 'validation' and
    'test'. Without ``fold``, 'train' is every dance outside the test split and 'validation' is
    empty; with it, 'validation' is that cross-validation fold and 'train' the other such dances."""
    pairs_path = Path(pairs_path)
    if not pairs_path.is_file():
        what = "is a folder, not the paired units file" if pairs_path.is_dir() else "paired units file not found"
        raise InputFileError(pairs_path, f"{what} (python -m tools.data.paired_dataset writes it)")
    try:
        data = dict(np.load(pairs_path))
    except (OSError, ValueError) as exc:
        raise InputFileError(pairs_path, f"not a paired units file ({exc})") from None
    if "dance_of_music" not in data:
        raise InputFileError(
            pairs_path, "a paired units file of an older layout: run python -m tools.data.paired_dataset"
        )
    split = read_json(split_path, "split file")
    if not all(isinstance(split.get(k), list) for k in ("train", "test")):
        raise InputFileError(split_path, "a split file needs 'train' and 'test' lists of dance names")
    folds = split.get("folds", [])
    if fold is not None and not 0 <= fold < len(folds):
        raise SettingError(
            "fold", f"{fold}: {split_path} has {len(folds)} cross-validation folds (0 to {len(folds) - 1})"
        )
    names = data["dance_names"].tolist()
    outside_test = split["train"] + split.get("validation", [])
    held = folds[fold] if fold is not None else []
    parts = {"train": [n for n in outside_test if n not in held], "validation": held, "test": split["test"]}
    masks = {}
    for part, dances in parts.items():
        ids = [names.index(n) for n in dances if n in names]
        masks[part] = np.isin(data["music_dance"], ids)
    return data, masks


def split_masks(data: dict, masks: dict) -> dict:
    """The masks of ``load_pairs`` over the rows of ``original_pairs(data)``."""
    rows = original_rows(data)
    return {part: mask[rows] for part, mask in masks.items()}


def _draw(group: list[str], fraction: float, rng, minimum_group: int) -> set[str]:
    """About ``fraction`` of a style's dances (at least one), none of a style with fewer than ``minimum_group``."""
    if len(group) < minimum_group:
        return set()
    n = max(1, int(round(fraction * len(group))))
    return set(rng.choice(group, n, replace=False).tolist())


def stratified_split(names: list[str], seed: int = 0, test_fraction: float = TEST_FRACTION) -> dict:
    """Whole dances per style: about ``test_fraction`` of each style held out for the test (none of
    a style with one dance), then about a fifth of each remaining style with at least three dances
    for validation (a separate seeded draw). ``train`` excludes both."""
    rng = np.random.default_rng(seed)
    test = []
    for style in STYLES:
        group = sorted(n for n in names if n.split("_")[1] == style)
        test += sorted(_draw(group, test_fraction, rng, minimum_group=2))
    rest = [n for n in sorted(names) if n not in test]
    rng = np.random.default_rng(VALIDATION_SEED)
    validation = []
    for style in STYLES:
        group = sorted(n for n in rest if n.split("_")[1] == style)
        validation += sorted(_draw(group, VALIDATION_FRACTION, rng, minimum_group=3))
    train = [n for n in rest if n not in validation]
    return {
        "seed": seed,
        "test_fraction": test_fraction,
        "validation_seed": VALIDATION_SEED,
        "validation_fraction": VALIDATION_FRACTION,
        "train": train,
        "validation": validation,
        "test": test,
        "folds": cross_validation_folds(rest),
    }


def cross_validation_folds(names: list[str], k: int = FOLDS, seed: int = VALIDATION_SEED) -> list[list[str]]:
    """``k`` folds of whole dances for choosing the encoders' epochs: each style with at least ``k``
    dances is shuffled (seeded) and dealt round the folds, so every fold holds some of it out and
    trains on the rest; a style with fewer dances (tango has one) always trains."""
    rng = np.random.default_rng(seed)
    folds = [[] for _ in range(k)]
    for style in STYLES:
        group = sorted(n for n in names if n.split("_")[1] == style)
        if len(group) < k:
            continue
        for i, name in enumerate(rng.permutation(group).tolist()):
            folds[i % k].append(name)
    return [sorted(f) for f in folds]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "build" / "pairs.npz")
    parser.add_argument("--split", type=Path, default=SPLIT_FILE)
    parser.add_argument("--jobs", type=int, default=2, help="dances processed in parallel")
    args = parser.parse_args(argv)
    for path, what in ((args.out, "pairs file"), (args.split, "split file")):
        if path.is_dir():  # said before the minutes of work, not after
            print(f"error: {path}: is a folder, not a {what} to write", file=sys.stderr)
            return 2
    folders = sorted(p for p in data_set("dance-with-melody").iterdir() if (p / "audio.mp3").exists())
    data, split = build(folders, args.jobs)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, **data)
    args.split.write_text(json.dumps(split, indent=1) + "\n")
    pairs = original_pairs(data)
    counts = np.bincount(pairs["style"], minlength=len(STYLES))
    print(
        f"{args.out}: {len(pairs['unit'])} unit pairs from {len(folders)} dances "
        f"({len(data['music_unit'])} music and {len(data['dance_rot6d'])} dance units with the augmented copies); "
        f"per style {dict(zip(STYLES, counts.tolist(), strict=True))}"
    )
    print(
        f"{args.split}: {len(split['train'])} training, {len(split['validation'])} validation "
        f"({split['validation']}), {len(split['test'])} test dances ({split['test']})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
