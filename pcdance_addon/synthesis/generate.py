# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole core pipeline: a song (and optional anchors) in, a dance on the canonical skeleton out."""

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import DEFAULT_DATABASE
from ..formats.anchor_file import load_anchor_file
from ..formats.database import load_database
from ..jobs import cancellable
from ..motion.skeleton import JOINT_INDEX, JOINT_NAMES, N_JOINTS
from ..music.analysis import MusicAnalysis, analyze_cached
from ..music.beat_grid import AS_TRACKED
from ..music.features import unit_intensity
from ..music.structure import unit_repeats
from ..music.trackers import DEFAULT_TRACKER
from ..rig.rig_pose import matrix_from_wxyz
from ..timing import TARGET_FPS
from .anchors import Anchor
from .encoders import checked_embeddings, embed_music
from .search.graph import cached_graph
from .settings import DELTA, SynthesisSettings
from .synthesize import SynthesisResult, synthesize


@dataclass
class GeneratedDance:
    result: SynthesisResult
    song: str
    database: str
    analysis: MusicAnalysis | None = None
    timings: dict = field(default_factory=dict)

    def path_summary(self, db) -> str:
        """Which database unit plays when (song seconds, after any beat sync), and its cost terms:
        the explanation of the result."""
        lines = ["time (s)  unit  source                        frames      transition  node   range  repetition"]
        starts = self.result.unit_starts
        for t, unit in enumerate(self.result.path):
            src = db.sources[int(db.source_index[unit])]["name"]
            terms = {k: v[t] for k, v in self.result.terms.items()}
            frames = f"{int(db.frame_start[unit]):5d}-{int(db.frame_end[unit]):<5d}"
            lines.append(
                f"{starts[t]:8.2f}  {int(unit):4d}  {src:28s} {frames} "
                f"{terms['transition']:10.1f} {terms['node']:6.1f} {terms['range']:6.1f} {terms['repetition']:10.1f}"
            )
        return "\n".join(lines)

    def write(self, db, path, motion=None) -> tuple:
        """The dance as BVH at ``path`` (``motion`` instead of the result's own, e.g. in place) and its
        path summary beside it (``files.summary_path``), both atomically; returns (BVH path, summary path)."""
        from ..files import summary_path, write_text_atomic
        from ..formats.bvh_export import write_bvh

        out = write_bvh(self.result.motion if motion is None else motion, path)
        return out, write_text_atomic(summary_path(out), self.path_summary(db) + "\n")


def canonical_anchors(path) -> list[Anchor]:
    """The enabled anchors of an anchor file whose bones are the canonical joints, as the search takes them.

    Without an armature, a bone's rotation is relative to the canonical rest frame (world axes, y up,
    T-pose), so it is the joint's canonical local rotation; frames count at the BVH's 30 fps.
    """
    anchors = []
    for pose in load_anchor_file(path, JOINT_NAMES, "the canonical skeleton"):
        if not pose.enabled:
            continue
        rot = np.broadcast_to(np.eye(3), (N_JOINTS, 3, 3)).copy()
        for name, quat in pose.bones.items():
            rot[JOINT_INDEX[name]] = matrix_from_wxyz(np.asarray(quat))
        anchors.append(Anchor(pose.seconds(TARGET_FPS), rot, pose.label()))
    return anchors


@dataclass
class SongSetup:
    """What every dance for one song and one database shares, made once: a crowd's dancers reuse it."""

    db: object  # MotionDatabase
    db_path: Path
    analysis: MusicAnalysis
    music_style: np.ndarray
    music_rhythm: np.ndarray
    dance_style: np.ndarray
    dance_rhythm: np.ndarray
    graph: object  # MotionGraph
    music_intensity: np.ndarray | None = None  # the song units' loudness ranks (music.features.unit_intensity)
    music_repeats: np.ndarray | None = None  # where the song repeats itself (music.structure.unit_repeats)
    timings: dict = field(default_factory=dict)
    best_costs: dict = field(default_factory=dict)  # the best path's cost, searched once for every dance (synthesize)


def prepare(
    song,
    db_path=None,
    delta: float = DELTA,
    report=None,
    cache_dir=None,
    tracker: str = DEFAULT_TRACKER,
    beat_grid: str = AS_TRACKED,
) -> SongSetup:
    """Load the database, analyse and embed ``song``, and get the motion graph (cached on disk).
    The song's beats are ``tracker``'s, moved onto ``beat_grid`` (music/beat_grid.py)."""
    report = report or cancellable()
    timings = {}
    t0 = time.perf_counter()
    db_path = Path(db_path or DEFAULT_DATABASE)
    db = load_database(db_path)
    dance_style, dance_rhythm = checked_embeddings(db, db_path)
    timings["load"] = time.perf_counter() - t0
    report("load", 1.0)
    analysis = analyze_cached(song, tracker, progress=report).on_grid(beat_grid)
    timings.update({f"analysis_{k}": v for k, v in analysis.timings.items()})
    t1 = time.perf_counter()
    music_style, music_rhythm = embed_music(analysis.logmel, analysis.rhythm)
    report("encode", 1.0)
    t2 = time.perf_counter()
    graph = cached_graph(db, delta=delta, cache_dir=cache_dir)
    report("graph", 1.0)
    timings.update(encode=t2 - t1, graph=time.perf_counter() - t2)
    intensity, repeats = unit_intensity(analysis.rhythm), unit_repeats(analysis.logmel)
    return SongSetup(
        db, db_path, analysis, music_style, music_rhythm, dance_style, dance_rhythm, graph, intensity, repeats, timings
    )


def dance_for(setup: SongSetup, song, settings: SynthesisSettings, anchors=(), report=None, avoid=()) -> GeneratedDance:
    """One dance from a prepared song: the search and composition only. ``avoid``: paths of dances
    this one should differ from (see ``synthesize``)."""
    report = report or cancellable()
    t0 = time.perf_counter()
    s = setup
    result = synthesize(
        s.db, s.graph, s.music_style, s.music_rhythm, s.dance_style, s.dance_rhythm, list(anchors), settings,
        s.analysis.beats, report, avoid, s.best_costs, s.music_intensity, s.music_repeats,
    )  # fmt: skip
    report("compose", 1.0)
    timings = dict(s.timings, search_compose=time.perf_counter() - t0)
    return GeneratedDance(result, str(song), str(s.db_path), s.analysis, timings)


def generate(
    song,
    db_path=None,
    anchors_path=None,
    settings: SynthesisSettings | None = None,
    progress=None,
    anchors=None,
    cancel=None,
    cache_dir=None,
):
    """Analyse ``song``, embed it, search the database's motion graph and compose the dance.

    ``anchors`` (a list of :class:`Anchor`) adds to those read from ``anchors_path``. ``cache_dir``
    is where the motion graph is kept (``graph.cached_graph``'s default when None).
    ``progress(stage, fraction)`` reports long work; ``cancel()`` returning True stops the job at
    the next report with :class:`Cancelled`, before anything is returned. Returns (dance, database).
    """
    settings = settings or SynthesisSettings()
    settings.check()
    report = cancellable(progress, cancel)
    all_anchors = (canonical_anchors(anchors_path) if anchors_path else []) + list(anchors or [])
    setup = prepare(song, db_path, settings.delta, report, cache_dir, settings.beat_tracker, settings.beat_grid)
    return dance_for(setup, song, settings, all_anchors, report), setup.db
