# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole core pipeline: a song (and optional anchors) in, a dance on the canonical skeleton out."""

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import DEFAULT_DATABASE
from ..errors import Cancelled
from ..formats.anchor_file import load_anchor_file
from ..formats.database import checked_embeddings, load_database
from ..motion.skeleton import JOINT_INDEX, JOINT_NAMES, N_JOINTS
from ..music.analysis import MusicAnalysis, analyze_cached
from ..rig.rig_pose import matrix_from_wxyz
from ..timing import TARGET_FPS
from .encoders import embed_music
from .graph import cached_graph
from .synthesize import Anchor, SynthesisResult, SynthesisSettings, synthesize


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
    the next report with :class:`Cancelled`, before anything is returned.
    """
    settings = settings or SynthesisSettings()
    settings.check()

    def report(stage, fraction):
        if cancel is not None and cancel():
            raise Cancelled(stage)
        if progress:
            progress(stage, fraction)

    timings = {}
    t0 = time.perf_counter()
    db_path = Path(db_path or DEFAULT_DATABASE)
    db = load_database(db_path)
    dance_style, dance_rhythm = checked_embeddings(db, db_path)
    all_anchors = (canonical_anchors(anchors_path) if anchors_path else []) + list(anchors or [])
    timings["load"] = time.perf_counter() - t0
    report("load", 1.0)
    analysis = analyze_cached(song, progress=report)
    timings.update({f"analysis_{k}": v for k, v in analysis.timings.items()})
    t1 = time.perf_counter()
    music_style, music_rhythm = embed_music(analysis.logmel, analysis.rhythm)
    report("encode", 1.0)
    t2 = time.perf_counter()
    graph = cached_graph(db, delta=settings.delta, cache_dir=cache_dir)
    report("graph", 1.0)
    t3 = time.perf_counter()
    result = synthesize(
        db, graph, music_style, music_rhythm, dance_style, dance_rhythm, all_anchors, settings, analysis.beats, report
    )
    report("compose", 1.0)
    t4 = time.perf_counter()
    timings.update(encode=t2 - t1, graph=t3 - t2, search_compose=t4 - t3)
    return GeneratedDance(result, str(song), str(db_path), analysis, timings), db
