# SPDX-License-Identifier: GPL-3.0-or-later
"""Every setting of the synthesis, defined once: each field's default, its bounds and where it comes from.

The Blender properties (``ui/properties.py``) and both command lines (``pcdance_addon/command_line.py``)
take their defaults and limits from here, and ``SynthesisSettings.check`` refuses what is outside
them, by name. This module imports neither bpy nor numba, so the panels can read it at registration.
"""

import math
from dataclasses import dataclass, field, fields

from ..errors import SettingError
from ..music.beat_grid import AS_TRACKED, check_beat_grid
from ..music.trackers import DEFAULT_TRACKER, check_tracker
from .style_choice import FROM_MUSIC, check_style_choice

# Eq. 2's delta, the paper's (its section 5.1): the largest transition gap (cm) that makes an edge.
DELTA = 20.0
# The warp plays the dance between 1/RATE_LIMIT and RATE_LIMIT times as fast as recorded: sqrt(2),
# the narrowest limit with no tempo a unit's pulse cannot reach (beat_sync.py), not tuned.
RATE_LIMIT = math.sqrt(2.0)
# Frames on each side of a cut that its jump is spread over (compose.py). 10 (1/3 s) is the
# narrowest of 4, 6, 8, 10 and 12 at which the jerk around cuts was at most the jerk elsewhere on
# every Dance with Melody validation song (tools/data/split.json; the 7 songs check_variety runs on were
# not used): 420 to 317 against 447 to 350 m/s^3 at 10, 444 against 435 at 8 on one song.
BLEND_FRAMES = 10
# Blender keeps a FloatProperty in 32 bits, so a limit the panel allows may arrive just outside the
# core's (the speed range's 1.05 is 1.0499999523): the range checks let that rounding through.
FLOAT32_SLACK = 1e-6


@dataclass
class CostWeights:
    """lambda1, lambda2 (eq. 12), lambda5, lambda8, lambda9 (eq. 17) and beta (eq. 16): the paper's
    values (its section 5.1), on terms divided by their spread (see costs.py)."""

    lambda1: float = 1.0  # style distance (paper: 1)
    lambda2: float = 10.0  # rhythm distance (paper: 10)
    lambda5: float = 1.0  # consistency (paper: 1)
    lambda8: float = 10.0  # limb stretch (paper: 10)
    lambda9: float = 100.0  # anchor pose (paper: 100)
    beta: float = 100.0  # stretch scale (eq. 16; paper: 100; cancels once the term's spread is taken out)
    # Beyond the paper (PC-Dance's own): beat sync's tempo compatibility (beat_sync.tempo_cost, 1 at
    # the warp's rate bound). 10 is the paper's rhythm weight lambda2: a unit at the rate bound costs
    # as much as one spread of rhythm distance. Not tuned; the README says what else was tried, where.
    tempo: float = 10.0
    # Beyond the paper (PC-Dance's own): the energy term (costs.energy), in spreads like the paper's
    # terms. 10 is the paper's rhythm weight lambda2 again: one spread of intensity mismatch costs as
    # much as one spread of rhythm distance. Not tuned; the README gives what it does.
    energy: float = 10.0


@dataclass
class SearchWeights:
    """The weights of eq. 17 that the search applies: the paper's values (its section 5.1), except
    the window p, which the paper does not give, and mirror_repeat and song_repeat, which are
    PC-Dance's own. The synthesis hands the search gaps and travel divided by their spread (see
    costs.py)."""

    lambda3: float = 1.0  # carry of the accumulated cost (paper: 1)
    lambda4: float = 2.0  # transition gap (paper: 2)
    lambda6: float = 10.0  # range of motion (paper: 10)
    lambda7: float = 1.0  # repetition (paper: 1)
    alpha: float = 100.0  # repetition count scale, eq. 15 (paper: 100)
    # p of eq. 15, in units: PC-Dance's own (16 s), the paper gives no value; 0: the whole song.
    window: int = 8
    # Beyond the paper: how much of a repeat it is to play a unit's mirror image (0: none, as in the
    # paper; 1, the default: the same as the unit itself, since a clip and its mirror are the same
    # material), where the database has mirrored clips.
    mirror_repeat: float = 1.0
    # Beyond the paper (PC-Dance's own): how much of a repeat each earlier use anywhere in the song is,
    # on top of the window's count (0: the paper's term alone). 1: an old repeat counts like one in
    # the window; not tuned.
    song_repeat: float = 1.0


@dataclass(frozen=True)
class Bound:
    """The values a setting may take, low to high inclusive, and the rule a refusal states."""

    low: float
    high: float = math.inf
    rule: str = ""
    whole: bool = False  # a whole number

    def allows(self, value) -> bool:
        """Whether ``value`` is within, up to a 32-bit float's rounding of either limit."""
        try:
            value = float(value)
        except (TypeError, ValueError):
            return False
        if math.isnan(value) or (self.whole and value != int(value)):
            return False
        # Whole numbers arrive exact (an IntProperty is 32-bit integer); only floats get the slack.
        slack_low = 0.0 if self.whole else FLOAT32_SLACK * max(abs(self.low), 1.0)
        slack_high = 0.0 if self.whole or not math.isfinite(self.high) else FLOAT32_SLACK * max(abs(self.high), 1.0)
        return self.low - slack_low <= value <= self.high + slack_high and math.isfinite(value)


WEIGHT = Bound(0.0, math.inf, "cost weights must be finite and zero or positive")
# Each bounded setting by its path in SynthesisSettings ("search.window" is settings.search.window).
# The panel's min and max are these; a limit the panel has and the core has not is a failure of
# tests/blender/test_generate_operator.py.
BOUNDS = {
    "theta": Bound(-1.0, 1.0, "is a cosine similarity, between -1 and 1"),
    "general_fraction": Bound(0.0, 1.0, "must be between 0 and 1"),
    "delta": Bound(0.1, math.inf, "cm: the transition threshold must be at least 0.1 cm"),
    "variation": Bound(0.0, 2.0, "must be between 0 and 2"),
    "rate_limit": Bound(1.05, 2.0, "beat sync's speed range must be between 1.05 and 2 (default 1.41)"),
    "blend_frames": Bound(0, 30, "cut smoothing is 0 to 30 frames", whole=True),
    "anchor_blend_frames": Bound(0, 120, "an anchor's blend is 0 to 120 frames", whole=True),
    "seed": Bound(0, 2**31 - 1, "must be a whole number, 0 (the best dance) or more", whole=True),
    "alternative": Bound(0, 16, "is 0 (the best path) to 16", whole=True),
    "cost.lambda1": WEIGHT,
    "cost.lambda2": WEIGHT,
    "cost.lambda5": WEIGHT,
    "cost.lambda8": WEIGHT,
    "cost.lambda9": WEIGHT,
    "cost.beta": WEIGHT,
    "cost.tempo": WEIGHT,
    "cost.energy": WEIGHT,
    "search.lambda3": Bound(0.0, 1.0, "carries 0 to 1 of the cost so far"),
    "search.lambda4": WEIGHT,
    "search.lambda6": WEIGHT,
    "search.lambda7": WEIGHT,
    "search.alpha": WEIGHT,
    "search.window": Bound(
        0, 64, "the repetition window is a whole number of units from 1 to 64 (0: the whole song)", whole=True
    ),
    "search.mirror_repeat": Bound(0.0, 1.0, "a mirror image counts as 0 to 1 of a repeat"),
    "search.song_repeat": WEIGHT,
}
# How a refusal names a setting where its field name alone would not tell the user which it is.
SHOWN_AS = {"rate_limit": "speed range (rate_limit)"}


@dataclass
class SynthesisSettings:
    """Every knob of the synthesis; the defaults are the paper's where it gives one."""

    theta: float = 0.95  # eq. 10: how close to the song a unit must be to stay in the graph (paper: 0.95)
    general_fraction: float = 0.1  # share of well-connected units always kept (I^0; paper: 10 %)
    delta: float = DELTA  # eq. 2: the largest transition gap (cm) that makes an edge (paper: 20)
    cost: CostWeights = field(default_factory=CostWeights)
    search: SearchWeights = field(default_factory=SearchWeights)
    blend_frames: int = BLEND_FRAMES  # chosen on the validation songs (above)
    anchor_blend_frames: int = 8  # PC-Dance's own, not tuned: about a quarter second each side
    # Beyond the paper: seed 0 is the best dance; another seed a variation near it (variation.py).
    seed: int = 0
    # Noise on the search's costs, in their spread; 0 to 2. 0.25 kept seeds 1-10 within -1.7 to +3.8 % of
    # the best cost on the demo song, 9 of them more than 10 cm of mean joint distance from it (0.5: up
    # to +10.8 %; 0.25 was chosen over 0.5 on that song, which is not one of the evaluation's).
    variation: float = 0.25
    # Beyond the paper (PC-Dance's own, on by default): time-warp the dance so its motion beats land on
    # the song's beats (beat_sync.py). Off gives the paper's plain 2-s units.
    beat_sync: bool = True
    rate_limit: float = RATE_LIMIT  # beat sync's speed range (above)
    alternative: int = 0  # 0: the best path; n: the n-th distinct alternative to it
    # Which beat tracker times the dance (music/trackers.py); BeatNet's is licence-clean.
    beat_tracker: str = DEFAULT_TRACKER
    # Beyond the paper: the tracker's beats as they are (the default), or moved half a beat, to
    # double or to half time (music/beat_grid.py), for a song the tracker hears wrongly.
    beat_grid: str = AS_TRACKED
    # Sources the dance may not use, by tag or name (formats/source_tags.py). The novelty clips (the
    # Macarena, the chicken dance) by default: they filled half of a 5-minute dance (issue "A dance,
    # not a loop"); () keeps every source.
    leave_out: tuple[str, ...] = ("novelty",)
    # Beyond the paper (PC-Dance's own, on by default): hold planted feet where they landed
    # (motion/foot_lock.py), after beat sync and before the anchors, on the canonical skeleton.
    foot_lock: bool = True
    # Beyond the paper: the style the dance is searched for. "music" (the default) is the paper's:
    # the song's own style embeddings. A style name moves them onto that style's centre
    # (song_style.styled_music), for a song the classifier gets wrong or a dance in another style.
    style: str = FROM_MUSIC

    def check(self) -> None:
        """Raise SettingError naming the first setting that cannot work."""
        for path, bound in BOUNDS.items():
            value = setting_value(self, path)
            if not bound.allows(value):
                name = path.rpartition(".")[2]
                raise SettingError(SHOWN_AS.get(name, name), f"{value}: {bound.rule}")
        check_tracker(self.beat_tracker)
        check_beat_grid(self.beat_grid)
        check_style_choice(self.style)


def setting_value(settings: SynthesisSettings, path: str):
    """The value at ``path`` ("variation", "search.window") of ``settings``."""
    value = settings
    for part in path.split("."):
        value = getattr(value, part)
    return value


def default_of(path: str):
    """The default at ``path`` ("variation", "search.window"), for a property or an option built on it."""
    return setting_value(SynthesisSettings(), path)


def setting_paths() -> list[str]:
    """Every field of SynthesisSettings by its path, the weights' fields inside their groups."""
    paths = []
    for f in fields(SynthesisSettings):
        group = getattr(SynthesisSettings(), f.name)
        if isinstance(group, CostWeights | SearchWeights):
            paths += [f"{f.name}.{g.name}" for g in fields(group)]
        else:
            paths.append(f.name)
    return paths
