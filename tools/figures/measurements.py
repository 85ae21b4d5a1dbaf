# SPDX-License-Identifier: GPL-3.0-or-later
"""A tool's measurements as JSON: what a tool writes with ``--record PATH``, and the record `make
figures` keeps of it in ``tools/figures/measured/`` (the command, the date and the measurements)."""

import json
import math
from pathlib import Path

from pcdance_addon.files import write_text_atomic

MEASURED = Path(__file__).parent / "measured"


def plain(value):
    """``value`` as JSON holds it: numpy numbers as Python's, tuples as lists, NaN and infinities as
    None (JSON has no NaN; a figure that could not be measured renders as "-")."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return plain(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def record_argument(value: str) -> Path:
    """argparse's type for a tool's ``--record PATH``: refused at once, before the measuring, where
    the file could not be written at the end (a folder, or a folder that does not exist)."""
    import argparse

    path = Path(value)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{value} is a folder: give the name of the JSON file to write")
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"{value}: the folder {path.parent} does not exist")
    return path


def write_measurement(path: Path, data: dict) -> None:
    """Write a tool's measurements to ``path`` (atomically, so an interrupted run leaves none)."""
    write_text_atomic(Path(path), json.dumps(plain(data), indent=1) + "\n")


def read_measurement(path: Path) -> dict:
    """A JSON measurement or record written by ``write_measurement``."""
    return json.loads(Path(path).read_text())
