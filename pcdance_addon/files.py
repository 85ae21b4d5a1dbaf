# SPDX-License-Identifier: GPL-3.0-or-later
"""File helpers shared by every writer and JSON reader of the core."""

import contextlib
import json
import os
import tempfile
from pathlib import Path

from .errors import InputFileError


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb"):
    """Open a temporary file beside ``path`` and rename it into place on success, so a failed or
    interrupted write leaves the old file (or none), never a partial one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, mode) as handle:
            yield handle
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_json(path, what: str):
    """Parse a JSON file; a missing or malformed file raises InputFileError naming it and ``what`` it is."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputFileError(path, f"{what} not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputFileError(path, f"{what} is not valid JSON ({exc})") from None
