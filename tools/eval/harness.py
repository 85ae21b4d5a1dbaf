# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`'s harness: the rows, the held-out songs and the database, each row's dances and their
metrics, with bootstrap intervals over the songs and the seeds within them, and paired differences
between rows (``tools.eval.evaluate`` runs it)."""

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pcdance_addon import MODELS_DIR
from pcdance_addon.motion.beats import beat_alignment_score, motion_beats
from pcdance_addon.motion.features import foot_skating
from pcdance_addon.motion.mirror import clip_name
from pcdance_addon.music.features import unit_intensity
from pcdance_addon.music.structure import unit_repeats
from pcdance_addon.synthesis.anchors import Anchor
from pcdance_addon.synthesis.compose import compose
from pcdance_addon.synthesis.encoders import embed_dance, embed_music
from pcdance_addon.synthesis.presets import preset_settings
from pcdance_addon.synthesis.search.graph import build_graph
from pcdance_addon.synthesis.settings import CostWeights, SynthesisSettings
from pcdance_addon.synthesis.synthesize import synthesize
from pcdance_addon.timing import TARGET_FPS as FPS
from pcdance_addon.timing import UNIT_SECONDS
from tools.eval import eval_data, variety_metrics
from tools.eval.eval_metrics import (
    beat_f_measure,
    diversity,
    frechet_distance,
    geometric_features,
    jerk,
    kernel_distance,
    kinetic_features,
    normalise,
    pfc,
    reference_kernel_mean,
)
from tools.eval.style_judge import StyleJudge, window_features
from tools.train.train_seeds import run_dir

WINDOW_FRAMES = 120  # features per 4-s window: 8 test dances are too few for a whole-dance covariance


@dataclass
class Row:
    name: str
    kind: str  # real, random, retrieval, pcdance
    encoders: str = "full"
    settings: dict = field(default_factory=dict)
    anchors: bool = False
    seeded: bool = True
    mirrored: bool = False  # the training dances with their left-right mirror images as the database
    # Seed k runs the encoders trained with seed k (build/train/<encoders>/seed<k>) at synthesis seed 0.
    training_seeds: bool = False


REAL = "Real dances (BAS-tuned offsets)"


FULL_SEEDS = "PC-Dance, full encoders of each training seed"


ROWS = [
    Row(REAL, "real", seeded=False),
    Row("Real dances (start position and clock only)", "real_untuned", seeded=False),
    Row("Random walk on the motion graph", "random"),
    Row("Style retrieval, no transitions", "retrieval", seeded=False),
    Row("PC-Dance (full)", "pcdance"),
    Row("beat sync off (the paper's plain 2-s units)", "pcdance", settings={"beat_sync": False}),
    Row("beat sync without its tempo term", "pcdance", settings={"cost": CostWeights(tempo=0.0)}),
    Row(
        "On the Beat preset (Tempo Fit 100)",
        "pcdance",
        settings={"cost": preset_settings("on-the-beat").cost, "search": preset_settings("on-the-beat").search},
    ),
    Row("PC-Dance, mirrored database", "pcdance", mirrored=True),
    Row(FULL_SEEDS, "pcdance", training_seeds=True),
    Row("without triplet loss", "pcdance", encoders="no_triplet", training_seeds=True),
    Row(
        "without rhythm alignment (untrained rhythm encoders, lambda2 10)",
        "pcdance",
        encoders="no_rhythm",
        training_seeds=True,
    ),
    Row("without the rhythm term (lambda2 = 0)", "pcdance", settings={"cost": CostWeights(lambda2=0.0)}),
    # Every unit in the general set keeps the whole graph (theta then plays no part: -1, its lowest).
    Row("without adaptive graph", "pcdance", settings={"theta": -1.0, "general_fraction": 1.0}),
    Row("without smoothing", "pcdance", settings={"blend_frames": 0}),
    Row("PC-Dance with 3 anchors", "pcdance", anchors=True),
]


@dataclass
class Dance:
    """One generated (or real) dance for one song, with what the metrics need."""

    song: str
    positions: np.ndarray  # [T, 22, 3] at 30 fps
    cuts: np.ndarray
    predicted_styles: np.ndarray | None = None  # per 2-s unit, by the shipped dance encoder's centroids
    judged_styles: np.ndarray | None = None  # per 4-s window judged, by the cross-fitted style judges
    in_sample_styles: np.ndarray | None = None  # per 4-s window, by the judge fit on the whole database
    terms: dict | None = None
    anchor_error: list = field(default_factory=list)
    path: np.ndarray | None = None  # database unit per song unit (None: a real dance)
    unit_starts: np.ndarray | None = None  # song second at which each unit of path starts playing


class Harness:
    def __init__(self, tiny: bool, seeds: int, validation: bool = False):
        if validation:
            train, test = eval_data.validation_split()
        else:
            train, test = eval_data.split(4, 2) if tiny else eval_data.split()
        self.tiny = tiny
        self.seeds = list(range(1 if tiny else seeds))
        self.train = train
        self.db, self.unit_styles = eval_data.training_database(train)
        self.graph = build_graph(self.db)
        self._mirrored = None
        self.songs = [eval_data.test_song(name, max_units=6 if tiny else None) for name in test]
        self.embedded = {}
        self.notes = []
        # The evaluation's style classifier: nearest style centroid in the full dance encoder's space,
        # from the real training units only.
        style, _ = self.db_embeddings("full")
        unit = style / np.linalg.norm(style, axis=1, keepdims=True)
        self.classes = sorted(set(self.unit_styles))
        self.centroids = np.stack([unit[self.unit_styles == c].mean(axis=0) for c in self.classes])
        # The independent judge: joint positions of the real training dances, nothing of the encoders.
        dances = [self.db.positions[self.db.source_index == k].reshape(-1, 22, 3) for k in range(len(self.db.sources))]
        styles = [Path(s["name"]).name.split("_")[1] for s in self.db.sources]
        self.judge = StyleJudge().fit(dances, styles)
        # The cross-fitted judges: the database's dances in two folds, alternating in (style, name)
        # order; judge f is fit on the other fold only, so it never saw a dance of fold f, and judges
        # only windows whose material all comes from fold f (see cross_fitted_styles).
        names = [clip_name(Path(src["name"]).name) for src in self.db.sources]
        order = sorted(set(names), key=lambda n: (n.split("_")[1], n))
        self.fold_of = {name: k % 2 for k, name in enumerate(order)}
        self.fold_judges = []
        for fold in (0, 1):
            kept = [k for k, n in enumerate(names) if self.fold_of[n] != fold]
            fit_styles = [styles[k] for k in kept]
            judge = StyleJudge().fit([dances[k] for k in kept], fit_styles) if len(set(fit_styles)) > 1 else None
            self.fold_judges.append(judge)

    def mirrored(self):
        """The training database with every dance's mirror image, its graph and its units' styles."""
        if self._mirrored is None:
            db, styles = eval_data.training_database(self.train, mirror=True)
            self._mirrored = (db, build_graph(db), styles)
        return self._mirrored

    def encoder_dir(self, name: str, seed: int | None = None) -> Path:
        """The shipped encoders (``name`` full, no seed) or those trained with ``seed``."""
        if seed is None and name == "full":
            return MODELS_DIR
        path = run_dir(name, 0 if seed is None else seed)
        if not (path / "music_encoder.onnx").exists():
            if not self.tiny:
                raise SystemExit(f"{path}: encoders missing: run make eval (it trains them)")
            note = f"`{name}` encoders not trained here: the row uses the shipped encoders (tiny run)"
            if note not in self.notes:
                self.notes.append(note)
            return MODELS_DIR
        return path

    def db_embeddings(self, name: str, seed: int | None = None):
        key = (name, seed)
        if key not in self.embedded:
            self.embedded[key] = embed_dance(self.db.rot6d, self.db.rhythm, self.encoder_dir(name, seed))
        return self.embedded[key]

    def classify(self, rot6d, rhythm):
        """Style letter per unit: the nearest training-style centroid."""
        style, _ = embed_dance(rot6d, rhythm, MODELS_DIR)
        style = style / np.linalg.norm(style, axis=1, keepdims=True)
        return np.array(self.classes)[np.argmax(style @ self.centroids.T, axis=1)]

    def cross_fitted_styles(self, dance: "Dance", db) -> np.ndarray:
        """The style of each 4-s window of ``dance`` by a judge that never saw the material in it: a
        generated window whose units all come from database dances of one fold is judged by that
        fold's judge (fit on the other fold), a window mixing folds is left out; a real dance, which
        holds no database material, is judged by both judges, each window twice."""
        x = window_features(dance.positions)
        if not len(x):
            return np.zeros(0, dtype=str)
        if dance.path is None:
            return np.concatenate([j.model.predict(x) for j in self.fold_judges if j is not None])
        starts = np.round(np.asarray(dance.unit_starts) * FPS).astype(int)
        ends = np.r_[starts[1:], len(dance.positions)]
        folds = np.array(
            [self.fold_of[clip_name(Path(db.sources[int(db.source_index[u])]["name"]).name)] for u in dance.path]
        )
        judged = []
        for w in range(len(x)):
            first, last = w * WINDOW_FRAMES, (w + 1) * WINDOW_FRAMES
            inside = set(folds[(starts < last) & (ends > first)].tolist())
            judge = self.fold_judges[inside.pop()] if len(inside) == 1 else None
            if judge is not None:
                judged.append(judge.model.predict(x[w : w + 1])[0])
        return np.array(judged, dtype=str)

    def run_row(self, row: Row, seed: int) -> list[Dance]:
        out = []
        rng = np.random.default_rng(seed)
        for song in self.songs:
            source_db = self.db  # the database the dance's units come from
            if row.kind == "real":
                motion, cuts, extra = song.real, np.zeros(0, int), {}
            elif row.kind == "real_untuned":
                motion, cuts, extra = song.real_untuned, np.zeros(0, int), {}
            elif row.kind == "random":
                path = [int(rng.integers(self.db.n_units))]
                for _ in range(song.n_units - 1):
                    succ = self.graph.src == path[-1]
                    options = self.graph.dst[succ]
                    path.append(int(rng.choice(options)) if len(options) else int(rng.integers(self.db.n_units)))
                composed = compose(self.db, path)
                extra = {"path": np.array(path), "unit_starts": np.arange(len(path)) * float(UNIT_SECONDS)}
                motion, cuts = composed.motion, composed.cuts
            elif row.kind == "retrieval":
                music_style, _ = embed_music(song.logmel, song.rhythm, self.encoder_dir("full"))
                dance_style, _ = self.db_embeddings("full")
                m = music_style / np.linalg.norm(music_style, axis=1, keepdims=True)
                d = dance_style / np.linalg.norm(dance_style, axis=1, keepdims=True)
                path = np.argmax(m @ d.T, axis=1)
                composed = compose(self.db, path)
                extra = {"path": path, "unit_starts": np.arange(len(path)) * float(UNIT_SECONDS)}
                motion, cuts = composed.motion, composed.cuts
            else:
                training_seed = seed if row.training_seeds else None
                enc = self.encoder_dir(row.encoders, training_seed)
                music_style, music_rhythm = embed_music(song.logmel, song.rhythm, enc)
                db, graph = self.db, self.graph
                if row.mirrored:
                    db, graph, _ = self.mirrored()
                    source_db = db
                    dance_style, dance_rhythm = embed_dance(db.rot6d, db.rhythm, enc)
                else:
                    dance_style, dance_rhythm = self.db_embeddings(row.encoders, training_seed)
                settings = SynthesisSettings(seed=0 if row.training_seeds else seed, **row.settings)
                anchors = []
                if row.anchors:
                    for frac in (0.25, 0.5, 0.75):
                        t = round(frac * song.n_units * UNIT_SECONDS * FPS) / FPS
                        anchors.append(Anchor(t, song.real.local_rot[int(round(t * FPS))], f"at {t:.1f} s"))
                result = synthesize(
                    db,
                    graph,
                    music_style,
                    music_rhythm,
                    dance_style,
                    dance_rhythm,
                    anchors,
                    settings,
                    song.beats,
                    music_intensity=unit_intensity(song.rhythm),
                    music_repeats=unit_repeats(song.logmel),
                )
                motion, cuts = result.motion, result.cuts
                extra = {
                    "terms": result.terms,
                    "anchor_error": result.anchor_error_cm,
                    "path": result.path,
                    "unit_starts": result.unit_starts,
                }
            units = _units_of(motion)
            dance = Dance(song.name, motion.positions(), np.asarray(cuts), **extra)
            dance.predicted_styles = self.classify(*units) if units is not None else None
            dance.in_sample_styles = self.judge.predict(dance.positions)
            dance.judged_styles = self.cross_fitted_styles(dance, source_db)
            out.append(dance)
        return out


def _units_of(motion):
    """rot6d [N, 6, 22, 60] and rhythm [N, 5, 60] of a 30-fps motion cut in 2-s units."""
    from pcdance_addon.motion.units import cut_units

    if motion.n_frames < 60:
        return None
    units = cut_units(motion)
    return units.rot6d, units.rhythm


def _windows(positions: np.ndarray):
    return [positions[k : k + WINDOW_FRAMES] for k in range(0, len(positions) - WINDOW_FRAMES + 1, WINDOW_FRAMES)]


def _features(motions) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and geometric features of every 4-s window of the given position arrays [T, 22, 3]."""
    kin, geo = [], []
    for positions in motions:
        for w in _windows(positions):
            w = w - w[:1, :1]  # relative to the window's first root position, as Bailando does
            kin.append(kinetic_features(w, FPS))
            geo.append(geometric_features(w, FPS))
    return np.array(kin), np.array(geo)


def dance_record(h: Harness, d: Dance) -> dict:
    """Everything the table needs of one dance, so that a row's figures over any set of its dances
    (the bootstrap's draws) are sums, not new feature extractions."""
    songs = {s.name: s for s in h.songs}
    kin, geo = _features([d.positions])
    j = jerk(d.positions, FPS)
    near = np.zeros(len(j), dtype=bool)
    for c in d.cuts:
        near[max(0, c - 3) : c + 2] = True
    song = songs[d.song]
    correct = list(d.predicted_styles == song.style) if d.predicted_styles is not None else []
    dance_beats = motion_beats(d.positions, FPS)
    return {
        "kin": kin,
        "geo": geo,
        "bas": beat_alignment_score(song.beats, dance_beats),
        **{f"bas_{k}": v for k, v in bas_and_chance(song.beats_madmom, dance_beats, "madmom").items()},
        **{f"bas_{k}": v for k, v in bas_and_chance(song.beats_librosa, dance_beats, "librosa").items()},
        # The beat rule of the issue "A dance, not a loop": the medoid of three trackers independent of
        # the add-on's, NaN on a song where they do not agree (reported, not judged).
        **{f"bas_{k}": v for k, v in bas_and_chance(song.beats_rule, dance_beats, "rule").items()},
        **{f"beat_{k}": v for k, v in _rule_f_measure(song.beats_rule, dance_beats).items()},
        "correct": correct,
        "judged": list(d.judged_styles == song.style) if d.judged_styles is not None else [],
        "in_sample": list(d.in_sample_styles == song.style) if d.in_sample_styles is not None else [],
        "windows": len(d.positions) // WINDOW_FRAMES,
        "skating": float(foot_skating(d.positions, FPS).mean()),
        "pfc": pfc(d.positions, FPS),
        "jerk_cut": float(j[near].mean()) if near.any() else None,
        "jerk_in": float(j[~near].mean()),
        "anchor_error": list(d.anchor_error),
        "pose_recurrence": variety_metrics.pose_recurrence(d.positions, FPS),
        "energy": variety_metrics.joint_speed(d.positions, FPS),
    }


def _rule_f_measure(music_beats, dance_beats) -> dict:
    """beat_f_measure against the rule's beats, NaN where the song is not judged."""
    if music_beats is None or len(music_beats) < 2:
        return {"precision": float("nan"), "recall": float("nan"), "f": float("nan")}
    return beat_f_measure(music_beats, dance_beats)


def bas_and_chance(music_beats, dance_beats, name: str) -> dict:
    """BAS against ``music_beats`` and against them shifted by half their median interval: a dance
    that ignores the beat scores the same on both (chance)."""
    if music_beats is None or len(music_beats) < 2:
        return {name: float("nan"), f"{name}_shifted": float("nan")}
    half = 0.5 * float(np.median(np.diff(music_beats)))
    return {
        name: beat_alignment_score(music_beats, dance_beats),
        f"{name}_shifted": beat_alignment_score(music_beats + half, dance_beats),
    }


@dataclass
class Reference:
    """The real training dances' features in 4-s windows, the reference set of every FID and KID,
    with KID's term of the reference set kept once it is computed (the costly third of the sum).

    The training dances are also the motion database, so a dance that replays the database evenly
    (the random walk) matches them best by construction. ``held_kin`` and ``held_geo`` are the
    second reference: the held-out songs' own real dances, which no row's material comes from
    (the "held-out" FIDs; a real-dance row measured against itself scores near 0 there)."""

    kin: np.ndarray
    geo: np.ndarray
    within: dict = field(default_factory=dict)
    held_kin: np.ndarray | None = None
    held_geo: np.ndarray | None = None

    def kid(self, name: str, normalised_ref: np.ndarray, normalised_set: np.ndarray) -> float:
        if name not in self.within:
            self.within[name] = reference_kernel_mean(normalised_ref)
        return kernel_distance(normalised_ref, normalised_set, self.within[name])


def aggregate(records: list[dict], reference: Reference) -> dict:
    """A row's figures over the dances whose records are given (repeats allowed)."""
    kin, geo = np.concatenate([r["kin"] for r in records]), np.concatenate([r["geo"] for r in records])
    rk, k = normalise(reference.kin, kin)
    rg, g = normalise(reference.geo, geo)
    correct = [c for r in records for c in r["correct"]]
    judged = [c for r in records for c in r["judged"]]
    in_sample = [c for r in records for c in r["in_sample"]]
    jerk_cut = [r["jerk_cut"] for r in records if r["jerk_cut"] is not None]
    held = {"FID_k held-out": float("nan"), "FID_g held-out": float("nan")}
    if reference.held_kin is not None:
        held = {
            "FID_k held-out": frechet_distance(*normalise(reference.held_kin, kin)),
            "FID_g held-out": frechet_distance(*normalise(reference.held_geo, geo)),
        }
    out = {
        "FID_k": frechet_distance(rk, k),
        "FID_g": frechet_distance(rg, g),
        **held,
        "KID_k": reference.kid("kin", rk, k),
        "KID_g": reference.kid("geo", rg, g),
        "Div_k": diversity(k),
        "Div_g": diversity(g),
        "Pose recurrence": float(np.mean([r["pose_recurrence"] for r in records])),
        "Energy (m/s)": float(np.mean([r["energy"] for r in records])),
        "BAS": float(np.mean([r["bas"] for r in records])),
        "BAS madmom": float(np.nanmean([r["bas_madmom"] for r in records])),
        "madmom shifted": float(np.nanmean([r["bas_madmom_shifted"] for r in records])),
        "BAS librosa": float(np.nanmean([r["bas_librosa"] for r in records])),
        "librosa shifted": float(np.nanmean([r["bas_librosa_shifted"] for r in records])),
        "BAS rule": finite_mean([r["bas_rule"] for r in records]),
        "rule shifted": finite_mean([r["bas_rule_shifted"] for r in records]),
        "Beat F": finite_mean([r["beat_f"] for r in records]),
        "Style acc": float(np.mean(judged)) if judged else float("nan"),
        "Style (in-sample judge)": float(np.mean(in_sample)) if in_sample else float("nan"),
        # Window judgments of the cross-fitted judges per 4-s window (a real dance's windows count twice).
        "Judged windows": len(judged) / max(sum(r["windows"] for r in records), 1),
        "Style (encoder)": float(np.mean(correct)) if correct else float("nan"),
        "Skating (cm/s)": 100 * float(np.mean([r["skating"] for r in records])),
        "PFC": float(np.mean([r["pfc"] for r in records])),
        "Jerk at cuts": float(np.mean(jerk_cut)) if jerk_cut else float("nan"),
        "Jerk inside": float(np.mean([r["jerk_in"] for r in records])),
    }
    errors = [e for r in records for e in r["anchor_error"]]
    if errors:
        out["Anchor cm (before / after)"] = (
            float(np.mean([b for b, _ in errors])),
            float(np.mean([a for _, a in errors])),
        )
    return out


def finite_mean(values) -> float:
    """The mean of the finite values, NaN (without numpy's warning) where there is none."""
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def row_metrics(h: Harness, dances: list[Dance], reference) -> dict:
    """The row's figures over all its dances."""
    return aggregate([dance_record(h, d) for d in dances], reference)


RESAMPLES = 200  # bootstrap draws over songs


COLUMNS = [
    "FID_k",
    "FID_g",
    "FID_k held-out",
    "FID_g held-out",
    "KID_k",
    "KID_g",
    "Div_k",
    "Div_g",
    "Pose recurrence",
    "Energy (m/s)",
    "BAS",
    "BAS madmom",
    "madmom shifted",
    "BAS librosa",
    "librosa shifted",
    "BAS rule",
    "rule shifted",
    "Beat F",
    "Style acc",
    "Style (in-sample judge)",
    "Style (encoder)",
    "Skating (cm/s)",
    "PFC",
    "Jerk at cuts",
    "Jerk inside",
]


def bootstrap_draws(records_by_row: dict, reference: Reference, resamples: int = RESAMPLES, seed: int = 0) -> dict:
    """Each row's figures over ``resamples`` bootstrap draws, songs first and then seeds within them.

    ``records_by_row``: {row: [per seed: [per song: dance_record]]}, the same songs in the same order
    in every row. A draw takes the songs with replacement and, for each seed the row has, one of its
    seeds per drawn song, again with replacement; its figure is the mean over those seed slots.
    Every row is drawn with the same random numbers (the same songs, the same seed choices where the
    rows have as many seeds), so a difference between two rows is taken draw by draw: paired.
    Returns {row: [per draw: {column: value}]}."""
    n_songs = len(next(iter(records_by_row.values()))[0])
    slots = max(len(per_seed) for per_seed in records_by_row.values())
    rng = np.random.default_rng(seed)
    songs = rng.integers(0, n_songs, (resamples, n_songs))
    seed_choice = rng.random((resamples, slots, n_songs))
    out = {}
    for name, per_seed in records_by_row.items():
        n_seeds = len(per_seed)
        draws = []
        for d in range(resamples):
            figures = []
            for slot in range(n_seeds):
                chosen = (seed_choice[d, slot] * n_seeds).astype(int)
                figures.append(aggregate([per_seed[chosen[i]][songs[d, i]] for i in range(n_songs)], reference))
            draws.append({c: finite_mean([f[c] for f in figures]) for c in COLUMNS})
        out[name] = draws
    return out


def interval(estimate: float, draws, level: float = 90.0) -> tuple[float, float]:
    """The ``level`` % bootstrap interval of ``estimate``: the draws' percentile interval moved by the
    bootstrap's own bias (the draws' mean minus the estimate). A draw repeats songs, which lowers a
    set's diversity and raises its FID; without the shift the estimate could fall outside its own
    interval. For an unbiased figure (KID, a mean) the shift is near 0."""
    values = np.asarray([v for v in draws if np.isfinite(v)], dtype=float)
    if not np.isfinite(estimate) or len(values) < 2:
        return float("nan"), float("nan")
    bias = float(values.mean()) - estimate
    tail = (100.0 - level) / 2
    low, high = np.percentile(values, [tail, 100.0 - tail])
    return float(low - bias), float(high - bias)


def row_intervals(estimates: dict, draws: list[dict]) -> dict:
    """Every column's interval for a row: ``estimates`` {column: figure over all songs}."""
    return {c: interval(estimates[c], [d[c] for d in draws]) for c in COLUMNS}


def difference_interval(estimate_a, estimate_b, draws_a, draws_b, column_a, column_b=None) -> tuple:
    """The paired difference a - b of two rows' (or two columns') figures: its estimate and interval,
    from the same draws."""
    column_b = column_b or column_a
    diffs = [x[column_a] - y[column_b] for x, y in zip(draws_a, draws_b, strict=True)]
    estimate = estimate_a - estimate_b
    return estimate, interval(estimate, diffs)


def song_intervals(h: Harness, dances: list[list[Dance]], reference, resamples: int = RESAMPLES) -> dict:
    """Every column's 90 % interval over songs and seeds (see bootstrap_draws and interval) for one
    row, its dances given per seed (the same songs in order)."""
    records = [[dance_record(h, d) for d in per_seed] for per_seed in dances]
    estimates = {c: finite_mean([f[c] for f in (aggregate(r, reference) for r in records)]) for c in COLUMNS}
    return row_intervals(estimates, bootstrap_draws({"row": records}, reference, resamples)["row"])


def songs_without_dances(h: Harness, tiny: bool) -> list[dict]:
    """The full model as a user runs it (default database, shipped encoders, default tracker) on the
    GPL songs of ``get-music.sh``, which have no real dance: BAS against madmom's and librosa's beats
    beside their half-beat-shifted chance, cuts per minute, skating, jerk at cuts, and the styles the
    independent judge sees in the dances (these songs are not ballroom: the styles come from the
    encoders' four training classes)."""
    from collections import Counter

    from pcdance_addon.music.analysis import analyze
    from pcdance_addon.synthesis.generate import generate
    from tools.checks.check_music import music_dir
    from tools.eval.reference_beats import librosa_beats

    rows = []
    for path in sorted(music_dir().glob("*.ogg"))[: 1 if tiny else None]:
        dance, _ = generate(path)
        motion = dance.result.motion
        positions = motion.positions()
        beats = motion_beats(positions, FPS)
        madmom = analyze(path, "madmom").beats
        row = {"song": path.stem, "minutes": motion.duration / 60}
        for name, music in (("madmom", madmom), ("librosa", librosa_beats(path))):
            row.update(bas_and_chance(music[music < motion.duration], beats, name))
        j = jerk(positions, FPS)
        near = np.zeros(len(j), dtype=bool)
        for c in dance.result.cuts:
            near[max(0, c - 3) : c + 2] = True
        row["cuts per minute"] = len(dance.result.cuts) / row["minutes"]
        row["skating"] = 100 * float(foot_skating(positions, FPS).mean())
        row["jerk at cuts"] = float(j[near].mean()) if near.any() else float("nan")
        judged = Counter(h.judge.predict(positions).tolist())
        total = max(sum(judged.values()), 1)
        row["styles"] = ", ".join(f"{s} {judged.get(s, 0) / total:.0%}" for s in eval_data.STYLES)
        rows.append(row)
        print(f"unseen song {path.stem}: {row}", file=sys.stderr)
    return rows


def style_baselines(h: Harness) -> dict:
    """What the Style acc column scores without looking at a dance, over the same 4-s windows of the
    test songs: always the database's most common style (its dances' majority), and the style whose
    songs' mean log tempo is nearest the song's (librosa's own tracker on each song, so the add-on's
    analysis plays no part; tempo only, no meter). Returns {"majority": (style, accuracy),
    "tempo": accuracy}."""
    from collections import Counter

    styles = [Path(src["name"]).name.split("_")[1] for src in h.db.sources]
    majority = Counter(styles).most_common(1)[0][0]
    tempo = {name: eval_data.song_tempo(name) for name in h.train}
    by_style = {}
    for name, bpm in tempo.items():
        by_style.setdefault(name.split("_")[1], []).append(np.log2(bpm))
    centres = {style: float(np.mean(v)) for style, v in by_style.items()}
    windows = [len(_windows(song.real.positions())) for song in h.songs]
    hits_majority = sum(n for n, song in zip(windows, h.songs, strict=True) if song.style == majority)
    song_tempi = [np.log2(eval_data.song_tempo(song.name)) for song in h.songs]
    guesses = [min(centres, key=lambda c, t=t: abs(centres[c] - t)) for t in song_tempi]
    hits_tempo = sum(n for n, g, song in zip(windows, guesses, h.songs, strict=True) if g == song.style)
    total = max(sum(windows), 1)
    return {"majority": (majority, hits_majority / total), "tempo": hits_tempo / total}


def reference_features(h: Harness):
    """Features of the real training dances (the reference set), in 4-s windows of whole dances, and
    of the held-out songs' own real dances (the second reference: see Reference)."""
    dances = (h.db.positions[h.db.source_index == k].reshape(-1, 22, 3) for k in range(len(h.db.sources)))
    held_kin, held_geo = _features(s.real.positions() for s in h.songs)
    return Reference(*_features(dances), held_kin=held_kin, held_geo=held_geo)
