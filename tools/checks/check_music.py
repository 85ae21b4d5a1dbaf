# SPDX-License-Identifier: GPL-3.0-or-later
"""Music analysis on the real songs: the seven xmoto tracks and the Dance with Melody songs.

    python -m tools.checks.check_music [--xmoto-only] [--limit N]

Per track: duration, units, madmom's tempo and beat count, a second tempo estimate (librosa's
tempogram-based ``feature.tempo`` on the same onset curve) and whether the two agree (within 4 %,
or at double or half tempo, which a tracker may choose either way), and the analysis time.
"""

import argparse
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcdance_addon.music.analysis import analyze
from tools.data.shared_data import cache_dir, data_set, shared_dir


@dataclass
class TrackCheck:
    name: str
    duration: float
    units: int
    tempo: float
    beats: int
    second_tempo: float
    agree: str
    seconds: float


def music_dir() -> Path:
    """The xmoto tracks, unpacked by ../shared/data/get-music.sh into the cache once."""
    target = cache_dir() / "music"
    if not list(target.glob("*.ogg")):
        script = shared_dir() / "data" / "get-music.sh"
        subprocess.run(["bash", str(script), str(target)], check=True, capture_output=True)
    return target


def xmoto_tracks() -> list[Path]:
    return sorted(music_dir().glob("*.ogg"))


def dance_songs() -> list[Path]:
    return sorted(data_set("dance-with-melody").glob("DANCE_*/audio.mp3"))


def second_tempo(analysis) -> float:
    import librosa

    onset = analysis.rhythm[:, 0].reshape(-1)
    return float(librosa.feature.tempo(onset_envelope=onset, sr=16000, hop_length=160)[0])


def agreement(a: float, b: float) -> str:
    for factor, label in ((1.0, "same"), (2.0, "double"), (0.5, "half"), (1.5, "3:2"), (2 / 3, "2:3")):
        if abs(a / (b * factor) - 1.0) < 0.04:
            return label
    return "no"


def check_track(path: Path, name: str) -> TrackCheck:
    a = analyze(path)
    other = second_tempo(a)
    return TrackCheck(
        name,
        a.duration,
        a.n_units,
        a.tempo_bpm,
        len(a.beats),
        other,
        agreement(a.tempo_bpm, other),
        sum(a.timings.values()),
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--xmoto-only", action="store_true")
    parser.add_argument("--limit", type=int, default=None)
    args = parser.parse_args(argv)
    tracks = [(p, p.stem) for p in xmoto_tracks()]
    if not args.xmoto_only:
        tracks += [(p, p.parent.name) for p in dance_songs()[: args.limit]]
    print("| track | duration (s) | units | tempo (bpm) | beats | librosa tempo | agree | analysis (s) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: |")
    checks = []
    for path, name in tracks:
        c = check_track(path, name)
        checks.append(c)
        print(
            f"| {c.name} | {c.duration:.1f} | {c.units} | {c.tempo:.1f} | {c.beats} | {c.second_tempo:.1f} | "
            f"{c.agree} | {c.seconds:.1f} |",
            flush=True,
        )
    agree = sum(c.agree != "no" for c in checks)
    rate = sum(c.seconds for c in checks) / sum(c.duration for c in checks)
    tempi = np.array([c.tempo for c in checks])
    print(
        f"\n{len(checks)} tracks: tempo {tempi.min():.0f} to {tempi.max():.0f} bpm; the second estimate agrees "
        f"(same, double, half or 3:2) on {agree}; analysis {rate * 60:.2f} s per minute of audio"
    )


if __name__ == "__main__":
    main()
