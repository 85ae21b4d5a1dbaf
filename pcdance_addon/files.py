# SPDX-License-Identifier: GPL-3.0-or-later
"""File helpers shared by every writer and JSON reader of the core."""

import contextlib
import json
import os
import tempfile
from pathlib import Path

from .errors import InputFileError, OutputFileError


def current_umask() -> int:
    """The process's umask. Read from /proc on Linux; elsewhere set and put back at once."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb"):
    """Open a temporary file beside ``path`` and rename it into place on success, so a failed or
    interrupted write leaves the old file (or none), never a partial one.

    The file gets the mode a plain ``open`` would give it: an existing file's own, or 0666 less the
    user's umask (``mkstemp`` alone makes 0600, unreadable by a team on a shared machine). It is
    flushed to disk before the rename, so a crash cannot leave an empty file in its place.

    A place that cannot be written (a folder, a read-only disk) raises OutputFileError naming it;
    an error inside the ``with`` body is the caller's and passes through as it is.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputFileError(path, "is a folder: give the name of the file to write")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            file_mode = path.stat().st_mode & 0o7777
        except FileNotFoundError:
            file_mode = 0o666 & ~current_umask()
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".partial", dir=path.parent)
    except OSError as exc:
        raise OutputFileError(path, f"cannot be written there ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, mode) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        try:
            os.chmod(tmp, file_mode)
            os.replace(tmp, path)
        except OSError as exc:
            raise OutputFileError(path, f"cannot be written there ({exc.strerror or exc})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_output(path, setting: str) -> Path:
    """Refuse an output place before any work is done: ``path`` must name a file in a folder that exists.

    A missing folder is most often a typo, so it is named rather than made. Raises OutputFileError
    naming ``setting`` (the option or field) and the place.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputFileError(path, f"{setting} is a folder: give the name of the file to write")
    if not path.parent.is_dir():
        what = "is a file, not a folder" if path.parent.exists() else "does not exist"
        raise OutputFileError(path, f"{setting}: folder {path.parent} {what}")
    return path


def write_text_atomic(path, text: str) -> Path:
    """``text`` written to ``path`` with :func:`atomic_write` (UTF-8)."""
    with atomic_write(path, "w") as handle:
        handle.write(text)
    return Path(path)


def summary_path(out) -> Path:
    """Where the path summary of a dance written to ``out`` goes: beside it as .txt, or as
    .path.txt when ``out`` itself ends in .txt, so the summary never overwrites the dance."""
    out = Path(out)
    beside = out.with_suffix(".txt")
    return beside if beside != out else out.with_name(out.stem + ".path.txt")


def read_json(path, what: str):
    """Parse a JSON file; a missing or malformed file raises InputFileError naming it and ``what`` it is."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputFileError(path, f"{what} not found") from None
    except IsADirectoryError:
        raise InputFileError(path, f"is a folder, not a {what}") from None
    except OSError as exc:
        raise InputFileError(path, f"{what} cannot be read ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputFileError(path, f"{what} is not valid JSON ({exc})") from None


def user_cache_dir(kind: str) -> Path:
    """``$XDG_CACHE_HOME/pcdance/<kind>`` (``~/.cache`` when unset), for the core outside Blender.

    In Blender the add-on passes its extension user folder instead, so that Blender's own
    "remove extension data" reaches it.
    """
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pcdance" / kind


def prune_least_recent(folder, max_bytes: int, pattern: str = "*.npz") -> list[Path]:
    """Delete the least recently used files (by modification time) in ``folder`` until they fit in ``max_bytes``.

    A cache touches a file it reads (``os.utime``), so the time is the last use. Returns what was deleted.
    """
    files = []
    for path in Path(folder).glob(pattern):
        with contextlib.suppress(OSError):
            files.append((path.stat().st_mtime_ns, path.stat().st_size, path))
    files.sort()
    total = sum(size for _, size, _ in files)
    dropped = []
    for _, size, path in files:
        if total <= max_bytes:
            break
        with contextlib.suppress(OSError):
            path.unlink()
            dropped.append(path)
            total -= size
    return dropped
