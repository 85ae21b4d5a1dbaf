# SPDX-License-Identifier: GPL-3.0-or-later
"""Named weight presets: the shipped defaults, and settings chosen on the validation split.

Every preset says where its values come from. "default" is the paper's weights (section 5.1) with
PC-Dance's own untuned terms beside them (tempo, energy, song-wide repeats, mirror images). A
tuned preset is chosen by a tool on the validation split of Dance with Melody's training dances,
never on the test split; its evidence is in the README. "on-the-beat" was so chosen, and lost that
standing when the tool's rule became paired (its label says so).
"varied" is not tuned: it makes eq. 15's window the whole song. "paper" switches PC-Dance's own
search terms off, for comparison.
"""

from dataclasses import replace

from ..errors import SettingError
from .settings import SynthesisSettings

PRESETS = {
    "default": {
        "label": "Default (the paper's weights)",
        "about": (
            "The paper's weights (section 5.1), with PC-Dance's own terms beside them, none tuned: beat sync's "
            "Tempo Fit 10, Energy Fit 10, a song-wide repeat count of 1 and a mirror image counted as its clip"
        ),
        "cost": {},
        "search": {},
    },
    "on-the-beat": {
        "label": "On the Beat (not validated)",
        "about": (
            "Tempo Fit 100, for more steps on the beat at the cost of more foot sliding. python -m "
            "tools.train.choose_tempo_weight picked it on the validation split on 2026-12-15, by a rule that "
            "compared each weight's figure with the far end of Beat Sync off's interval. By its paired rule "
            "(2026-12-22) no weight, this one included, is shown no worse than Beat Sync off on those 6 songs: "
            "it has the highest beat-rule BAS there and the most foot sliding (README, On the beat)"
        ),
        "cost": {"tempo": 100.0},
        "search": {},
    },
    "varied": {
        "label": "Varied (the whole song as the window)",
        "about": (
            "Eq. 15's window is the whole song, not the last 8 units: with the song-wide count, every earlier "
            "use of a unit or its mirror image costs two repeats wherever it was, so a unit comes back only "
            "where nothing else fits. Not tuned. Still more distinct units than the default, at the cost of "
            "more cuts between clips (README, Variety)"
        ),
        "cost": {},
        "search": {"window": 0},
    },
    "paper": {
        "label": "Paper's Terms Only",
        "about": (
            "The paper's eq. 17 alone where PC-Dance adds to it: no energy fit, the repetition window of 8 "
            "units without the song-wide count, a mirror image a unit of its own (beat sync's tempo fit "
            "stays, since beat sync is on). The dance before 2026-12-20: it loops and moves at half its "
            "material's energy (README, Variety)"
        ),
        "cost": {"energy": 0.0},
        "search": {"song_repeat": 0.0, "mirror_repeat": 0.0},
    },
}


def preset_settings(name: str, settings: SynthesisSettings | None = None) -> SynthesisSettings:
    """``settings`` (default: the defaults) with the weights of preset ``name``."""
    if name not in PRESETS:
        raise SettingError("preset", f"'{name}' is not a preset (choose from {', '.join(PRESETS)})")
    base = settings or SynthesisSettings()
    preset = PRESETS[name]
    return replace(base, cost=replace(base.cost, **preset["cost"]), search=replace(base.search, **preset["search"]))
