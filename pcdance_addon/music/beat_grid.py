# SPDX-License-Identifier: GPL-3.0-or-later
"""The Beat Grid setting: the tracker's beats as they are, or moved the way a tracker most often
errs, so an animator who hears the dance on the wrong beat can put it right without other beats.

A tracker that hears a song wrongly is almost always wrong by a simple ratio: on the off-beats
(BeatNet on foxrun: every beat half-way between madmom's and essentia's), or at double or half the
tempo (speeditup: 200 bpm against madmom's 100). The beat markers Generate puts on the timeline
show which. The choices here move the beats only; when the dance steps is still beat sync's (the
warp matches the dance's motion beats to these beats).

No numpy at import, so the settings and the panels can read the choices freely.
"""

import math

from ..errors import SettingError

AS_TRACKED = "as-tracked"
# The choices, each with the panel's label and what it does.
BEAT_GRIDS = {
    AS_TRACKED: ("As Tracked", "the beat tracker's beats"),
    "half-beat-later": ("Half a Beat Later", "every beat moved half-way to the next: the tracker heard the off-beats"),
    "double": ("Double Time", "a beat half-way between every two: the tracker heard half the tempo"),
    "half": ("Half Time", "every other beat, from the first: the tracker heard double the tempo"),
    "half-other": ("Half Time, Other Beats", "every other beat, from the second"),
}

# How each grid changes the tempo (the panel shows the tempo the dance steps to before generating).
TEMPO_FACTOR = {"double": 2.0, "half": 0.5, "half-other": 0.5}


def check_beat_grid(grid: str) -> None:
    """Raise SettingError unless ``grid`` is one of BEAT_GRIDS."""
    if grid not in BEAT_GRIDS:
        raise SettingError("beat_grid", f"'{grid}' is not one of {', '.join(BEAT_GRIDS)}")


def describe_grid(grid: str, beats, tempo_bpm: float) -> str:
    """The report's words for a dance on ``grid``: what was done to the beats, and what that gave."""
    label, what = BEAT_GRIDS[grid]
    tempo = f"{tempo_bpm:.0f} bpm" if math.isfinite(tempo_bpm) else "no tempo"  # NaN: fewer than 2 beats
    return f"Beat Grid {label} ({what}): {len(beats)} beats, {tempo}"


def regrid(beats, grid: str, duration: float):
    """``beats`` (seconds, ascending) on ``grid``, all within [0, ``duration``). With fewer than two
    beats there is no beat period to move by, so they come back as they are."""
    import numpy as np  # here, not at import: see the module's docstring

    check_beat_grid(grid)
    beats = np.asarray(beats, dtype=np.float64)
    if grid == AS_TRACKED or len(beats) < 2:
        return beats.copy()
    if grid == "half":
        return beats[0::2].copy()
    if grid == "half-other":
        return beats[1::2].copy()
    # Half-way points, one half-period past the last beat too (the period of the last interval),
    # where the song still runs.
    halfway = np.r_[(beats[:-1] + beats[1:]) / 2, beats[-1] + (beats[-1] - beats[-2]) / 2]
    halfway = halfway[halfway < duration]
    if grid == "half-beat-later":
        return halfway
    return np.sort(np.r_[beats, halfway])  # double
