# SPDX-License-Identifier: GPL-3.0-or-later
"""What the add-on hears in every Dance with Melody song, for the style cross-validation.

    python -m tools.train.style_song_features [--out build/style_songs.npz]

For each of the 39 dances with a song, the song is analysed as the add-on analyses any song
(``music.analysis.analyze``, BeatNet): its units' music style embeddings (the shipped encoder),
which units are audible, the tempo of its beats, and its bar length: 3 or 4 beats, as the add-on's
downbeat decoder hears it (``MusicAnalysis.beats_per_bar``). The style label comes from the folder
name. The file never ships (it holds features of songs that may not).
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from pcdance_addon.files import atomic_write
from pcdance_addon.music.analysis import analyze
from pcdance_addon.synthesis.encoders import embed_music
from pcdance_addon.synthesis.song_style import AUDIBLE_LEVEL
from tools.data.shared_data import REPO, SPLIT_FILE, DataFileError, data_set, needs_data

DEFAULT_OUT = REPO / "build" / "style_songs.npz"


def load_features(path=DEFAULT_OUT) -> dict:
    """The song features file's arrays; FileNotFoundError naming it when it is not made yet."""
    if not Path(path).exists():
        raise FileNotFoundError(f"{path}: not found (run python -m tools.train.style_song_features first)")
    try:
        with np.load(path) as f:
            return {k: f[k] for k in f.files}
    except Exception as exc:  # a folder, or not an .npz: whichever numpy meets first
        raise DataFileError(f"{path}: not a song features file ({type(exc).__name__})") from None


def test_split_songs(split=SPLIT_FILE) -> set[str]:
    """The names of the test split's dances (tools/data/split.json), kept for reporting."""
    try:
        return set(json.loads(Path(split).read_text())["test"])
    except FileNotFoundError:
        raise
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataFileError(f"{split}: not a split file with a 'test' list ({type(exc).__name__})") from None


def song_features(folder: Path) -> dict:
    """One song's features (see the module docstring)."""
    audio = folder / "audio.mp3"
    analysis = analyze(audio, "beatnet")
    style, _ = embed_music(analysis.logmel, analysis.rhythm)
    audible = analysis.rhythm[:, 1].max(axis=1) > AUDIBLE_LEVEL
    return {
        "style_embedding": style.astype(np.float32),
        "audible": audible,
        "tempo_bpm": float(analysis.tempo_bpm),
        "n_beats": len(analysis.beats),
        "bar_length": analysis.beats_per_bar,
    }


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    root = data_set("dance-with-melody")
    folders = sorted(f for f in root.iterdir() if (f / "audio.mp3").exists())
    rows = []
    for k, folder in enumerate(folders):
        row = song_features(folder)
        rows.append((folder.name, row))
        print(
            f"[{k + 1}/{len(folders)}] {folder.name}: {row['tempo_bpm']:.1f} bpm, bars of {row['bar_length']}, "
            f"{int(row['audible'].sum())} audible units",
            flush=True,
        )
    names = np.array([n for n, _ in rows])
    lengths = np.array([len(r["style_embedding"]) for _, r in rows])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(args.out) as tmp:
        np.savez_compressed(
            tmp,
            names=names,
            styles=np.array([n.split("_")[1] for n in names]),
            unit_counts=lengths,
            style_embedding=np.concatenate([r["style_embedding"] for _, r in rows]),
            audible=np.concatenate([r["audible"] for _, r in rows]),
            tempo_bpm=np.array([r["tempo_bpm"] for _, r in rows]),
            n_beats=np.array([r["n_beats"] for _, r in rows]),
            bar_length=np.array([r["bar_length"] for _, r in rows]),
        )
    print(f"wrote {args.out} ({len(rows)} songs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
