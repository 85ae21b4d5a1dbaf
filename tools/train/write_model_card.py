# SPDX-License-Identifier: GPL-3.0-or-later
"""Write models/encoders.md from the training reports in build/train (see `make train`).

Every figure is a mean over the training seeds with a 90 % bootstrap interval over the test
dances: a resample draws the test dances with replacement, and the figure is computed for every
seed on the same draw and averaged. A claim that one variant beats another is called "holds" only
where the two intervals do not overlap.
"""

import hashlib
import json
import sys

import numpy as np

from tools.data.paired_dataset import FOLDS, STYLES
from tools.data.shared_data import ENCODER_ARTIFACTS as ARTIFACTS
from tools.data.shared_data import REPO, SPLIT_FILE
from tools.train.train_seeds import SEEDS, TRAIN_DIR, fold_dir, run_dir

MODELS = REPO / "models"
RESAMPLES = 2000
LABELS = {
    "full": "full",
    "no_triplet": "without triplet",
    "no_rhythm": "without rhythm alignment",
    "untrained": "untrained (floor)",
}
NAMES = {"C": "cha-cha", "R": "rumba", "T": "tango", "W": "waltz"}


def _balanced(pred, truth) -> float:
    return float(np.mean([np.mean(pred[truth == c] == c) for c in np.unique(truth)]))


def unit_figures(units: dict, dances: np.ndarray) -> dict:
    """The figures of one seed's test units, restricted to (a draw of) ``dances``, with repeats; the
    dance-style and retrieval figures only where the units carry ``dance_pred`` and ``rank``."""
    d = np.asarray(units["dance"])
    rows = np.concatenate([np.flatnonzero(d == k) for k in dances])
    truth = np.asarray(units["truth"])[rows]
    music = np.asarray(units["music_pred"])[rows]
    out = {"music_balanced": _balanced(music, truth), "music_overall": float(np.mean(music == truth))}
    if "dance_pred" in units:
        out["dance_balanced"] = _balanced(np.asarray(units["dance_pred"])[rows], truth)
    if "rank" in units:
        rank = np.asarray(units["rank"])[rows]
        out["median_rank"], out["recall_at_10"] = float(np.median(rank)), float(np.mean(rank <= 10))
    return out


def songs_right(songs: dict, dances) -> float:
    return float(np.mean([songs[str(k)]["truth"] == songs[str(k)]["found"] for k in dances]))


def figures(reports: list[dict], resamples: int = RESAMPLES) -> dict:
    """name -> (mean over seeds, (5th, 95th) percentile over the dance bootstrap, per-seed values)."""
    dances = np.unique(reports[0]["test"]["units"]["dance"])

    def all_of(draw):
        per_seed = [
            unit_figures(r["test"]["units"], draw) | {"songs": songs_right(r["test"]["songs"], draw)} for r in reports
        ]
        return {k: [p[k] for p in per_seed] for k in per_seed[0]}

    whole = all_of(dances)
    rng = np.random.default_rng(0)
    draws = [all_of(rng.choice(dances, len(dances), replace=True)) for _ in range(resamples)]
    out = {}
    for key, values in whole.items():
        means = np.array([np.mean(d[key]) for d in draws])
        out[key] = (float(np.mean(values)), tuple(np.percentile(means, [5, 95]).tolist()), values)
    for style in STYLES:
        per = [r["test"]["music_style_accuracy"]["per_class"].get(style) for r in reports]
        if per[0] is not None:
            out[f"music_{style}"] = (float(np.mean(per)), None, per)
    return out


def _pct(fig, digits=1) -> str:
    mean, interval, values = fig
    text = f"{100 * mean:.{digits}f} %"
    if interval is not None:
        text += f" [{100 * interval[0]:.{digits}f}, {100 * interval[1]:.{digits}f}]"
    elif len(values) > 1:
        text += f" ({100 * min(values):.0f}-{100 * max(values):.0f})"
    return text


def _songs(fig, n: int) -> str:
    """A share of songs as a count of ``n``: mean over seeds and [interval]."""
    mean, interval, _ = fig
    return f"{n * mean:.1f} of {n} [{n * interval[0]:.1f}, {n * interval[1]:.1f}]"


def verdict(a, b, higher_is_better: bool = True) -> str:
    """'holds' when a beats b with intervals apart, 'reversed' when b beats a so, else 'not shown'."""
    (_, ia, _), (_, ib, _) = a, b
    if ia[0] > ib[1]:
        return "holds" if higher_is_better else "reversed"
    if ia[1] < ib[0]:
        return "reversed" if higher_is_better else "holds"
    return "not shown (intervals overlap)"


def load_reports(seeds=SEEDS) -> tuple[dict[str, list[dict]], dict, list[dict]]:
    """The final fits' reports per variant, the epoch choice, and the folds' reports."""
    paths = {v: [run_dir(v, s) / "report.json" for s in seeds] for v in LABELS}
    needed = [p for ps in paths.values() for p in ps] + [TRAIN_DIR / "epochs.json"]
    needed += [fold_dir(k) / "report.json" for k in range(FOLDS)]
    missing = [str(p) for p in needed if not p.is_file()]
    if missing:
        raise SystemExit(
            f"error: training reports missing ({', '.join(missing)}): run python -m tools.train.train_seeds"
        )
    out = {v: [json.loads(p.read_text()) for p in ps] for v, ps in paths.items()}
    epochs = json.loads((TRAIN_DIR / "epochs.json").read_text())
    folds = [json.loads((fold_dir(k) / "report.json").read_text()) for k in range(FOLDS)]
    return out, epochs, folds


def card(reports: dict[str, list[dict]], epochs: dict, folds: list[dict]) -> str:
    split = json.loads(SPLIT_FILE.read_text())
    full = reports["full"][0]
    figs = {v: figures(r) for v, r in reports.items()}
    seeds = [r["seed"] for r in reports["full"]]
    seconds = np.mean([r["seconds"] for r in reports["full"]])
    f = figs["full"]
    n_songs = len(full["test"]["songs"])
    fold_rows = []
    for k, r in enumerate(folds):
        acc = r["validation"]["music_style_accuracy"]
        per = ", ".join(f"{NAMES[c]} {100 * v:.0f} %" for c, v in acc["per_class"].items())
        low = int(np.argmin(r["validation_loss"])) + 1
        fold_rows.append(
            f"  - fold {k} ({', '.join(split['folds'][k])}): lowest at epoch {low}; after {r['epochs_run']} "
            f"epochs, music style {100 * acc['balanced']:.0f} % balanced ({per})"
        )
    lines = [
        "# M2D-Align encoders",
        "",
        "`music_encoder.onnx` (log-mel [N,1,96,200], rhythm [N,2,200]) and `dance_encoder.onnx` (rot6d [N,6,22,60],",
        "rhythm [N,5,60]), each giving a style and a rhythm embedding [N,32]. Beside them, not shipped (nothing",
        "loads them at run time): `tools/train/encoder_artifacts/rhythm_centroids.npz`, the 13 K-means pseudo-label",
        "centroids, and `tools/train/encoder_artifacts/encoder_reference_io.npz`, PyTorch's outputs at export for the",
        "parity test.",
        "",
        "**What they were trained on, and what they are used on.** The encoders learned from ballroom dances",
        "(cha-cha, rumba, tango, waltz) and their songs. The default database is CMU motion capture: salsa,",
        "ballet and modern, animal-imitation and folk dances, none of them ballroom. The search compares a song's",
        "embedding with the database's, so it matches a song to the database units that look most like the",
        "ballroom style it hears. The Dance Style setting can ask for another style instead",
        "(models/style_prototypes.md).",
        "",
        "- Data: Dance with Melody (Tang et al. 2018), the 39 dances with songs, paired per 2-s unit on the",
        "  corrected clock with each dance's offset (tools/data/paired_dataset.py,",
        "  tools/data/dance_with_melody_alignment.json).",
        "  The data itself never ships; these weights do.",
        "- Augmentation (training dances only): time-stretch of music and dance together (rates 0.92 and 1.08),",
        "  pitch shift of the music (-2 and +2 semitones), the dance's mirror image, a gain of 0 to -6 dB on a",
        "  music unit.",
        f"- Split (tools/data/split.json, whole dances, stratified by style): {len(split['test'])} test dances "
        f"({full['test_units']} units: {', '.join(split['test'])}), read once per run, after training; the other "
        f"{len(split['train']) + len(split['validation'])} dances ({full['train_units']} units, "
        f"{full['train_rows_with_augmentation']} music units with the copies) train.",
        f"- Epochs by {len(folds)}-fold cross-validation over the training dances (whole dances; each style with",
        "  three or more dances dealt round the folds; tango's one dance always trains): the full model, seed 0,",
        f"  {folds[0]['epochs_run']} epochs with each fold held out; the count is the epoch of the lowest mean "
        f"validation loss, **{epochs['epochs']}**.",
        *fold_rows,
        "  Four cha-cha dances exist and one is a test dance, so a fold trains on two. A single fixed validation",
        "  split (25 dances training), tried first on 2026-12-15, left two as well: its held-out cha-cha dance",
        "  was read as rumba (0 % right in both full-model seeds run, 18 % without the triplet loss). So the final",
        "  fits train on all three and the folds only choose the epoch count. Said plainly: those fixed-split runs",
        "  also printed test figures (cha-cha 0 %), and one trial fit on all 31 dances was scored on the test",
        "  dances before this recipe was fixed; the test split was looked at, though nothing was tuned on it.",
        "  A moving average of the weights (`--ema 0.98`, 2026-12-15, the same folds, seed 0) was tried as a",
        "  steadier last epoch and not adopted by the rule fixed before the run (a lower mean validation loss",
        "  minimum wins): 6.39 at epoch 56 against 5.95 at epoch 36 without it.",
        f"- Training: `make train`; Adam, batch 128, lr 1e-3, {full['epochs_run']} epochs of "
        f"{full['train_units']} drawn pairs, each style",
        f"  equally likely (a balanced sampler); the last epoch kept; {seconds:.0f} s a run on one CPU thread,",
        "  deterministic (seeded torch, sampler and K-means; deterministic algorithms; threads pinned). The paper",
        "  ran 1000 epochs.",
        "- Losses: paired L2 + shared-classifier cross-entropy + triplet (margin 0.5, hardest negative of another",
        "  style in the batch); rhythm: fusion cross-entropy on the 13 pseudo-labels + paired L2.",
        f"- Shipped: the full model of seed {seeds[0]} (fixed in advance, not picked by a figure). ONNX parity at",
        f"  export (max abs difference to PyTorch): {full['onnx_parity_max_abs']}.",
        "",
        f"## Test figures ({len(seeds)} seeds)",
        "",
        "A cell is the mean over the seeds and [its 90 % bootstrap interval over the test dances]. The test",
        "split has one cha-cha and one rumba dance and no tango (the only tango dance trains), so a per-style",
        "figure has no interval over dances: it is shown with its range over the seeds.",
        "",
        f"- Music style accuracy (full): {_pct(f['music_balanced'])} balanced, {_pct(f['music_overall'])} overall;",
        "  per style " + ", ".join(f"{NAMES[s]} {_pct(f[f'music_{s}'])}" for s in STYLES if f"music_{s}" in f) + ".",
        "  The paper reports 74.1 % overall on its own data. These figures are the networks' own style",
        "  classifier (training only); the style the add-on shows comes from a classifier on these",
        "  embeddings with the bar length and tempo, cross-validated in models/music_style_head.md.",
        f"- The song's style (the style with the highest mean probability over a test song's units): "
        f"{_songs(f['songs'], n_songs)} songs right.",
        "",
        "| model | music style (balanced) | songs right | dance style (balanced) | median rank of own dance unit "
        "| recall at 10 |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    pool = len(full["test"]["units"]["rank"])
    for variant, label in LABELS.items():
        g = figs[variant]
        rank = g["median_rank"]
        lines.append(
            f"| {label} | {_pct(g['music_balanced'])} | {_songs(g['songs'], n_songs)} | {_pct(g['dance_balanced'])} | "
            f"{rank[0]:.0f} [{rank[1][0]:.0f}, {rank[1][1]:.0f}] of {pool} | {_pct(g['recall_at_10'])} |"
        )
    claims = [
        ("the triplet loss improves retrieval (recall at 10)", "full", "no_triplet", "recall_at_10", True),
        ("the triplet loss improves the music style accuracy", "full", "no_triplet", "music_balanced", True),
        ("the rhythm alignment improves retrieval (recall at 10)", "full", "no_rhythm", "recall_at_10", True),
        ("training beats the untrained floor at retrieval", "full", "untrained", "recall_at_10", True),
        ("training beats the untrained floor at music style", "full", "untrained", "music_balanced", True),
    ]
    lines += ["", "## The paper's claims on this data", ""]
    for text, a, b, key, higher in claims:
        lines.append(f"- {text}: **{verdict(figs[a][key], figs[b][key], higher)}**.")
    lines += [
        "",
        "Caveats, measured here, not assumed:",
        "- Style and rhythm are separate networks, so with the same seed the run without rhythm alignment has",
        "  the full model's style figures; only its rhythm embeddings (untrained) differ.",
        "- Eight test dances, six of them waltz: the intervals are wide, and a figure for one style rests on one",
        "  dance.",
        "",
        "## Files",
        "",
    ]
    for folder, name in (
        (MODELS, "music_encoder.onnx"),
        (MODELS, "dance_encoder.onnx"),
        (ARTIFACTS, "rhythm_centroids.npz"),
        (ARTIFACTS, "encoder_reference_io.npz"),
    ):
        where = folder.relative_to(REPO)
        lines.append(f"- `{where}/{name}`: SHA-256 `{hashlib.sha256((folder / name).read_bytes()).hexdigest()}`")
    return "\n".join(lines) + "\n"


def main() -> int:
    text = card(*load_reports())
    (MODELS / "encoders.md").write_text(text)
    print(text)
    print(f"wrote {MODELS / 'encoders.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
