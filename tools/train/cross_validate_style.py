# SPDX-License-Identifier: GPL-3.0-or-later
"""Leave-one-dance-out cross-validation of the song-style classifier, with its baselines.

    python -m tools.train.cross_validate_style [--features build/style_songs.npz] [--out build/style_cv.md]

Reads ``tools.train.style_song_features``'s file (all 39 Dance with Melody songs). Each song is held out
in turn; every choice (the regularisation C of the song-level models) is made by a second
leave-one-out inside the other 38, never on the held-out song. Models:

- **majority**: the most common style of the other songs (waltz);
- **tempo**: the beat tempo with its octave folded away (``song_style.tempo_angle``: 60, 120 and 240
  bpm are one point), a logistic regression;
- **meter + tempo**: the same, with the bar length (3 or 4 beats, ``MusicAnalysis.beats_per_bar``);
- **embedding** (the shipped classifier's unit stage alone, the add-on's method before meter and
  tempo): a logistic regression (C 1, balanced) on the units' style embeddings, its probabilities
  averaged over the song's audible units;
- **embedding + meter + tempo** (the shipped one, ``song_style.song_inputs``): a song-level logistic
  regression on the embedding model's pooled log-probabilities (from the inner folds' fits, so never
  on a song the fit saw) with meter and tempo.

Per song: balanced accuracy (the mean of the styles' recalls) over the four styles and over the
three with more than one song, with a 90 % bootstrap interval over songs (resampled within each
style), the paired difference against the tempo model, a confusion matrix and a reliability table
(confidence bands against how often the model is right in them).

Two limits the figures carry: Dance with Melody has one tango, so a left-out tango has none to
learn from and is never named; and the shipped music encoder was trained on the 31 songs outside
the test split, so the embedding models see those songs' embeddings as the encoder learnt them
(optimistic for them). The tempo and meter features come from the beat tracker alone.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from pcdance_addon.files import write_text_atomic
from pcdance_addon.synthesis.song_style import STYLE_NAMES, bars_of_three, song_inputs, tempo_angle
from tools.data.shared_data import REPO, needs_data
from tools.train.style_song_features import DEFAULT_OUT as DEFAULT_FEATURES
from tools.train.style_song_features import load_features, test_split_songs

LETTERS = tuple(STYLE_NAMES)
C_GRID = (0.1, 1.0, 10.0)
UNIT_C = 1.0  # the unit stage's: scikit-learn's default, not tuned
BOOTSTRAP = 2000
BANDS = ((0.0, 0.5), (0.5, 0.7), (0.7, 0.9), (0.9, 1.01))
# "Unsure" below the lowest of these confidences at which the out-of-fold songs named are right 9
# times in 10 (SURE_ACCURACY); the rule is fixed, the threshold comes from the folds.
UNSURE_GRID = (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
SURE_ACCURACY = 0.9


def song_units(features):
    """Per song, (its units' style embeddings, its audible mask)."""
    bounds = np.concatenate([[0], np.cumsum(features["unit_counts"])])
    return [
        (features["style_embedding"][lo:hi], features["audible"][lo:hi])
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)
    ]


def tempo_features(features) -> np.ndarray:
    """The tempo with its octave folded away (the shipped song stage's own input), [songs, 2]."""
    return tempo_angle(features["tempo_bpm"])


def meter_features(features) -> np.ndarray:
    """Bars of 3 beats (1) or not (0), as the add-on's decoder hears the song, [songs, 1]."""
    return bars_of_three(features["bar_length"])


def logistic(c: float, seed: int = 0):
    from sklearn.linear_model import LogisticRegression

    return LogisticRegression(C=c, class_weight="balanced", max_iter=5000, random_state=seed)


def proba(model, x) -> np.ndarray:
    """Probabilities over all LETTERS (0 for a class the fit never saw)."""
    out = np.zeros((len(x), len(LETTERS)))
    out[:, model.classes_] = model.predict_proba(x)
    return out


def balanced(pred: np.ndarray, truth: np.ndarray, classes) -> float:
    return float(np.mean([np.mean(pred[truth == c] == c) for c in classes if (truth == c).any()]))


def standardisation(train) -> tuple[np.ndarray, np.ndarray]:
    """The mean and scale that put the training inputs at zero mean and unit spread (1 where constant)."""
    sd = train.std(axis=0)
    return train.mean(axis=0), np.where(sd > 1e-9, sd, 1.0)


def standardise(train, test):
    mu, sd = standardisation(train)
    return (train - mu) / sd, (test - mu) / sd


def fit_predict_song(x, y, train, held, c):
    """A song-level logistic regression fitted on songs ``train``, probabilities for ``held``."""
    xt, xh = standardise(x[train], x[held])
    return proba(logistic(c).fit(xt, y[train]), xh)


def choose_c(x, y, train) -> float:
    """C by leave-one-out inside ``train`` (balanced accuracy, ties to the smaller C)."""
    best, best_score = C_GRID[0], -1.0
    idx = np.flatnonzero(train)
    for c in C_GRID:
        pred = np.empty(len(idx), dtype=int)
        for k, i in enumerate(idx):
            inner = train.copy()
            inner[i] = False
            pred[k] = int(np.argmax(fit_predict_song(x, y, inner, np.array([i]), c)[0]))
        score = balanced(pred, y[idx], range(len(LETTERS)))
        if score > best_score + 1e-12:
            best, best_score = c, score
    return best


def unit_model_probabilities(units, y, train, held):
    """The shipped method fitted on songs ``train``: pooled probabilities [len(held), 4] and, per
    held song, the per-unit predictions of its audible units."""
    x = np.concatenate([u[a] for k, (u, a) in enumerate(units) if train[k]])
    t = np.concatenate([np.full(int(a.sum()), y[k]) for k, (u, a) in enumerate(units) if train[k]])
    model = logistic(UNIT_C).fit(x, t)
    pooled, per_unit = [], []
    for i in np.atleast_1d(held):
        u, a = units[i]
        p = proba(model, u[a] if a.any() else u)
        pooled.append(p.mean(axis=0))
        per_unit.append(p.argmax(axis=1))
    return np.asarray(pooled), per_unit


def pooled_out_of_fold(units, y, songs) -> np.ndarray:
    """For each song in ``songs``, the embedding model's pooled probabilities from a fit on the other
    songs in ``songs`` (leave one out), [len(y), 4]; zeros elsewhere."""
    out = np.zeros((len(y), len(LETTERS)))
    for j in np.flatnonzero(songs):
        without = songs.copy()
        without[j] = False
        out[j] = unit_model_probabilities(units, y, without, np.array([j]))[0][0]
    return out


def cross_validate(features, songs=None, progress=print) -> dict:
    """Every model's held-out probabilities per song in ``songs`` (default all), and the embedding
    model's per-unit predictions."""
    y = np.array([LETTERS.index(s) for s in features["styles"]])
    n = len(y)
    songs = np.ones(n, dtype=bool) if songs is None else np.asarray(songs, dtype=bool)
    units = song_units(features)
    tempo, meter = tempo_features(features), meter_features(features)
    names = ("majority", "tempo", "meter + tempo", "embedding", "embedding + meter + tempo")
    out = {name: np.zeros((n, len(LETTERS))) for name in names}
    unit_pred = [np.zeros(0, dtype=int)] * n
    chosen = {"tempo": [], "meter + tempo": [], "embedding + meter + tempo": []}
    for i in np.flatnonzero(songs):
        train = songs.copy()
        train[i] = False
        counts = np.bincount(y[train], minlength=len(LETTERS))
        out["majority"][i, int(np.argmax(counts))] = 1.0
        for name, x in (("tempo", tempo), ("meter + tempo", np.hstack([meter, tempo]))):
            c = choose_c(x, y, train)
            chosen[name].append(c)
            out[name][i] = fit_predict_song(x, y, train, np.array([i]), c)[0]
        pooled, per_unit = unit_model_probabilities(units, y, train, np.array([i]))
        out["embedding"][i], unit_pred[i] = pooled[0], per_unit[0]
        # The combined model's embedding input for the training songs comes from fits that did not see
        # them (leave-one-out inside the fold), so it is as honest for them as for the held-out song.
        inner = pooled_out_of_fold(units, y, train)
        inner[i] = pooled[0]
        x = song_inputs(inner, features["tempo_bpm"], features["bar_length"])
        c = choose_c(x, y, train)
        chosen["embedding + meter + tempo"].append(c)
        out["embedding + meter + tempo"][i] = fit_predict_song(x, y, train, np.array([i]), c)[0]
        progress(f"  fold {int(songs[: i + 1].sum())}/{int(songs.sum())} ({features['names'][i]}) done")
    return {"y": y, "songs": songs, "probabilities": out, "unit_pred": unit_pred, "chosen_c": chosen}


def unsure_threshold(confidence: np.ndarray, right: np.ndarray) -> float:
    """The lowest of UNSURE_GRID at which the out-of-fold songs named with at least that confidence are
    right SURE_ACCURACY of the time or more: below it the panel says "unsure"."""
    for t in UNSURE_GRID:
        above = confidence >= t
        if above.any() and right[above].mean() >= SURE_ACCURACY:
            return t
    return UNSURE_GRID[-1]


def bootstrap_balanced(pred_a, pred_b, y, classes, seed=0):
    """90 % intervals of balanced accuracy of a, and of a minus b, resampling songs within each style."""
    rng = np.random.default_rng(seed)
    groups = [np.flatnonzero(y == c) for c in classes if (y == c).any()]
    a, d = [], []
    for _ in range(BOOTSTRAP):
        idx = np.concatenate([rng.choice(g, len(g)) for g in groups])
        sa = balanced(pred_a[idx], y[idx], classes)
        a.append(sa)
        d.append(sa - balanced(pred_b[idx], y[idx], classes))
    return np.percentile(a, [5, 95]), np.percentile(d, [5, 95])


def _ci(values) -> str:
    return f"[{100 * values[0]:.0f}, {100 * values[1]:.0f}]"


def accuracy_table(cv, classes, title) -> list[str]:
    """Per model: balanced accuracy over ``classes`` with its interval, the paired difference from
    the tempo model, and each style's recall, over the songs of ``cv``."""
    y, songs, probs = cv["y"], cv["songs"], cv["probabilities"]
    idx = np.flatnonzero(songs)
    tempo_pred = probs["tempo"].argmax(axis=1)[idx]
    lines = [
        title,
        "",
        "| model | balanced | minus tempo | " + " | ".join(STYLE_NAMES[LETTERS[k]] for k in classes) + " |",
        "| --- | --- | --- | " + " | ".join("---:" for _ in classes) + " |",
    ]
    for name, p in probs.items():
        pred = p.argmax(axis=1)[idx]
        ci, diff = bootstrap_balanced(pred, tempo_pred, y[idx], classes)
        gain = balanced(pred, y[idx], classes) - balanced(tempo_pred, y[idx], classes)
        versus = "" if name == "tempo" else f"{100 * gain:+.0f} [{100 * diff[0]:+.0f}, {100 * diff[1]:+.0f}]"
        recalls = " | ".join(f"{100 * np.mean(pred[y[idx] == k] == k):.0f} %" for k in classes)
        lines.append(f"| {name} | {100 * balanced(pred, y[idx], classes):.0f} % {_ci(ci)} | {versus} | {recalls} |")
    return lines


def reliability_table(confidence, right) -> list[str]:
    lines = ["| confidence | songs | mean confidence | right |", "| --- | ---: | ---: | ---: |"]
    for lo, hi in BANDS:
        inside = (confidence >= lo) & (confidence < hi)
        if inside.any():
            lines.append(
                f"| {lo:.1f} to {min(hi, 1.0):.1f} | {int(inside.sum())} | {100 * confidence[inside].mean():.0f} % | "
                f"{100 * right[inside].mean():.0f} % |"
            )
    lines.append(f"| all | {len(confidence)} | {100 * confidence.mean():.0f} % | {100 * right.mean():.0f} % |")
    return lines


def confusion_table(y, pred) -> list[str]:
    lines = ["| true \\ named | " + " | ".join(STYLE_NAMES[c] for c in LETTERS) + " |"]
    lines.append("| --- | " + " | ".join("---:" for _ in LETTERS) + " |")
    for k, c in enumerate(LETTERS):
        if (y == k).any():
            cells = " | ".join(str(int(np.sum((y == k) & (pred == j)))) for j in range(len(LETTERS)))
            lines.append(f"| {STYLE_NAMES[c]} | {cells} |")
    return lines


def choose_unsure(features, cv, test_names=()) -> float:
    """The "unsure" threshold, from the held-out predictions of the songs outside the test split (the
    test split stays for reporting)."""
    best = cv["probabilities"]["embedding + meter + tempo"]
    chosen = np.array([str(n) not in set(test_names) for n in features["names"]])
    return unsure_threshold(best.max(axis=1)[chosen], (best.argmax(axis=1) == cv["y"])[chosen])


def report(features, cv, cv3, test_names=()) -> str:
    """The card's cross-validation section: ``cv`` over every song, ``cv3`` over the songs without tango."""
    y, probs = cv["y"], cv["probabilities"]
    names = features["names"]
    four = list(range(len(LETTERS)))
    three = [k for k in four if (y[cv3["songs"]] == k).any()]
    best = "embedding + meter + tempo"
    confidence = probs[best].max(axis=1)
    right = probs[best].argmax(axis=1) == y
    threshold = choose_unsure(features, cv, test_names)
    sure = confidence >= threshold
    lines = [
        "## Leave-one-dance-out cross-validation",
        "",
        f"{len(y)} Dance with Melody songs ("
        + ", ".join(f"{int((y == k).sum())} {STYLE_NAMES[c]}" for k, c in enumerate(LETTERS))
        + "), each held out in turn (`python -m tools.train.cross_validate_style`, whose docstring describes the"
        " models). Every choice is made inside the folds. Balanced accuracy per song (the mean of the styles'"
        " recalls), with a 90 % bootstrap interval over songs (resampled within each style); the difference"
        " from the tempo model is paired, with its interval.",
        "",
        "Two limits. Tango has one song: held out, it has no tango to learn from, so no model can name it, and"
        " balanced accuracy over four styles is at most 75 %. And the shipped music encoder was trained on the"
        " 31 songs outside the test split, so the embedding models read those songs' embeddings as the encoder"
        " learnt them (optimistic for them); the tempo and meter come from the beat tracker alone.",
        "",
        *accuracy_table(cv, four, f"All {len(y)} songs, four styles:"),
        "",
        *accuracy_table(
            cv3, three, f"The {int(cv3['songs'].sum())} songs without the tango, three styles (trained without it too):"
        ),
    ]
    unit_truth = np.concatenate([np.full(len(p), y[k]) for k, p in enumerate(cv["unit_pred"])])
    unit_pred = np.concatenate(cv["unit_pred"])
    lines += [
        "",
        f"Per unit (the embedding model, {len(unit_pred)} audible units of the {len(y)} songs): balanced "
        f"{100 * balanced(unit_pred, unit_truth, four):.0f} % over four styles.",
        "",
        "C chosen inside the folds (folds per C, all songs): "
        + "; ".join(
            f"{name}: " + ", ".join(f"{c:g} x{cs.count(c)}" for c in C_GRID if c in cs)
            for name, cs in cv["chosen_c"].items()
        )
        + ".",
        "",
        f"Confusion, {best}, all songs (rows: true style; columns: named):",
        "",
        *confusion_table(y, probs[best].argmax(axis=1)),
        "",
        f"Reliability, {best}, all songs (held-out confidence against how often it is right):",
        "",
        *reliability_table(confidence, right),
        "",
        f"**Unsure** below {100 * threshold:.0f} % confidence: the lowest of {', '.join(f'{t:g}' for t in UNSURE_GRID)}"
        f" at which the held-out songs outside the test split named with at least that confidence are right"
        f" {100 * SURE_ACCURACY:.0f} % of the time or more. Held out, of all {len(y)} songs,"
        f" {int(sure.sum())} were named at or above it ("
        f"{100 * right[sure].mean():.0f} % right) and {int((~sure).sum())} below it ("
        + (f"{100 * right[~sure].mean():.0f} % right" if (~sure).any() else "none")
        + ").",
    ]
    test = np.array([n in set(test_names) for n in names])
    if test.any():
        lines += [
            "",
            f"The {int(test.sum())} test-split songs, which the encoder never saw: held out here, {best} named "
            f"{int(right[test].sum())} of {int(test.sum())} right.",
        ]
    lines += ["", "Per song (held out):", "", "| song | tempo (bpm) | bars | " + " | ".join(probs) + " |"]
    lines.append("| --- | ---: | ---: | " + " | ".join("---" for _ in probs) + " |")
    for i, name in enumerate(names):
        cells = " | ".join(
            STYLE_NAMES[LETTERS[int(p[i].argmax())]] + ("" if p[i].argmax() == y[i] else " (x)") for p in probs.values()
        )
        lines.append(f"| {name} | {features['tempo_bpm'][i]:.1f} | {int(features['bar_length'][i])} | {cells} |")
    return "\n".join(lines) + "\n"


def run(features, test_names=(), progress=print) -> tuple[str, float]:
    """Both cross-validations and the report; the "unsure" threshold the folds chose."""
    styles = np.asarray(features["styles"])
    progress("all songs:")
    cv = cross_validate(features, progress=progress)
    progress("without the tango:")
    cv3 = cross_validate(features, styles != "T", progress=progress)
    return report(features, cv, cv3, test_names), choose_unsure(features, cv, test_names)


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--features", type=Path, default=DEFAULT_FEATURES)
    parser.add_argument("--out", type=Path, default=REPO / "build" / "style_cv.md")
    args = parser.parse_args(argv)
    features = load_features(args.features)
    text, _ = run(features, sorted(test_split_songs()))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out, text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
