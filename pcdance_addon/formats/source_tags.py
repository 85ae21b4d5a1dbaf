# SPDX-License-Identifier: GPL-3.0-or-later
"""What kind of dance each source of a motion database is: tags, for choosing the sources a dance
may use.

A source dict may carry its own ``tags`` (a list of words). The default database's sources are CMU
clips with a ``style`` per subject (``tools/build/build_default_db.py``), which CMU's descriptions of the
takes, kept in each source, bear out: "dance - expressive arms, pirouette" and the like (ballet and
modern), "dancing bear (human subject)" (animal), "russian dance" (folk), "Macarena Dance" and
"chicken dance (2 subjects - subject A)" (novelty); the salsa takes are subjects 60 and 61.
``STYLE_TAGS`` turns those styles into tags, so a database built before tags existed has them too.
A source with neither gets its style, or "untagged".
"""

from ..errors import SettingError
from ..motion.mirror import clip_name

STYLE_TAGS = {
    "salsa": ("salsa",),
    "ballet/modern": ("ballet", "modern"),
    "animal-imitation dance": ("animal",),
    "russian dance": ("folk",),
    "macarena": ("novelty",),
    "chicken dance": ("novelty",),
}


def source_tags(source: dict) -> tuple[str, ...]:
    """The tags of one database source: its own, else those of its style, else its style or "untagged"."""
    if source.get("tags"):
        return tuple(str(t).lower() for t in source["tags"])
    style = str(source.get("style") or "").lower()
    return STYLE_TAGS.get(style, (style,) if style else ("untagged",))


# The tags the default database's styles give (the default filter names one of them): a database
# without any source of such a kind has nothing of it to leave out, which is not a mistake.
KNOWN_TAGS = frozenset(tag for tags in STYLE_TAGS.values() for tag in tags)


def excluded_sources(sources: list, leave_out) -> list[bool]:
    """Per source, whether ``leave_out`` (tags or source names, any case) leaves it out; SettingError
    naming a word that matches no source and is not one of ``KNOWN_TAGS`` (a typo, or a name from
    another database), and when nothing would be left."""
    words = [w.strip().lower() for w in leave_out if w.strip()]
    if not words:
        return [False] * len(sources)
    # A word names a source by one of its tags or by its clip's name (a mirror image goes with its clip).
    names = [(source_tags(s), clip_name(str(s.get("name", ""))).lower()) for s in sources]
    matches = [[word in tags or word == clip for tags, clip in names] for word in words]
    for word, hits in zip(words, matches, strict=True):
        if not any(hits) and word not in KNOWN_TAGS:
            known = sorted({t for tags, _ in names for t in tags})
            raise SettingError("leave out sources", f"'{word}' matches no source (the tags here: {', '.join(known)})")
    out = [any(column) for column in zip(*matches, strict=True)]
    if all(out):
        raise SettingError("leave out sources", f"leaving out {', '.join(words)} leaves no source to dance from")
    return out
