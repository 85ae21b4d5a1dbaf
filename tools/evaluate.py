# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`: the paper's comparison (its Tables 2 and 3) on Dance with Melody's held-out dances.

    python -m tools.evaluate [--out reports] [--seeds 3] [--tiny]

Every row dances the same held-out songs from the same database (the training split's dances);
rows with randomness run with several seeds and report mean and spread. The encoder rows (full,
without triplet loss, without rhythm alignment) run once per training seed: seed k dances seed 0's
best path with the encoders trained with seed k (build/train, `make train` or `make eval`), and
their intervals draw the songs once for all seeds. With --tiny (the test's setting: 4 training
dances, 2 songs of 12 s, 1 seed) rows whose encoders are missing use the shipped ones and say so.

Writes reports/eval.md (tables, settings, the command) and PNG figures beside it.
"""

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pcdance_addon import MODELS_DIR
from pcdance_addon.motion.beats import beat_alignment_score, motion_beats
from pcdance_addon.motion.features import foot_skating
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
from tools import eval_data, variety_metrics
from tools.eval_metrics import diversity, frechet_distance, geometric_features, jerk, kinetic_features, normalise, pfc
from tools.shared_data import REPO
from tools.style_judge import StyleJudge
from tools.train_seeds import run_dir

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
        "On the Beat preset (Tempo Fit 100, validated)",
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
    Row("without adaptive graph", "pcdance", settings={"theta": -2.0, "general_fraction": 1.0}),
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
    judged_styles: np.ndarray | None = None  # per 4-s window, by the independent style judge
    terms: dict | None = None
    anchor_error: list = field(default_factory=list)
    path: np.ndarray | None = None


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

    def run_row(self, row: Row, seed: int) -> list[Dance]:
        out = []
        rng = np.random.default_rng(seed)
        for song in self.songs:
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
                motion, cuts, extra = composed.motion, composed.cuts, {"path": np.array(path)}
            elif row.kind == "retrieval":
                music_style, _ = embed_music(song.logmel, song.rhythm, self.encoder_dir("full"))
                dance_style, _ = self.db_embeddings("full")
                m = music_style / np.linalg.norm(music_style, axis=1, keepdims=True)
                d = dance_style / np.linalg.norm(dance_style, axis=1, keepdims=True)
                path = np.argmax(m @ d.T, axis=1)
                composed = compose(self.db, path)
                motion, cuts, extra = composed.motion, composed.cuts, {"path": path}
            else:
                training_seed = seed if row.training_seeds else None
                enc = self.encoder_dir(row.encoders, training_seed)
                music_style, music_rhythm = embed_music(song.logmel, song.rhythm, enc)
                db, graph = self.db, self.graph
                if row.mirrored:
                    db, graph, _ = self.mirrored()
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
                extra = {"terms": result.terms, "anchor_error": result.anchor_error_cm, "path": result.path}
            units = _units_of(motion)
            dance = Dance(song.name, motion.positions(), np.asarray(cuts), **extra)
            dance.predicted_styles = self.classify(*units) if units is not None else None
            dance.judged_styles = self.judge.predict(dance.positions)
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
        "correct": correct,
        "judged": list(d.judged_styles == song.style) if d.judged_styles is not None else [],
        "skating": float(foot_skating(d.positions, FPS).mean()),
        "pfc": pfc(d.positions, FPS),
        "jerk_cut": float(j[near].mean()) if near.any() else None,
        "jerk_in": float(j[~near].mean()),
        "anchor_error": list(d.anchor_error),
        "pose_recurrence": variety_metrics.pose_recurrence(d.positions, FPS),
        "energy": variety_metrics.joint_speed(d.positions, FPS),
    }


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


def aggregate(records: list[dict], reference) -> dict:
    """A row's figures over the dances whose records are given (repeats allowed)."""
    ref_k, ref_g = reference
    rk, k = normalise(ref_k, np.concatenate([r["kin"] for r in records]))
    rg, g = normalise(ref_g, np.concatenate([r["geo"] for r in records]))
    correct = [c for r in records for c in r["correct"]]
    judged = [c for r in records for c in r["judged"]]
    jerk_cut = [r["jerk_cut"] for r in records if r["jerk_cut"] is not None]
    out = {
        "FID_k": frechet_distance(rk, k),
        "FID_g": frechet_distance(rg, g),
        "Div_k": diversity(k),
        "Div_g": diversity(g),
        "Pose recurrence": float(np.mean([r["pose_recurrence"] for r in records])),
        "Energy (m/s)": float(np.mean([r["energy"] for r in records])),
        "BAS": float(np.mean([r["bas"] for r in records])),
        "BAS madmom": float(np.nanmean([r["bas_madmom"] for r in records])),
        "madmom shifted": float(np.nanmean([r["bas_madmom_shifted"] for r in records])),
        "BAS librosa": float(np.nanmean([r["bas_librosa"] for r in records])),
        "librosa shifted": float(np.nanmean([r["bas_librosa_shifted"] for r in records])),
        "Style acc": float(np.mean(judged)) if judged else float("nan"),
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


def row_metrics(h: Harness, dances: list[Dance], reference) -> dict:
    """The row's figures over all its dances."""
    return aggregate([dance_record(h, d) for d in dances], reference)


RESAMPLES = 200  # bootstrap draws over songs


def song_intervals(h: Harness, dances: list[list[Dance]], reference, resamples: int = RESAMPLES) -> dict:
    """90 % bootstrap interval of every column over the songs (drawn with replacement, seeded), of
    the mean over the seeds whose dances are given (one list per seed, the same songs in order).

    With 8 songs the draws repeat dances, which lowers a row's diversity and can move its FID, so an
    interval shows how much a figure depends on which songs were drawn, not a sampling law."""
    records = [[dance_record(h, d) for d in per_seed] for per_seed in dances]
    rng = np.random.default_rng(0)
    draws = []
    for _ in range(resamples):
        pick = rng.integers(0, len(records[0]), len(records[0]))
        figures = [aggregate([per_seed[i] for i in pick], reference) for per_seed in records]
        draws.append({c: np.nanmean([f[c] for f in figures]) for c in COLUMNS})
    return {c: tuple(np.nanpercentile([d[c] for d in draws], [5, 95])) for c in COLUMNS}


COLUMNS = [
    "FID_k",
    "FID_g",
    "Div_k",
    "Div_g",
    "Pose recurrence",
    "Energy (m/s)",
    "BAS",
    "BAS madmom",
    "madmom shifted",
    "BAS librosa",
    "librosa shifted",
    "Style acc",
    "Style (encoder)",
    "Skating (cm/s)",
    "PFC",
    "Jerk at cuts",
    "Jerk inside",
]


def _cell(values, interval=None) -> str:
    """Mean over seeds, the seeds' spread where it is not negligible, and the songs' 90 % interval."""
    values = [v for v in values if not (isinstance(v, float) and np.isnan(v))]
    if not values:
        return "-"
    mean, spread = float(np.mean(values)), float(np.std(values))
    text = f"{mean:.3g}"
    if len(values) > 1 and spread > 0.01 * abs(mean):
        text += f" ± {spread:.2g}"
    if interval is not None and np.all(np.isfinite(interval)):
        text += f" [{interval[0]:.3g}, {interval[1]:.3g}]"
    return text


def run(out_dir: Path, seeds: int, tiny: bool) -> dict:
    start = time.perf_counter()
    h = Harness(tiny, seeds)
    ref = _reference(h)
    results, dances_by_row, intervals = {}, {}, {}
    for row in ROWS:
        per_seed, seeds_dances = [], []
        for seed in h.seeds if row.seeded else [0]:
            dances = h.run_row(row, seed)
            per_seed.append(row_metrics(h, dances, ref))
            dances_by_row.setdefault(row.name, dances)
            seeds_dances.append(dances)
        results[row.name] = per_seed
        # Training seeds are the spread the claims are about: their intervals draw songs for all seeds.
        drawn = seeds_dances if row.training_seeds else seeds_dances[:1]
        intervals[row.name] = song_intervals(h, drawn, ref, 20 if tiny else RESAMPLES)
        print(f"{row.name}: {per_seed[0]}", file=sys.stderr)
    unseen = songs_without_dances(h, tiny)
    elapsed = time.perf_counter() - start
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = _figures(h, dances_by_row, results, out_dir)
    _write_report(h, results, intervals, figures, out_dir, elapsed, tiny, unseen)
    return results


def songs_without_dances(h: Harness, tiny: bool) -> list[dict]:
    """The full model as a user runs it (default database, shipped encoders, default tracker) on the
    GPL songs of ``get-music.sh``, which have no real dance: BAS against madmom's and librosa's beats
    beside their half-beat-shifted chance, cuts per minute, skating, jerk at cuts, and the styles the
    independent judge sees in the dances (these songs are not ballroom: the styles come from the
    encoders' four training classes)."""
    from collections import Counter

    from pcdance_addon.music.analysis import analyze
    from pcdance_addon.synthesis.generate import generate
    from tools.check_music import music_dir
    from tools.reference_beats import librosa_beats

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


def _reference(h: Harness):
    """Features of the real training dances (the reference set), in 4-s windows of whole dances."""
    dances = (h.db.positions[h.db.source_index == k].reshape(-1, 22, 3) for k in range(len(h.db.sources)))
    return _features(dances)


def _figures(h: Harness, dances: dict, results: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    song = h.songs[0]
    full = dances["PC-Dance (full)"][0]
    real = dances[REAL][0]
    # 1. Music beats against motion beats.
    fig, ax = plt.subplots(figsize=(10, 2.6))
    span = min(20.0, song.n_units * 2.0)
    for b in song.beats[song.beats < span]:
        ax.axvline(b, color="0.75", lw=1)
    for y, (label, d) in enumerate((("real", real), ("PC-Dance", full))):
        mb = motion_beats(d.positions, FPS)
        mb = mb[mb < span]
        ax.plot(mb, np.full(len(mb), y), "|", ms=18, mew=2, label=label)
    ax.set_yticks([0, 1], ["real dance", "PC-Dance"])
    ax.set_xlabel(f"time in {song.name}'s excerpt (s); grey: music beats (BeatNet, which the dance is timed to)")
    ax.set_title("Music beats against motion beats (minima of joint speed)")
    fig.tight_layout()
    fig.savefig(out / "beats.png", dpi=110)
    names.append("beats.png")
    plt.close(fig)
    # 2. The cost terms along the chosen path.
    fig, ax = plt.subplots(figsize=(10, 3))
    steps = np.arange(len(full.path)) * 2.0
    for term, values in full.terms.items():
        ax.plot(steps, values, marker=".", label=term)
    ax.set_xlabel("song time (s)")
    ax.set_ylabel("cost")
    ax.set_title(f"Eq. 17 terms along PC-Dance's path for {song.name}")
    ax.legend(ncol=4, fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "cost_terms.png", dpi=110)
    names.append("cost_terms.png")
    plt.close(fig)
    # 3. A cut before and after smoothing.
    fig = _cut_strip(h, full, plt)
    fig.savefig(out / "cut_smoothing.png", dpi=110)
    names.append("cut_smoothing.png")
    plt.close(fig)
    # 4. FID per row.
    fig, ax = plt.subplots(figsize=(10, 3.4))
    rows = list(results)
    x = np.arange(len(rows))
    for k, key in enumerate(("FID_k", "FID_g")):
        means = [np.mean([r[key] for r in results[name]]) for name in rows]
        ax.bar(x + (k - 0.5) * 0.4, means, 0.4, label=key)
    ax.set_xticks(x, [n.replace(" (", "\n(").replace(", ", ",\n") for n in rows], fontsize=7)
    ax.set_ylabel("FID (lower is closer to real)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fid.png", dpi=110)
    names.append("fid.png")
    plt.close(fig)
    # 5. A contact sheet: every row's dance of the same song at the same frames.
    fig = _contact_sheet(dances, song, plt)
    fig.savefig(out / "contact_sheet.png", dpi=90)
    names.append("contact_sheet.png")
    plt.close(fig)
    return names


CONTACT_FRAMES = 8


def _stick_figure(ax, p, color) -> None:
    """Joints ``p`` [22, 3] as a front-view stick figure, centred on the root over the floor."""
    from pcdance_addon.motion.skeleton import PARENTS

    p = p - p[0] * [1, 0, 1]
    for j, parent in enumerate(PARENTS):
        if parent >= 0:
            ax.plot([p[parent, 0], p[j, 0]], [p[parent, 1], p[j, 1]], color=color, lw=1.5)
    ax.set_xlim(-0.9, 0.9)
    ax.set_ylim(-0.1, 2.0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _contact_sheet(dances: dict, song, plt):
    """One line per row: its dance of ``song`` at the same eight frames across the excerpt."""
    frames = np.linspace(0, song.n_units * 60 - 1, CONTACT_FRAMES).astype(int)
    fig, axes = plt.subplots(len(dances), CONTACT_FRAMES, figsize=(1.3 * CONTACT_FRAMES, 1.6 * len(dances)))
    for r, (name, row_dances) in enumerate(dances.items()):
        d = next(x for x in row_dances if x.song == song.name)
        for c, f in enumerate(frames):
            ax = axes[r, c]
            _stick_figure(ax, d.positions[min(f, len(d.positions) - 1)], f"C{r % 10}")
            if r == 0:
                ax.set_title(f"{f / FPS:.1f} s", fontsize=8)
        axes[r, 0].set_ylabel(name.replace(" (", "\n("), fontsize=6, rotation=0, ha="right", va="center")
    fig.suptitle(f"Every row's dance of {song.name} at the same frames (front view)")
    fig.tight_layout()
    return fig


def _cut_strip(h: Harness, full: Dance, plt):
    """Stick figures (side view) around PC-Dance's first cut, composed with and without smoothing."""
    from pcdance_addon.motion.skeleton import PARENTS

    smooth = compose(h.db, full.path, 4)
    raw = compose(h.db, full.path, 0)
    cut = int(smooth.cuts[0]) if len(smooth.cuts) else 60
    frames = list(range(max(cut - 4, 0), min(cut + 4, smooth.motion.n_frames)))
    fig, axes = plt.subplots(2, len(frames), figsize=(1.4 * len(frames), 4.2), sharey=True)
    for r, (label, composed) in enumerate((("no smoothing", raw), ("smoothed", smooth))):
        pos = composed.motion.positions()
        for c, f in enumerate(frames):
            ax = axes[r, c]
            p = pos[f] - pos[f, 0] * [1, 0, 1]
            for j, parent in enumerate(PARENTS):
                if parent >= 0:
                    ax.plot([p[parent, 0], p[j, 0]], [p[parent, 1], p[j, 1]], color="C0" if r else "C3", lw=2)
            ax.set_xlim(-0.8, 0.8)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_title(f"{f - cut:+d}", fontsize=8)
            if c == 0:
                ax.set_ylabel(label)
    fig.suptitle("Frames around a cut (0 = first frame of the next unit), front view")
    fig.tight_layout()
    return fig


CLAIMS = [
    # (claim, row a, row b, metric, a should be lower?)
    # PC-Dance's own, beyond the paper: beat sync (on in the full row) against the plain units.
    # BAS by madmom's beats: not the tracker PC-Dance dances to (BeatNet), so not its own measure.
    ("Beat sync puts the dance on the beat: BAS above the plain 2-s units", "PC-Dance (full)",
     "beat sync off (the paper's plain 2-s units)", "BAS madmom", False),
    ("... and above its own half-beat-shifted score (chance)", "PC-Dance (full)", "PC-Dance (full)",
     ("BAS madmom", "madmom shifted"), False),
    ("... and above the real dances (offsets tuned on BAS)", "PC-Dance (full)", REAL, "BAS madmom", False),
    ("... and above the real dances (start position and clock only)", "PC-Dance (full)",
     "Real dances (start position and clock only)", "BAS madmom", False),
    ("... and above a random walk", "PC-Dance (full)", "Random walk on the motion graph", "BAS madmom", False),
    ("... and by librosa's beats too, above the plain units", "PC-Dance (full)",
     "beat sync off (the paper's plain 2-s units)", "BAS librosa", False),
    ("Beat sync costs nothing in realism: FID_k no higher than the plain units'", "PC-Dance (full)",
     "beat sync off (the paper's plain 2-s units)", "FID_k", True),
    ("... nor FID_g", "PC-Dance (full)", "beat sync off (the paper's plain 2-s units)", "FID_g", True),
    ("... nor style accuracy lower", "PC-Dance (full)", "beat sync off (the paper's plain 2-s units)",
     "Style acc", False),
    ("PC-Dance is closer to real dances than a random walk on the graph (FID_k)", "PC-Dance (full)",
     "Random walk on the motion graph", "FID_k", True),
    ("... and on geometric features (FID_g)", "PC-Dance (full)", "Random walk on the motion graph", "FID_g", True),
    ("PC-Dance is closer to real dances than style retrieval without transitions (FID_k)", "PC-Dance (full)",
     "Style retrieval, no transitions", "FID_k", True),
    ("PC-Dance matches the song's style better than a random walk", "PC-Dance (full)",
     "Random walk on the motion graph", "Style acc", False),
    ("PC-Dance is more diverse than style retrieval (Div_k)", "PC-Dance (full)", "Style retrieval, no transitions",
     "Div_k", False),
    # The encoder ablations against the full encoders, each over the same 3 training seeds.
    ("The triplet loss helps: without it FID_k is higher", FULL_SEEDS, "without triplet loss", "FID_k", True),
    ("The triplet loss helps: without it style accuracy is lower", FULL_SEEDS, "without triplet loss",
     "Style acc", False),
    ("Rhythm alignment helps: with untrained rhythm encoders the beat alignment is lower", FULL_SEEDS,
     "without rhythm alignment (untrained rhythm encoders, lambda2 10)", "BAS madmom", False),
    ("Rhythm alignment helps: without the rhythm term the beat alignment is lower", "PC-Dance (full)",
     "without the rhythm term (lambda2 = 0)", "BAS madmom", False),
    ("The mirrored database dances closer to real (FID_k)", "PC-Dance, mirrored database", "PC-Dance (full)",
     "FID_k", True),
    ("The adaptive graph helps style: without it style accuracy is lower", "PC-Dance (full)",
     "without adaptive graph", "Style acc", False),
    ("Smoothing removes the jolt at cuts (jerk at cuts)", "PC-Dance (full)", "without smoothing", "Jerk at cuts", True),
]  # fmt: skip


def claim_verdict(mean_a, mean_b, interval_a, interval_b, lower: bool) -> str:
    """ "holds" when row a is better and the two rows' intervals over songs do not overlap, "no" when
    it is worse and they do not, "tie" when they overlap."""
    overlap = interval_a[0] <= interval_b[1] and interval_b[0] <= interval_a[1]
    if overlap:
        return "tie (intervals overlap)"
    better = mean_a < mean_b if lower else mean_a > mean_b
    return "holds" if better else "no"


def _claims(results: dict, intervals: dict) -> list[str]:
    """Each claim with both rows' means and intervals, and whether it holds here."""
    lines = ["| claim | PC-Dance or full | other row | holds here |", "| --- | ---: | ---: | --- |"]
    for claim, a, b, metric, lower in CLAIMS:
        # A pair of metrics compares two columns of one row (a score against its chance).
        metric_a, metric_b = metric if isinstance(metric, tuple) else (metric, metric)
        va = [r[metric_a] for r in results.get(a, []) if np.isfinite(r[metric_a])]
        vb = [r[metric_b] for r in results.get(b, []) if np.isfinite(r[metric_b])]
        ia, ib = intervals.get(a, {}).get(metric_a), intervals.get(b, {}).get(metric_b)
        if not va or not vb or ia is None or ib is None:
            lines.append(f"| {claim} | - | - | not measurable here |")
            continue
        ma, mb = np.mean(va), np.mean(vb)
        verdict = claim_verdict(ma, mb, ia, ib, lower)
        lines.append(f"| {claim} | {_cell(va, ia)} | {_cell(vb, ib)} | {verdict} |")
    return lines


def _write_report(
    h: Harness,
    results: dict,
    intervals: dict,
    figures: list[str],
    out: Path,
    elapsed: float,
    tiny: bool,
    unseen: list[dict] | None = None,
) -> None:
    lines = [
        "# Evaluation on Dance with Melody (held-out dances)",
        "",
        f"Command: `python -m tools.evaluate{' --tiny' if tiny else ''}` (`make eval`), {elapsed:.0f} s here.",
        "",
        f"Songs: {len(h.songs)} held-out dances of tools/split.json ({', '.join(s.name for s in h.songs)}), "
        f"{sum(s.n_units for s in h.songs) * 2} s of music in all. Database: the {len(h.db.sources)} training "
        f"dances, {h.db.n_units} units, graph of {h.graph.n_edges} edges. Seeds: {len(h.seeds)} for the rows "
        "with randomness. A cell is the mean over seeds (± their standard deviation where it exceeds 1 % of the "
        "mean) and [the 90 % bootstrap interval over the songs].",
        "",
        "| row | " + " | ".join(COLUMNS) + " |",
        "| --- |" + " ---: |" * len(COLUMNS),
    ]
    for name, per_seed in results.items():
        cells = [_cell([r[c] for r in per_seed], intervals[name][c]) for c in COLUMNS]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    anchors = [r for r in results.get("PC-Dance with 3 anchors", []) if "Anchor cm (before / after)" in r]
    if anchors:
        before = np.mean([r["Anchor cm (before / after)"][0] for r in anchors])
        after = np.mean([r["Anchor cm (before / after)"][1] for r in anchors])
        lines += [
            "",
            f"Anchor fidelity (3 anchors per song, poses of the real dance): mean joint error {before:.2f} cm "
            f"before the blend, {after:.2g} cm after.",
        ]
    real_judged = [s.style for s in h.songs], [h.judge.predict(s.real.positions()) for s in h.songs]
    hits = [w == style for style, windows in zip(*real_judged, strict=True) for w in windows]
    lines += [
        "",
        f"The style judge's accuracy on the real test dances, the ceiling of the Style acc column: "
        f"{np.mean(hits):.3f} over {len(hits)} windows of 4 s.",
    ]
    lines += ["", "## The paper's claims, and PC-Dance's own, on this data", ""] + _claims(results, intervals)
    if unseen:
        lines += [
            "",
            "## Songs without dances",
            "",
            "The full model as a user runs it (the shipped database, encoders and beat tracker) on the GPL songs "
            "of `../shared/data/get-music.sh`. BAS by madmom's and by librosa's beats, each beside the same beats "
            "shifted by half a beat (chance). Styles: the independent judge's reading of the dance's 4-s windows; "
            "these songs are not ballroom, so no style is right.",
            "",
            "| song | BAS madmom | shifted | BAS librosa | shifted | cuts per minute | skating (cm/s) | jerk at cuts "
            "| judged styles |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for r in unseen:
            lines.append(
                f"| {r['song']} | {r['madmom']:.3f} | {r['madmom_shifted']:.3f} | {r['librosa']:.3f} | "
                f"{r['librosa_shifted']:.3f} | {r['cuts per minute']:.1f} | {r['skating']:.2f} | "
                f"{r['jerk at cuts']:.0f} | {r['styles']} |"
            )
    lines += [
        "",
        "## Metrics",
        "",
        "- FID_k, FID_g: Fréchet distance to the real training dances on kinetic and geometric features "
        "(tools/eval_metrics.py, after AIST++), in 4-s windows, normalised by the real set's mean and std. Div_k, "
        "Div_g: mean pairwise distance of a row's windows. Pose recurrence: the share of a dance's poses (10 a "
        "second, facing forward) within 3 cm of a pose at least 8 s earlier; Energy: its mean joint speed "
        "relative to the joints' centre (tools/variety_metrics.py). This is the AIST++/Bailando protocol, not "
        "the paper's own FID on motion-autoencoder features (no autoencoder is trained here).",
        "- BAS: Bailando's beat alignment score of the excerpt's beats against motion beats (minima of the "
        "mean joint speed), sigma 0.05 s. *BAS*: the beats of the add-on's default tracker (BeatNet), which "
        "PC-Dance dances to. *BAS madmom*, *BAS librosa*: madmom's beats and librosa's own tracker on librosa's "
        "own decoding, neither what the dance was timed to; *shifted*: the same beats moved by half their "
        "median interval, the score of a dance that ignores the beat. The claims use BAS madmom.",
        "- Style acc: the independent style judge (tools/style_judge.py): logistic regression on the kinetic "
        "and geometric features of 4-s windows of the real training dances, which shares no weights or "
        "features with the encoders. Each window of a dance is judged against the song's style. *Style "
        "(encoder)*: the earlier measure, each 2-s unit by the nearest style centroid in the shipped dance "
        "encoder's space, which PC-Dance optimises: not independent.",
        "- Real rows: *BAS-tuned offsets* read each test dance with the per-dance offset that maximised BAS "
        "against its song (tools/check_dance_alignment.py); *start position and clock only* uses the "
        "pairing's start position and the set's clock correction, nothing chosen on BAS.",
        "- Skating: mean horizontal speed of contact feet (cm/s). PFC: EDGE's physical foot contact score "
        "(lower is better). Jerk (m/s³) within 2 frames of a cut and elsewhere.",
        "",
        "## Reading the table",
        "",
        "- The intervals come from drawing the songs with replacement. A draw repeats dances, which narrows "
        "a row's spread of windows, so a bootstrap FID tends to sit above the FID of all songs: read an "
        "interval as how much a figure depends on which songs are in the set. A claim holds only where the "
        "two rows' intervals do not overlap.",
        '- For the beat-sync claims that say "no higher", a tie is what is claimed: no difference these songs '
        "can show.",
        "- The reference set of both FIDs is the training dances, which are also the database. Rows built from "
        "database units (random walk, PC-Dance) reuse that very motion, so they can score below the real test "
        "dances, which are other dances: the real row is the distance between two sets of real dances, not a "
        "lower bound for graph methods.",
        "- Seeds 0, 1 and 2: seed 0 is PC-Dance's best dance, the others are its variations (Variation 0.25), "
        "so a PC-Dance row's spread over seeds is how much the figure moves between near-best dances; the "
        "random walk's spread is the variation of a stochastic baseline.",
        f"- The rows `{FULL_SEEDS}`, `without triplet loss` and `without rhythm alignment` are the encoder "
        "ablation: seed k is the best dance (synthesis seed 0) with the encoders trained with seed k, so their "
        "spread is the training's, and their intervals draw the songs once for all three seeds.",
        f"- {sum(s.style == 'W' for s in h.songs)} of the {len(h.songs)} test songs are waltzes, so style "
        "accuracy is mostly about waltz songs.",
        "",
        "## Figures",
        "",
    ]
    lines += [f"![{f}]({f})" for f in figures]
    if h.notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in h.notes]
    (out / "eval.md").write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "reports")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tiny", action="store_true", help="4 training dances, 2 short songs, 1 seed")
    args = parser.parse_args(argv)
    run(args.out, args.seeds, args.tiny)
    print(f"wrote {args.out / 'eval.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
