# SPDX-License-Identifier: GPL-3.0-or-later
"""Find the read-only ``shared/`` folder and unpack its data sets into a cache outside the repo."""

import functools
import os
import sys
import tarfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# Training outputs that nothing loads at run time (so they stay out of the zip): the rhythm
# pseudo-label centroids and the PyTorch reference I/O of the ONNX parity test.
ENCODER_ARTIFACTS = REPO / "tools" / "train" / "encoder_artifacts"
# The Dance with Melody split (training, validation, test dances) every tool reads.
SPLIT_FILE = REPO / "tools" / "data" / "split.json"
SETS = {
    "cmu-salsa": "cmu-salsa.tar.xz",
    "cmu-dance": "cmu-dance-asf-amc.tar.xz",
    "dance-with-melody": "dance-with-melody.tar.xz",
}


def shared_dir() -> Path | None:
    """``$PCDANCE_SHARED``, else ``../shared`` beside the repository; None when neither exists."""
    env = os.environ.get("PCDANCE_SHARED")
    for candidate in ([Path(env)] if env else []) + [REPO.parent / "shared"]:
        if (candidate / "data").is_dir():
            return candidate
    return None


def cache_dir() -> Path:
    """Where data sets are unpacked: ``$PCDANCE_DATA`` or ``~/.cache/pcdance-data``."""
    return Path(os.environ.get("PCDANCE_DATA", Path.home() / ".cache" / "pcdance-data"))


def data_set(name: str) -> Path:
    """The unpacked folder of data set ``name`` (unpacking it once), or FileNotFoundError."""
    target = cache_dir() / name
    marker = target / ".unpacked"
    if marker.exists():
        return target
    shared = shared_dir()
    if shared is None:
        raise FileNotFoundError(f"data set '{name}' needs ../shared/data (or PCDANCE_SHARED) beside the repository")
    archive = shared / "data" / SETS[name]
    cache_dir().mkdir(parents=True, exist_ok=True)
    with tarfile.open(archive, "r:xz") as tar:
        tar.extractall(cache_dir(), filter="data")
    marker.write_text(str(archive))
    return target


class DataFileError(ValueError):
    """A data file a tool reads exists but is not what the tool needs; the message names it."""


def needs_data(main):
    """A tool's ``main`` that reads ``shared/`` data: a missing data set or file, or one that cannot be
    read (DataFileError), ends it with its message and exit status 2, not a traceback."""

    @functools.wraps(main)
    def run(*args, **kwargs):
        try:
            return main(*args, **kwargs)
        except (FileNotFoundError, DataFileError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2

    return run
