# SPDX-License-Identifier: GPL-3.0-or-later
"""Fit the song-style classifier the add-on shows (models/music_style_head.npz) and its model card.

    python -m tools.fit_style_head [--pairs build/pairs.npz] [--split tools/split.json] [--out models]

The shipped music encoder embeds every paired music unit (tools/paired_dataset.py); a multinomial
logistic regression (scikit-learn, balanced class weights: the training songs are mostly waltzes)
is fitted on the original (unaugmented) units of every dance outside the test split. The test
dances are read once, for the card: per-unit accuracy, and the song-level style the add-on
reports (probabilities averaged over a song's units, ``pcdance_addon.synthesis.song_style``), per
test song.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from pcdance_addon.errors import PCDanceError
from pcdance_addon.files import atomic_write, write_text_atomic
from pcdance_addon.synthesis.encoders import embed_dance, embed_music
from pcdance_addon.synthesis.song_style import HEAD_FILE, STYLE_NAMES, song_style
from tools.paired_dataset import STYLES, load_pairs, original_pairs, split_masks
from tools.shared_data import REPO
from tools.train_seeds import SEEDS, run_dir

C = 1.0  # scikit-learn's default regularisation, not tuned
STYLE_NAMES_INDEX = {STYLE_NAMES[c]: k for k, c in enumerate(STYLES)}


def fit(embedding: np.ndarray, style: np.ndarray, seed: int = 0):
    """Weights [classes, 32], biases and class letters of the classifier fitted on these units."""
    from sklearn.linear_model import LogisticRegression

    model = LogisticRegression(C=C, class_weight="balanced", max_iter=5000, random_state=seed)
    model.fit(embedding, style)
    letters = tuple(STYLES[int(c)] for c in model.classes_)
    return model.coef_.astype(np.float32), model.intercept_.astype(np.float32), letters


def song_rows(data, mask, embedding, models_dir) -> list[dict]:
    """The add-on's song-level style for every dance in ``mask``, against the dance's style."""
    rows = []
    names = data["dance_names"].tolist()
    for dance in np.unique(data["dance"][mask]):
        units = mask & (data["dance"] == dance)
        # The pairs hold only units under the dance: every one has a pulse (ballroom songs).
        found = song_style(embedding[units], data["music_rhythm"][units], n_beats=2, models_dir=models_dir)
        truth = STYLE_NAMES[STYLES[int(data["style"][units][0])]]
        rows.append({"dance": names[dance], "truth": truth, "found": found.style, "confidence": found.confidence})
    return rows


def per_class(pred: np.ndarray, truth: np.ndarray) -> dict:
    return {STYLE_NAMES[STYLES[c]]: float(np.mean(pred[truth == c] == c)) for c in np.unique(truth)}


def database_styles(data, train_mask, models_dir) -> dict:
    """What the dance encoder makes of the default database: a classifier fitted the same way on
    the training dances' dance-style embeddings (for this card only, not shipped), applied to the
    embeddings the database stores; per source style, the share of units given each class, and the
    classifier's per-unit accuracy on the test dances."""
    from pcdance_addon import DEFAULT_DATABASE
    from pcdance_addon.formats.database import load_database

    dance_embedding, _ = embed_dance(data["dance_rot6d"], data["dance_rhythm"], models_dir)
    weight, bias, classes = fit(dance_embedding[train_mask], data["style"][train_mask])
    test = ~train_mask
    pred = np.array([STYLES.index(classes[k]) for k in (dance_embedding[test] @ weight.T + bias).argmax(axis=1)])
    accuracy = per_class(pred, data["style"][test])
    db = load_database(DEFAULT_DATABASE)
    letters = np.array(classes)[(db.style_embedding @ weight.T + bias).argmax(axis=1)]
    source_style = np.array([db.sources[i].get("style", "?") for i in db.source_index])
    table = {}
    for style in sorted(set(source_style)):
        units = letters[source_style == style]
        table[style] = {"units": len(units), **{STYLE_NAMES[c]: float(np.mean(units == c)) for c in STYLES}}
    return {"test_accuracy": accuracy, "table": table}


def _over_seeds_lines(over: dict | None) -> list[str]:
    """The card's lines for the same fit on every training seed's encoder (none if not trained here)."""
    if not over:
        return []
    f, n = over["figures"], over["n_songs"]

    def pct(key):
        mean, interval, values = f[key]
        if interval is None:
            return f"{100 * mean:.1f} % ({100 * min(values):.0f}-{100 * max(values):.0f})"
        return f"{100 * mean:.1f} % [{100 * interval[0]:.1f}, {100 * interval[1]:.1f}]"

    per = ", ".join(f"{STYLE_NAMES[c]} {pct(f'music_{c}')}" for c in STYLES if f"music_{c}" in f)
    songs_mean, songs_interval, _ = f["songs"]
    return [
        f"- The same fit on each of the {over['seeds']} training seeds' full encoders (build/train; mean, [90 %",
        "  bootstrap interval over the test dances] or (range over seeds) for a style with one test dance):",
        f"  per unit {pct('music_balanced')} balanced, {pct('music_overall')} overall;",
        f"  {per};",
        f"  per song {n * songs_mean:.1f} of {n} [{n * songs_interval[0]:.1f}, {n * songs_interval[1]:.1f}] right.",
    ]


def card(figures: dict, head_path: Path) -> str:
    import hashlib

    unit = figures["test_units"]
    lines = [
        "# Song-style classifier",
        "",
        "`music_style_head.npz`: a linear classifier (weights [4, 32], biases [4]) on the music encoder's style",
        "embedding of a 2-s unit. The add-on averages its probabilities over a song's audible units and shows the",
        "class with the highest average, with that average as its confidence",
        "(`pcdance_addon/synthesis/song_style.py`). A song without a steady pulse, or without an audible unit, is",
        "shown as unknown.",
        "",
        "- Data: the music units paired with Dance with Melody's dances (tools/paired_dataset.py), embedded by the",
        f"  shipped `music_encoder.onnx`; {figures['train_units']} units of the dances outside the test split (the",
        "  encoders' training dances). The data never ships.",
        f"- Fit: `python -m tools.fit_style_head` (in `make train`); multinomial logistic regression, C = {C} (the",
        "  library's default, not tuned), balanced class weights.",
        "- The classes are the training data's four ballroom styles: cha-cha, rumba, tango, waltz. Any other music",
        "  (the default database is CMU salsa, ballet and others) is given the nearest of them.",
        "",
        f"## Test dances (read once, for this card; {unit['count']} units, {len(figures['songs'])} songs)",
        "",
        f"- Per unit: {100 * unit['accuracy']:.1f} % overall, {100 * unit['balanced']:.1f} % balanced ("
        + ", ".join(f"{k} {100 * v:.1f} %" for k, v in unit["per_class"].items())
        + ").",
        f"- Per song (the style the add-on shows): {figures['songs_right']} of {len(figures['songs'])} right.",
        *_over_seeds_lines(figures.get("over_seeds")),
        "  The test split has one cha-cha and one rumba song and no tango, so the per-song figure is mostly",
        "  about waltz. The shipped classifier is the fit on the shipped encoder (training seed 0);",
        "  models/encoders.md gives the encoders' own style classifier over the same seeds.",
        "",
        "| test dance | style | shown | confidence |",
        "| --- | --- | --- | ---: |",
    ]
    for r in figures["songs"]:
        lines.append(f"| {r['dance']} | {r['truth']} | {r['found']} | {100 * r['confidence']:.0f} % |")
    db = figures["database"]
    lines += [
        "",
        "## What the dance encoder makes of the default database",
        "",
        "The encoders were trained on ballroom dances; the default database is CMU salsa, ballet, modern and",
        "others. A classifier fitted the same way on the training dances' *dance* style embeddings (per-unit",
        "accuracy on the test dances: "
        + ", ".join(f"{k} {100 * v:.1f} %" for k, v in db["test_accuracy"].items())
        + "; for this table only, not shipped)",
        "gives the database's units these styles, so the style term of the search matches a waltz song with the",
        "units in the waltz column:",
        "",
        "| CMU source style | units | " + " | ".join(STYLE_NAMES[c] for c in STYLES) + " |",
        "| --- | ---: | " + " | ".join("---:" for _ in STYLES) + " |",
    ]
    for style, row in db["table"].items():
        shares = " | ".join(f"{100 * row[STYLE_NAMES[c]]:.0f} %" for c in STYLES)
        lines.append(f"| {style} | {row['units']} | {shares} |")
    digest = hashlib.sha256(head_path.read_bytes()).hexdigest()
    lines += ["", "## File", "", f"- `models/{HEAD_FILE}`: SHA-256 `{digest}`", ""]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=Path, default=REPO / "build" / "pairs.npz")
    parser.add_argument("--split", type=Path, default=REPO / "tools" / "split.json")
    parser.add_argument("--out", type=Path, default=REPO / "models", help="folder of the music encoder and the head")
    args = parser.parse_args(argv)
    try:
        return fit_and_write(args)
    except PCDanceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def fit_head(data, train_mask, test_mask, models_dir: Path) -> dict:
    """Fit the head on the music embeddings of ``models_dir``'s encoder, write it there, and score it
    on the test units: per unit and per song (the add-on's song-level style)."""
    embedding, _ = embed_music(data["music_logmel"], data["music_rhythm"], models_dir)
    weight, bias, classes = fit(embedding[train_mask], data["style"][train_mask])
    head_path = models_dir / HEAD_FILE
    with atomic_write(head_path) as f:
        np.savez(f, weight=weight, bias=bias, classes=np.array(classes))
    from pcdance_addon.synthesis import song_style as style_module

    style_module.load_head.cache_clear()
    logits = embedding[test_mask] @ weight.T + bias
    pred = np.array([STYLES.index(classes[k]) for k in logits.argmax(axis=1)])
    truth = data["style"][test_mask]
    classes_acc = per_class(pred, truth)
    songs = song_rows(data, test_mask, embedding, models_dir)
    return {
        "head_path": head_path,
        "pred": pred,
        "test_units": {
            "count": int(test_mask.sum()),
            "accuracy": float(np.mean(pred == truth)),
            "balanced": float(np.mean(list(classes_acc.values()))),
            "per_class": classes_acc,
        },
        "songs": songs,
        "songs_right": sum(r["truth"] == r["found"] for r in songs),
    }


def seed_figures(data, train_mask, test_mask, seed_dirs: list[Path]) -> dict:
    """The same fit on each training seed's full encoder: figures as mean over seeds with a 90 %
    bootstrap interval over the test dances (tools/write_model_card.figures)."""
    from tools.write_model_card import figures as card_figures

    reports = []
    truth, dances = data["style"][test_mask], data["dance"][test_mask]
    names = data["dance_names"].tolist()
    for models_dir in seed_dirs:
        head = fit_head(data, train_mask, test_mask, models_dir)
        songs = {
            str(names.index(r["dance"])): {
                "truth": STYLE_NAMES_INDEX[r["truth"]],
                "found": STYLE_NAMES_INDEX.get(r["found"], -1),
            }
            for r in head["songs"]
        }
        units = {"dance": dances.tolist(), "truth": truth.tolist(), "music_pred": head["pred"].tolist()}
        per = {STYLES[STYLE_NAMES_INDEX[k]]: v for k, v in head["test_units"]["per_class"].items()}
        reports.append({"test": {"units": units, "songs": songs, "music_style_accuracy": {"per_class": per}}})
    out = card_figures(reports)
    return {"seeds": len(seed_dirs), "n_songs": len(reports[0]["test"]["songs"]), "figures": out}


def fit_and_write(args) -> int:
    """Fit the head on ``args.pairs`` (split by ``args.split``), write it and its card into ``args.out``."""
    data, masks = load_pairs(args.pairs, args.split)  # names a missing or broken file, before any work
    pmask = split_masks(data, masks)
    data = original_pairs(data)
    # Every dance outside the test split, as the encoders (nothing is chosen here: C is the default).
    train_mask, test_mask = pmask["train"], pmask["test"]
    shipped = fit_head(data, train_mask, test_mask, args.out)
    figures = {
        "train_units": int(train_mask.sum()),
        "test_units": shipped["test_units"],
        "songs": shipped["songs"],
        "songs_right": shipped["songs_right"],
        "database": database_styles(data, train_mask, args.out),
    }
    seed_dirs = [run_dir("full", s) for s in SEEDS]
    if all((d / "music_encoder.onnx").exists() for d in seed_dirs):
        figures["over_seeds"] = seed_figures(data, train_mask, test_mask, seed_dirs)
    print(json.dumps({k: v for k, v in figures.items() if k != "over_seeds"}, indent=2))
    write_text_atomic(args.out / "music_style_head.md", card(figures, shipped["head_path"]))
    print(f"wrote {shipped['head_path']} and {args.out / 'music_style_head.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
