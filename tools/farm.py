# SPDX-License-Identifier: GPL-3.0-or-later
"""Many songs on many machines: one batch-mode task per manifest row, on a Dask cluster.

    python -m tools.farm MANIFEST.csv [--scheduler ADDRESS] [--workers N] [--logs DIR]

The manifest is CSV with a header row and the columns
- ``song``: the music;
- ``scene``: a .blend to open (its armature dances), or empty for a new PC-Dance dancer;
- ``seed``: 0 or empty for the best dance, another number for a variation;
- ``outputs``: the files to make, separated by ``;``, each by its suffix: ``.blend`` (the scene),
  ``.bvh``, ``.mp4`` (a render with the song) and ``.png`` (a contact sheet);
- optional, ``crowd``: a number of dancers (2 or more) for a crowd, as batch mode's ``--crowd`` (a
  ``.bvh`` output ``x.bvh`` is then one file per dancer, ``x_1.bvh``, ``x_2.bvh``, ...); empty for one;
- optional, ``unison``: with ``crowd``, unison ranges in song seconds, ``START-END`` separated by ``;``.
- optional, ``style``: the dance style to search for, as batch mode's ``--style`` (cha-cha, rumba,
  tango or waltz); empty or ``music`` for the style the music sounds like.
- optional, ``beat_grid``: the beats the dance steps on, as batch mode's ``--beat-grid`` (for a song
  whose tracked beats are off: half-beat-later, double, half, half-other); empty for as-tracked.
Relative paths are relative to the manifest's folder: on several machines, put the manifest, songs
and outputs on storage they all see.

Each row runs the same code as batch mode, ``python -m batch``, in a fresh process with bpy (the
interpreter the Dask worker runs), and writes its outputs atomically. A row whose outputs all exist
and were made with the same settings and inputs is skipped, so an interrupted farm resumes where it
stopped: each made row leaves ``.<first output>.farm-key`` beside it, a hash of its arguments, the content of
its song and scene, the add-on's version and the shipped models (``row_key``).
A failed row does not stop the others; each row's output goes to its own log file (``--logs``,
default ``farm-logs`` beside the manifest), and the end report lists every failure with its error.

The scheduler is ``--scheduler``, else ``DASK_SCHEDULER_ADDRESS``; with neither, a ``LocalCluster``
of ``--workers`` processes (one thread each) starts on this machine. The exit code is 0 when every
row is done or skipped, 2 when a row failed or the manifest cannot be used.
"""

import argparse
import csv
import os
import subprocess
import sys
import time
from pathlib import Path

from pcdance_addon.command_line import dancer_bvh_path, parse_unison_range
from pcdance_addon.music.beat_grid import AS_TRACKED, BEAT_GRIDS
from pcdance_addon.synthesis.style_choice import FROM_MUSIC, STYLE_CHOICES

REPO = Path(__file__).resolve().parents[1]
COLUMNS = ("song", "scene", "seed", "outputs")
OUTPUT_FLAGS = {".blend": "--out", ".bvh": "--bvh", ".mp4": "--render", ".png": "--preview"}
ROW_TIMEOUT_SECONDS = 3 * 3600


class ManifestError(Exception):
    """The manifest cannot be used; the message names the file, the row and the column."""


def read_manifest(path) -> list[dict]:
    """The rows of the manifest at ``path`` with absolute paths; raises ManifestError naming what is wrong."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ManifestError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    reader = csv.DictReader(text.splitlines())
    missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise ManifestError(f"{path}: lacks the column(s) {', '.join(missing)} (needs {', '.join(COLUMNS)})")
    base = path.resolve().parent
    rows = []
    for k, raw in enumerate(reader, start=2):  # line 1 is the header
        where = f"{path}, line {k}"
        song, scene, seed = (raw["song"] or "").strip(), (raw["scene"] or "").strip(), (raw["seed"] or "").strip()
        outputs = [o.strip() for o in (raw["outputs"] or "").split(";") if o.strip()]
        if not song:
            raise ManifestError(f"{where}: 'song' is empty")
        if not outputs:
            raise ManifestError(f"{where}: 'outputs' is empty (files ending in {', '.join(OUTPUT_FLAGS)})")
        bad = [o for o in outputs if Path(o).suffix.lower() not in OUTPUT_FLAGS]
        if bad:
            raise ManifestError(f"{where}: output {bad[0]} is not one of {', '.join(OUTPUT_FLAGS)}")
        if seed and not (seed.isdigit()):
            raise ManifestError(f"{where}: 'seed' {seed!r} is not a whole number, 0 or more")
        crowd, unison = _crowd_columns(raw, where)
        style = (raw.get("style") or "").strip() or FROM_MUSIC
        if style not in STYLE_CHOICES:
            raise ManifestError(f"{where}: 'style' {style!r} is not one of {', '.join(STYLE_CHOICES)} (empty: music)")
        grid = (raw.get("beat_grid") or "").strip() or AS_TRACKED
        if grid not in BEAT_GRIDS:
            raise ManifestError(
                f"{where}: 'beat_grid' {grid!r} is not one of {', '.join(BEAT_GRIDS)} (empty: {AS_TRACKED})"
            )
        rows.append(
            {
                "line": k,
                "song": str(base / song),
                "scene": str(base / scene) if scene else "",
                "seed": int(seed or 0),
                "outputs": [str(base / o) for o in outputs],
                "crowd": crowd,
                "unison": unison,
                "style": style,
                "beat_grid": grid,
            }
        )
    return rows


def _crowd_columns(raw: dict, where: str) -> tuple[int, list[str]]:
    """A row's optional crowd size (0 for one dancer) and unison ranges; ManifestError naming a bad one."""
    crowd = (raw.get("crowd") or "").strip()
    unison = [u.strip() for u in (raw.get("unison") or "").split(";") if u.strip()]
    if crowd and not (crowd.isdigit() and int(crowd) >= 2):
        raise ManifestError(f"{where}: 'crowd' {crowd!r} is not a number of dancers, 2 or more (empty for one)")
    if unison and not crowd:
        raise ManifestError(f"{where}: 'unison' needs a crowd: give 'crowd' too")
    for text in unison:
        try:
            parse_unison_range(text)  # batch mode's own reading of the range, so both refuse the same
        except argparse.ArgumentTypeError as exc:
            raise ManifestError(f"{where}: 'unison' {exc}") from None
    return int(crowd or 0), unison


def output_files(row: dict) -> list[str]:
    """The files a row writes: its outputs, a crowd's BVH as one file per dancer (x_1.bvh, ...)."""
    files = []
    for out in row["outputs"]:
        path = Path(out)
        if row.get("crowd") and path.suffix.lower() == ".bvh":
            files += [str(dancer_bvh_path(path, k, row["crowd"])) for k in range(row["crowd"])]
        else:
            files.append(out)
    return files


def up_to_date(row: dict) -> bool:
    """True when every output exists and the row's key (``row_key``) is the one stamped when they were
    made: a changed seed, crowd, unison range, output list, song, scene, add-on version or shipped
    model makes the row again, a song merely touched does not."""
    try:
        if not all(Path(o).is_file() for o in output_files(row)):
            return False
        return stamp_path(row).read_text(encoding="utf-8").strip() == row_key(row)
    except OSError:
        return False


def stamp_path(row: dict) -> Path:
    """Where a row's key is kept once its outputs are made: a hidden file beside its first output."""
    first = Path(row["outputs"][0])
    return first.with_name(f".{first.name}.farm-key")


def row_key(row: dict) -> str:
    """A hash of everything that changes a row's outputs: its batch-mode arguments (seed, crowd, unison
    ranges, style, beat grid, outputs), the content of its song and scene, the add-on's version and the shipped models
    (encoders, beat tracker, motion database)."""
    import hashlib
    import json

    from pcdance_addon import MODELS_DIR, __version__

    digest = hashlib.sha256()
    digest.update(json.dumps([__version__, batch_command(row)[1:]]).encode())
    for path in (row["song"], row["scene"]):
        digest.update(_content_hash(path) if path else b"-")
    for path in sorted(Path(MODELS_DIR).iterdir()):
        digest.update(path.name.encode() + _content_hash(str(path)))
    return digest.hexdigest()


_hashes: dict = {}


def _content_hash(path: str) -> bytes:
    """SHA-256 of a file's bytes, kept per process by path, size and modification time (the 29 MB
    database is read once, not once per row)."""
    import hashlib

    stat = Path(path).stat()
    key = (path, stat.st_size, stat.st_mtime_ns)
    if key not in _hashes:
        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        _hashes[key] = digest.digest()
    return _hashes[key]


def batch_command(row: dict) -> list[str]:
    """The batch-mode command line of a row."""
    cmd = [sys.executable, "-m", "batch", "--audio", row["song"], "--seed", str(row["seed"])]
    if row["scene"]:
        cmd += ["--blend", row["scene"]]
    if row.get("crowd"):
        cmd += ["--crowd", str(row["crowd"])]
        for text in row.get("unison", []):
            cmd += ["--unison", text]
    if row.get("style", FROM_MUSIC) != FROM_MUSIC:
        cmd += ["--style", row["style"]]
    if row.get("beat_grid", AS_TRACKED) != AS_TRACKED:
        cmd += ["--beat-grid", row["beat_grid"]]
    for out in row["outputs"]:
        cmd += [OUTPUT_FLAGS[Path(out).suffix.lower()], out]
    return cmd


def run_row(row: dict, log_dir: str) -> dict:
    """One row, on a worker: skipped when up to date, else batch mode in a fresh process. Never raises."""
    log = Path(log_dir) / f"line-{row['line']}.log"
    if up_to_date(row):
        return {"line": row["line"], "status": "skipped", "log": "", "error": ""}
    started = time.perf_counter()
    try:
        log.parent.mkdir(parents=True, exist_ok=True)
        with open(log, "w", encoding="utf-8") as handle:
            handle.write(" ".join(batch_command(row)) + "\n")
            handle.flush()
            done = subprocess.run(
                batch_command(row), cwd=REPO, stdout=handle, stderr=subprocess.STDOUT, timeout=ROW_TIMEOUT_SECONDS
            )
        code = done.returncode
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"line": row["line"], "status": "failed", "log": str(log), "error": str(exc)}
    if code == 0:
        from pcdance_addon.files import atomic_write

        with atomic_write(stamp_path(row), "w") as handle:
            handle.write(row_key(row) + "\n")
        return {"line": row["line"], "status": "done", "log": str(log), "seconds": time.perf_counter() - started}
    errors = [line for line in log.read_text(encoding="utf-8", errors="replace").splitlines() if "error:" in line]
    return {"line": row["line"], "status": "failed", "log": str(log), "error": errors[-1] if errors else f"exit {code}"}


def run_farm(rows: list[dict], log_dir, scheduler: str | None = None, workers: int = 2, out=sys.stdout) -> list[dict]:
    """Submit every row to Dask and wait; prints progress and returns the rows' results in manifest order."""
    from dask.distributed import Client, LocalCluster, as_completed

    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    cluster = None if address else LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
    client = Client(address or cluster)
    try:
        # pure=False: a rerun is a new task, its row decides itself whether there is work left.
        futures = [client.submit(run_row, row, str(log_dir), pure=False, key=f"row-{row['line']}") for row in rows]
        results, counts = {}, {"done": 0, "skipped": 0, "failed": 0}
        for future in as_completed(futures):
            result = future.result()
            results[result["line"]] = result
            counts[result["status"]] += 1
            running = len(rows) - len(results)
            print(
                f"farm: line {result['line']} {result['status']}; {counts['done']} done, {counts['skipped']} "
                f"skipped, {counts['failed']} failed, {running} left",
                file=out,
                flush=True,
            )
        return [results[row["line"]] for row in rows]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("manifest", type=Path)
    parser.add_argument("--scheduler", help="a Dask scheduler's address (default: DASK_SCHEDULER_ADDRESS, else local)")
    parser.add_argument("--workers", type=int, default=2, help="processes of the local cluster (default 2)")
    parser.add_argument("--logs", type=Path, help="folder of the per-row logs (default: farm-logs beside the manifest)")
    args = parser.parse_args(argv)
    if args.workers < 1:
        print(f"error: --workers {args.workers}: needs at least 1", file=sys.stderr)
        return 2
    try:
        rows = read_manifest(args.manifest)
    except ManifestError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    log_dir = args.logs or args.manifest.resolve().parent / "farm-logs"
    results = run_farm(rows, log_dir, args.scheduler, args.workers)
    failed = [r for r in results if r["status"] == "failed"]
    print(f"farm: {len(results) - len(failed)} of {len(results)} rows done or up to date")
    for r in failed:
        print(f"  line {r['line']} failed: {r['error']} (log {r['log']})")
    return 2 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
