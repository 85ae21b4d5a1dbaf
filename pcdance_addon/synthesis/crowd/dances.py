# SPDX-License-Identifier: GPL-3.0-or-later
"""A crowd: one song, many dancers, each dancing something different, all from one analysis and graph.

The song is analysed, embedded and its motion graph loaded once (``generate.prepare``); each dancer
is one more search and composition with its own seed (PC-Dance's variation, see ``synthesize``),
which also pays, at every song unit, for the units the earlier dancers play there (``avoid``, scaled
by Variation like the seed's noise), so that each dancer looks for a dance of its own rather than
landing near one already taken. Dancer k takes the seed ``settings.seed + k``, so with seed 0 the
first dancer dances the best dance.
A dance that comes within ``MIN_DISTANCE_CM`` of an earlier dancer's, or lands on the song's beats
less well than ``BEAT_KEEP`` of the first dancer's dance (the add-on's own beat alignment: its
motion beats against its tracker's beats), is searched again with the next unused seed, up to
``SEED_TRIES`` candidates; of those, the best aligned one far enough from the others is kept (the
farthest one when none is far enough). The result says how far apart the closest two are.

Unison ranges (optional, song seconds): inside them every dancer dances the first dancer's dance,
each from its own place (``unison.py``); the distance between dancers is measured outside them and
the crossfades around them.

Formation (for dancers created here, as batch mode does): slots on a grid or an arc spaced so that no
two root trajectories come within ``CLEARANCE_M``, checked on the trajectories themselves.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from ...jobs import cancellable
from ...motion.beats import beat_alignment_score, motion_beats
from ...timing import TARGET_FPS
from ..anchors import pull_to_anchors
from ..generate import GeneratedDance, dance_for, prepare
from ..settings import SynthesisSettings
from .unison import BLEND_SECONDS, dance_in_unison, unison_mask, unison_ranges

MIN_DISTANCE_CM = 10.0  # the stated distance: any two dances of a crowd differ by more (mean joint distance)
# Candidates a dancer may try: a search budget, not a quality weight (a try costs one search and
# composition, and only a dancer that fails a criterion tries again). 6 sufficed for the fixture
# song's crowd of 5 until the encoders were retrained (2026-12-15); then its 4th dancer needed 16.
SEED_TRIES = 16
BEAT_KEEP = 0.9  # a dancer keeps at least this share of the first dancer's beat alignment
CLEARANCE_M = 0.6  # two dancers' roots never come closer than this (about a body's width plus a hand)


@dataclass
class Crowd:
    dances: list  # GeneratedDance per dancer
    seeds: list
    closest_cm: float  # the smallest mean joint distance between two dancers (inf for one dancer)
    db: object
    warnings: list = field(default_factory=list)
    tries: list = field(default_factory=list)  # searches (candidate seeds) each dancer took
    unison: list = field(default_factory=list)  # (start, end) song s where everyone dances dancer 1's dance

    @property
    def percent_above_best(self) -> list:
        """Each dancer's cost against the search's best dance, in percent (0 for the best dance)."""
        return [d.result.variation.get("percent_above_best", 0.0) for d in self.dances]


def mean_joint_distance_cm(a: np.ndarray, b: np.ndarray, compare: np.ndarray | None = None) -> float:
    """Mean distance (cm) between the same joints of two dances' positions [T, J, 3], frame by frame.

    Each dance is moved so that its root starts at the origin on the floor: two dancers doing the
    same thing in different places are the same dance. The shorter length is compared, and of it only
    the frames where ``compare`` (a mask, default all) is True: a crowd's unison ranges are left out.
    """
    n = min(len(a), len(b))
    a = a[:n] - a[0, 0] * np.array([1.0, 0.0, 1.0])
    b = b[:n] - b[0, 0] * np.array([1.0, 0.0, 1.0])
    distance = np.linalg.norm(a - b, axis=-1).mean(axis=1)
    if compare is not None:
        distance = distance[np.asarray(compare[:n], dtype=bool)]
    return 100.0 * float(distance.mean()) if len(distance) else 0.0


def generate_crowd(
    song,
    n_dancers: int,
    db_path=None,
    settings: SynthesisSettings | None = None,
    anchors=None,
    progress=None,
    cancel=None,
    cache_dir=None,
    unison=(),
) -> Crowd:
    """``n_dancers`` dances for ``song``. ``anchors``: one list for everyone, or a list of lists, one per dancer.
    ``unison``: (start, end) song seconds where everyone dances the first dancer's dance.

    ``progress(stage, fraction)`` reports the shared preparation, then "dancer k/n"; ``cancel()``
    stops it with Cancelled before anything is returned.
    """
    from ...errors import SettingError

    if n_dancers < 1:
        raise SettingError("dancers", f"{n_dancers}: a crowd needs at least one dancer")
    settings = settings or SynthesisSettings()
    settings.check()
    per_dancer = anchors if anchors and isinstance(anchors[0], list | tuple) else [list(anchors or [])] * n_dancers
    if len(per_dancer) != n_dancers:
        raise SettingError("anchors", f"{len(per_dancer)} anchor lists for {n_dancers} dancers")
    report = cancellable(progress, cancel)
    setup = prepare(song, db_path, settings.delta, report, cache_dir, settings.beat_tracker, settings.beat_grid)
    ranges, warnings = unison_ranges(unison, setup.analysis.duration)
    if ranges and unison_mask(ranges, int(setup.analysis.duration * TARGET_FPS), TARGET_FPS, blends=True).all():
        raise SettingError(
            "unison",
            "the unison ranges and their crossfades cover the whole song, so every dancer would dance "
            "dancer 1's dance: leave part of the song outside them",
        )
    _check_unison_anchors(ranges, per_dancer)
    if ranges and n_dancers == 1:
        warnings.append("unison needs two dancers or more: one dancer dances alone")
    dances, seeds, positions, tries = [], [], [], []
    compare = None
    next_spare = settings.seed + n_dancers
    reference = None  # the first dancer's beat alignment
    for k in range(n_dancers):
        seed = settings.seed + k

        def dancer_report(stage, fraction, k=k):
            report(f"dancer {k + 1}/{n_dancers}", (k + fraction) / n_dancers)

        candidates = []
        for _ in range(SEED_TRIES):
            avoid = [d.result.path for d in dances]
            dance = dance_for(setup, song, replace(settings, seed=seed), per_dancer[k], dancer_report, avoid)
            if ranges and dances:
                joined = dance_in_unison(dance.result.motion, dances[0].result.motion, ranges)
                # The blends around a range move the poses there, an anchor's among them: pull again.
                pull_to_anchors(joined, per_dancer[k], settings.anchor_blend_frames)
                dance = replace(dance, result=replace(dance.result, motion=joined))
            pos = dance.result.motion.positions()
            if ranges and compare is None:
                # The stated distance holds where each dances its own dance: not inside a range
                # nor in the crossfades around it, where dancers converge by design.
                compare = ~unison_mask(ranges, len(pos), dance.result.motion.fps, blends=True)
            nearest = min((mean_joint_distance_cm(pos, p, compare) for p in positions), default=np.inf)
            aligned = beat_alignment(dance, pos)
            candidates.append((nearest > MIN_DISTANCE_CM, aligned, nearest, seed, dance, pos))
            if nearest > MIN_DISTANCE_CM and (reference is None or aligned >= BEAT_KEEP * reference):
                break
            seed, next_spare = next_spare, next_spare + 1
        # Among the candidates far enough from the others, the best aligned; if none is, the farthest:
        # a near-copy of another dancer is the worse flaw in a crowd.
        far, aligned, nearest, seed, dance, pos = max(candidates, key=lambda c: (c[0], c[1] if c[0] else c[2]))
        if not far:
            warnings.append(f"dancer {k + 1} stays within {nearest:.1f} cm of another: raise Variation")
        elif reference is not None and aligned < BEAT_KEEP * reference:
            warnings.append(f"dancer {k + 1} is on fewer beats than the first ({aligned:.2f} against {reference:.2f})")
        reference = aligned if reference is None else reference
        dances.append(dance)
        seeds.append(seed)
        positions.append(pos)
        tries.append(len(candidates))
    closest = min(
        (mean_joint_distance_cm(positions[i], positions[j], compare) for i in range(n_dancers) for j in range(i)),
        default=float("inf"),
    )
    return Crowd(dances, seeds, closest, setup.db, warnings, tries, ranges)


def _check_unison_anchors(ranges, per_dancer) -> None:
    """Raise SettingError when a dancer other than the first has an anchor of its own inside a unison
    range or its crossfades: there it dances the first dancer's dance, so its pose could not be met.
    Shared anchors (the same for everyone) are the first dancer's and are met by all: inside a range
    the dancers copy the first dancer's pose, and a crossfade between two dances that both hold the
    same pose (up to heading, as anchors are) holds it too."""
    from ...errors import SettingError

    if not ranges or len(per_dancer) < 2:
        return

    def shared(anchor) -> bool:
        return any(
            abs(a.time - anchor.time) < 1e-6 and np.allclose(a.local_rot, anchor.local_rot, atol=1e-6)
            for a in per_dancer[0]
        )

    for k, anchors in enumerate(per_dancer[1:], start=2):
        for anchor in anchors:
            if shared(anchor):
                continue
            # The crossfades around a range move the pose too, so they count as inside it.
            inside = [r for r in ranges if r[0] - BLEND_SECONDS <= anchor.time < r[1] + BLEND_SECONDS]
            if inside:
                start, end = inside[0]
                raise SettingError(
                    "unison",
                    f"dancer {k}'s anchor {anchor.label or f'at {anchor.time:.2f} s'} falls inside the unison "
                    f"range {start:g} to {end:g} s or the {BLEND_SECONDS:g} s around it, where dancer {k} dances "
                    "dancer 1's dance: move the anchor or the range, or share the anchors",
                )


def beat_alignment(dance: GeneratedDance, positions: np.ndarray) -> float:
    """The add-on's own measure of a dance on the beat: BAS of its tracker's beats against the dance's
    motion beats (joint speed minima), over the dance's length."""
    motion = dance.result.motion
    beats = dance.analysis.beats[dance.analysis.beats < motion.duration]
    return beat_alignment_score(beats, motion_beats(positions, motion.fps))


def root_track(dance: GeneratedDance) -> np.ndarray:
    """The dance's root over the floor [T, 2] (canonical x, z in m), starting at the origin."""
    root = dance.result.motion.root_pos[:, [0, 2]]
    return root - root[0]


def closest_approach(tracks: list, slots: np.ndarray) -> float:
    """The smallest distance (m) between any two dancers' roots at the same frame, each track placed at its slot."""
    n = min(len(t) for t in tracks)
    placed = np.stack([t[:n] + s for t, s in zip(tracks, slots, strict=True)])  # [D, T, 2]
    best = np.inf
    for i in range(len(placed)):
        for j in range(i):
            best = min(best, float(np.linalg.norm(placed[i] - placed[j], axis=-1).min()))
    return best


def formation(tracks: list, shape: str = "grid") -> np.ndarray:
    """Slots [D, 2] (canonical x, z in m) for dancers with these root tracks, so that none collide.

    The spacing is twice the farthest any dancer strays from its start plus ``CLEARANCE_M``, which
    keeps any two roots at least the clearance apart whatever they do; ``closest_approach`` checks it.
    A grid fills rows of ceil(sqrt(D)) facing the camera; an arc spreads them on a circle segment.
    """
    from ...errors import SettingError

    n = len(tracks)
    reach = max(float(np.linalg.norm(t, axis=-1).max()) for t in tracks)
    spacing = 2.0 * reach + CLEARANCE_M
    if shape == "grid":
        cols = int(np.ceil(np.sqrt(n)))
        k = np.arange(n)
        slots = np.stack([(k % cols - (cols - 1) / 2) * spacing, (k // cols) * spacing], axis=1)
    elif shape == "arc":
        # Neighbours on the arc are one spacing apart along the chord; the arc spans at most 120 degrees.
        span = np.radians(120.0)
        radius = max(spacing / (2 * np.sin(span / (2 * max(n - 1, 1)))), spacing) if n > 1 else 0.0
        angles = np.linspace(-span / 2, span / 2, n) if n > 1 else np.zeros(1)
        slots = np.stack([radius * np.sin(angles), radius * (1 - np.cos(angles))], axis=1)
    else:
        raise SettingError("formation", f"'{shape}': choose grid or arc")
    return slots
