# SPDX-License-Identifier: GPL-3.0-or-later
"""Beats of the real songs, cached in the data cache so repeated checks do not re-run madmom."""

import json
from pathlib import Path

import numpy as np

from pcdance_addon.music.analysis import analyze
from tools.data.shared_data import cache_dir


def cached_beats(path: Path) -> tuple[np.ndarray, float]:
    """(beat times in seconds, tempo in bpm) of the song at ``path``."""
    data = _cached(path)
    return np.array(data["beats"]), data["tempo"]


def cached_beat_features(path: Path) -> np.ndarray:
    """Per-unit beat features [N, 32] of the song at ``path``."""
    return np.array(_cached(path)["beat_feature"], dtype=np.float32)


def _cached(path: Path) -> dict:
    stat = path.stat()
    key = f"{path.parent.name}_{path.stem}_{stat.st_size}"
    cache = cache_dir() / "beats" / f"{key}.json"
    if cache.exists():
        data = json.loads(cache.read_text())
        if "beat_feature" in data:
            return data
    # madmom's beats and activation, which the rhythm centroids and the dances' alignment were
    # measured on (tools only: the add-on's default is BeatNet).
    a = analyze(path, "madmom")
    data = {"beats": a.beats.tolist(), "tempo": a.tempo_bpm, "tracker": a.tracker}
    data["beat_feature"] = a.beat_feature.tolist()
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps(data))
    return data
