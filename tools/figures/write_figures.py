# SPDX-License-Identifier: GPL-3.0-or-later
"""`make figures`: run the tools that measure the marked figures and write each between its markers.

    python -m tools.figures.write_figures [--run [NAME ...]] [--check]

Without ``--run``, every marked figure is written again from the record its tool left in
``tools/figures/measured/`` (quick: no measuring). ``--run`` first runs the named figures' tools
(all of them when no name is given, but those make train measures with the model they describe;
``registry.FIGURES`` lists each command and what it needs),
keeping each record with its command and date. ``--check`` writes nothing and lists every figure
whose text is not what its record renders to (a hand edit, or a record or renderer that changed
without the text being written again); it exits 1 if there is one.
"""

import argparse
import datetime
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from pcdance_addon.files import write_text_atomic
from tools.data.shared_data import REPO
from tools.figures.markers import MarkerError, block_text, marked_blocks, replace_block
from tools.figures.measurements import MEASURED, read_measurement, write_measurement
from tools.figures.registry import FIGURES, Figure, figure_named


def measure(figure: Figure, records: Path = MEASURED, python: str = sys.executable) -> dict:
    """Run ``figure``'s tool with ``--record`` and keep its record (command, date, measurements) in
    ``records``; a tool that fails leaves the record it had."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "measured.json"
        argv = [python, *figure.command[1:], "--record", str(out)]
        print(f"{figure.name}: {shlex.join(figure.command)}", flush=True)
        done = subprocess.run(argv, cwd=REPO, env=os.environ | {"PYTHONPATH": str(REPO)})
        if done.returncode != 0 or not out.exists():
            raise RuntimeError(f"{figure.name}: '{shlex.join(figure.command)}' failed (exit {done.returncode})")
        data = read_measurement(out)
    return keep_record(figure, data, records)


def keep_record(figure: Figure, data: dict, records: Path = MEASURED) -> dict:
    """Keep ``data``, measured today by ``figure``'s tool, as its record in ``records``: also for a
    tool that measures a figure as part of a larger job (make train writes the style card)."""
    record = {
        "figure": figure.name,
        "command": shlex.join(figure.command),
        "date": datetime.date.today().isoformat(),
        "data": data,
    }
    write_measurement(records / f"{figure.name}.json", record)
    return record


def rendered(figure: Figure, records: Path | None = None) -> str:
    """The text ``figure``'s record renders to (``records``: another folder of records, for tests)."""
    path = (records or MEASURED) / f"{figure.name}.json"
    if not path.exists():
        raise FileNotFoundError(f"{figure.name}: no record at {path}: run 'make figures' (or --run {figure.name})")
    return figure.render(read_measurement(path))


def stale_figures(root: Path = REPO, records: Path | None = None, figures=FIGURES) -> list[str]:
    """Every problem with the marked figures under ``root``: a registered figure without markers or
    record, a marker no figure is registered for, and a figure whose text differs from its record's
    rendering. Empty when every figure is as `make figures` writes it."""
    problems = []
    documents = sorted({f.document for f in figures})
    names = {f.name for f in figures}
    for document in documents:
        try:
            blocks = marked_blocks((root / document).read_text(), document)
        except MarkerError as exc:
            problems.append(str(exc))
            continue
        problems += [f"{document}: figure '{n}' is marked but no tool writes it" for n in blocks if n not in names]
        for figure in (f for f in figures if f.document == document):
            if figure.name not in blocks:
                problems.append(f"{document}: figure '{figure.name}' has no markers")
                continue
            try:
                expected = block_text(rendered(figure, records))
            except FileNotFoundError as exc:
                problems.append(str(exc))
                continue
            if blocks[figure.name] != expected:
                problems.append(
                    f"{document}: figure '{figure.name}' is not what its record renders to "
                    "(edited by hand, or measured again without being written): run 'python -m "
                    "tools.figures.write_figures'"
                )
    return problems


def write_all(root: Path = REPO, records: Path | None = None, figures=FIGURES) -> list[str]:
    """Write every figure between its markers from its record (in ``records``, default the kept
    ones); returns the documents changed."""
    changed = []
    for document in sorted({f.document for f in figures}):
        path = root / document
        text = before = path.read_text()
        for figure in (f for f in figures if f.document == document):
            text = replace_block(text, figure.name, rendered(figure, records), document)
        if text != before:
            write_text_atomic(path, text)
            changed.append(document)
    return changed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", nargs="*", metavar="NAME", help="measure these figures first (none named: all)")
    parser.add_argument("--check", action="store_true", help="write nothing; list the figures that are stale")
    args = parser.parse_args(argv)
    if args.check:
        problems = stale_figures()
        for problem in problems:
            print(problem, file=sys.stderr)
        print(f"{len(FIGURES)} figures, {len(problems)} stale")
        return 1 if problems else 0
    try:
        named = [figure_named(n) for n in args.run or []]
        chosen = [f for f in FIGURES if not f.by_make_train] if args.run == [] else named
        for figure in chosen:
            if figure.by_make_train:
                raise ValueError(f"{figure.name}: measured by make train, with the model it describes")
            measure(figure)
        changed = write_all()
    except (ValueError, RuntimeError, FileNotFoundError, MarkerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {', '.join(changed) if changed else 'nothing (every figure was up to date)'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
