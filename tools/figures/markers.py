# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures marked in a Markdown file: the text between ``<!-- figure: NAME -->`` and
``<!-- /figure: NAME -->``, each written by a tool (HTML comments, so GitHub shows nothing of them)."""

import re

OPEN = "<!-- figure: {name} -->"
CLOSE = "<!-- /figure: {name} -->"
_MARK = re.compile(r"<!-- (/?)figure: ([\w.-]+) -->")


class MarkerError(ValueError):
    """A document whose markers do not pair up: the message names the document and the marker."""


def marked_blocks(text: str, document: str = "the document") -> dict[str, str]:
    """{name: the text between its two markers} for every marked figure in ``text``.

    Raises MarkerError for a marker opened twice, closed without being opened, or left open."""
    blocks, open_at = {}, {}
    for match in _MARK.finditer(text):
        closing, name = match.group(1) == "/", match.group(2)
        if not closing:
            if name in open_at or name in blocks:
                raise MarkerError(f"{document}: figure '{name}' is marked twice")
            open_at[name] = match.end()
        elif name not in open_at:
            raise MarkerError(f"{document}: figure '{name}' is closed but never opened")
        else:
            blocks[name] = text[open_at.pop(name) : match.start()]
    if open_at:
        raise MarkerError(f"{document}: figure '{next(iter(open_at))}' is opened but never closed")
    return blocks


def block_text(body: str) -> str:
    """How a figure's body stands between its markers: on lines of its own."""
    return "\n" + body.strip("\n") + "\n"


def marked(name: str, body: str) -> str:
    """The figure ``name`` with its markers: what a tool writes where it makes the whole document."""
    return OPEN.format(name=name) + block_text(body) + CLOSE.format(name=name)


def replace_block(text: str, name: str, body: str, document: str = "the document") -> str:
    """``text`` with the figure ``name``'s marked text replaced by ``body``."""
    if name not in marked_blocks(text, document):
        raise MarkerError(f"{document}: figure '{name}' has no markers (add {OPEN.format(name=name)} and its end)")
    start = text.index(OPEN.format(name=name)) + len(OPEN.format(name=name))
    end = text.index(CLOSE.format(name=name))
    return text[:start] + block_text(body) + text[end:]
