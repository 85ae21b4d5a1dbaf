# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`'s report: reports/eval.md, the table with intervals, the claims judged on them, the
songs without dances, and what each metric is."""

from pathlib import Path

import numpy as np

from pcdance_addon.files import write_text_atomic
from tools.eval.harness import COLUMNS, FULL_SEEDS, REAL, Dance, Harness, difference_interval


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


# A claim that a row is no worse than another holds when the worse end of the paired difference's
# interval is within this share of the other row's figure: stated here, not tuned. A tie alone no
# longer passes such a claim: the interval must also rule out a loss larger than the margin.
NO_WORSE_MARGIN = 0.10
BETTER, NO_WORSE = "better", "no worse"
CLAIMS = [
    # (claim, row a, row b, metric, a should be lower?[, kind: BETTER (default) or NO_WORSE])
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
    ("By the beat rule (the medoid of three independent trackers): BAS above its half-beat-shifted score",
     "PC-Dance (full)", "PC-Dance (full)", ("BAS rule", "rule shifted"), False),
    ("... above the plain units", "PC-Dance (full)", "beat sync off (the paper's plain 2-s units)", "BAS rule", False),
    ("... above the real dances (offsets tuned on BAS)", "PC-Dance (full)", REAL, "BAS rule", False),
    ("... above a random walk", "PC-Dance (full)", "Random walk on the motion graph", "BAS rule", False),
    ("Beat sync costs nothing in realism: FID_k no worse than the plain units'", "PC-Dance (full)",
     "beat sync off (the paper's plain 2-s units)", "FID_k", True, NO_WORSE),
    ("... nor FID_g", "PC-Dance (full)", "beat sync off (the paper's plain 2-s units)", "FID_g", True, NO_WORSE),
    ("... nor KID_k", "PC-Dance (full)", "beat sync off (the paper's plain 2-s units)", "KID_k", True, NO_WORSE),
    ("... nor style accuracy", "PC-Dance (full)", "beat sync off (the paper's plain 2-s units)",
     "Style acc", False, NO_WORSE),
    ("PC-Dance is closer to real dances than a random walk on the graph (FID_k)", "PC-Dance (full)",
     "Random walk on the motion graph", "FID_k", True),
    ("... and on geometric features (FID_g)", "PC-Dance (full)", "Random walk on the motion graph", "FID_g", True),
    ("... and by the unbiased kernel distance (KID_k)", "PC-Dance (full)", "Random walk on the motion graph",
     "KID_k", True),
    ("... (KID_g)", "PC-Dance (full)", "Random walk on the motion graph", "KID_g", True),
    # Against the held-out songs' own real dances, which no row's material comes from: the training
    # dances are the database, which a random walk replays evenly (harness.Reference).
    ("PC-Dance is closer than a random walk to the held-out songs' own real dances (FID_k held-out)",
     "PC-Dance (full)", "Random walk on the motion graph", "FID_k held-out", True),
    ("... (FID_g held-out)", "PC-Dance (full)", "Random walk on the motion graph", "FID_g held-out", True),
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


def claim_verdict(difference: float, interval: tuple, lower: bool, kind: str = BETTER, other: float = 0.0) -> str:
    """A claim on the paired difference a - b and its interval (same songs, same seed draws).

    BETTER: "holds" when the whole interval is on the claimed side of 0, "no" when it is on the other,
    "not shown" when it holds 0. NO_WORSE: "holds" when the interval's worse end is within
    NO_WORSE_MARGIN of the other row's figure ``other``, else "not shown" (or "no" when the whole
    interval is past the margin)."""
    low, high = interval
    if not (np.isfinite(low) and np.isfinite(high)):
        return "not measurable here"
    if lower:  # a better means a - b below 0: flip, so that above 0 is better
        low, high = -high, -low
    if kind == NO_WORSE:
        margin = NO_WORSE_MARGIN * abs(other)
        if low >= -margin:
            return f"holds (no worse than {NO_WORSE_MARGIN:.0%} of it)"
        return "no" if high < -margin else f"not shown (could be worse by over {NO_WORSE_MARGIN:.0%})"
    if low > 0:
        return "holds"
    if high < 0:
        return "no"
    return "not shown (the difference's interval holds 0)"


def claim_results(results: dict, estimates: dict, draws: dict) -> list[dict]:
    """Each claim of CLAIMS judged here: its rows, both rows' per-seed figures, the paired difference
    and its interval, and the verdict ("not measurable here" where a row did not run)."""
    judged = []
    for claim, a, b, metric, lower, *kind in CLAIMS:
        # A pair of metrics compares two columns of one row (a score against its chance).
        metric_a, metric_b = metric if isinstance(metric, tuple) else (metric, metric)
        entry = {"claim": claim, "a": a, "b": b, "metric": [metric_a, metric_b]}
        if a not in estimates or b not in estimates:
            judged.append(entry | {"verdict": "not measurable here"})
            continue
        ea, eb = estimates[a][metric_a], estimates[b][metric_b]
        difference, span = difference_interval(ea, eb, draws[a], draws[b], metric_a, metric_b)
        judged.append(
            entry
            | {
                "a_values": [r[metric_a] for r in results[a]],
                "b_values": [r[metric_b] for r in results[b]],
                "difference": difference,
                "interval": list(span),
                "verdict": claim_verdict(difference, span, lower, kind[0] if kind else BETTER, eb),
            }
        )
    return judged


def _claims(claims: list[dict]) -> list[str]:
    """Each claim (``claim_results``) with both rows' figures, the paired difference and its interval,
    and the verdict."""
    lines = [
        "| claim | PC-Dance or full | other row | difference [90 % interval] | holds here |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    for c in claims:
        if "difference" not in c:
            lines.append(f"| {c['claim']} | - | - | - | {c['verdict']} |")
            continue
        cells = [_cell(c["a_values"]), _cell(c["b_values"]), _cell([c["difference"]], c["interval"])]
        lines.append(f"| {c['claim']} | " + " | ".join(cells) + f" | {c['verdict']} |")
    return lines


def style_lines(baselines: dict, ceiling: tuple, judged_share: float) -> list[str]:
    """The Style acc column's baselines, its ceiling and how much of the generated dances it judges."""
    style, majority = baselines["majority"]
    hits, windows = ceiling
    return [
        "",
        "Style acc beside what needs no dance: always the database's most common style "
        f"({style}) scores {majority:.3f}; the style whose training songs' tempo is nearest the song's "
        f"(librosa's tracker, tempo only) scores {baselines['tempo']:.3f}. Style acc is cross-fitted: the "
        "database's dances are split in two folds, each fold's judge is fit on the other fold only, and a "
        "generated window is judged only by the judge that never saw any dance its units come from (a window "
        f"mixing folds is left out: {judged_share:.0%} of PC-Dance (full)'s windows were judged). The real "
        f"test dances, the column's ceiling, score {hits:.3f} over {windows} window judgments (each window by "
        "both judges). *Style (in-sample judge)* is the earlier judge, fit on the whole database, which the "
        "generated rows replay.",
    ]


def unseen_lines(unseen: list[dict]) -> list[str]:
    """The section on the songs without dances (``harness.songs_without_dances``)."""
    lines = [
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
    return lines


def metric_lines(h: Harness) -> list[str]:
    """What each metric is and how to read the table."""
    lines = [
        "",
        "## Metrics",
        "",
        "- FID_k, FID_g: Fréchet distance to the real training dances on kinetic and geometric features "
        "(tools/eval/eval_metrics.py, after AIST++), in 4-s windows, normalised by the real set's mean and std. Div_k, "
        "Div_g: mean pairwise distance of a row's windows. Pose recurrence: the share of a dance's poses (10 a "
        "second, facing forward) within 3 cm of a pose at least 8 s earlier; Energy: its mean joint speed "
        "relative to the joints' centre (tools/eval/variety_metrics.py). This is the AIST++/Bailando protocol, not "
        "the paper's own FID on motion-autoencoder features (no autoencoder is trained here).",
        "- BAS: Bailando's beat alignment score of the excerpt's beats against motion beats (minima of the "
        "mean joint speed), sigma 0.05 s. *BAS*: the beats of the add-on's default tracker (BeatNet), which "
        "PC-Dance dances to. *BAS madmom*, *BAS librosa*: madmom's beats and librosa's own tracker on librosa's "
        "own decoding, neither what the dance was timed to; *shifted*: the same beats moved by half their "
        "median interval, the score of a dance that ignores the beat. *BAS rule*: the beat rule's medoid of "
        "three trackers independent of the add-on's (tools/eval/reference_beats.py), a song where the medoid "
        "agrees with neither other tracker (F < 0.6) left out. *Beat F*: precision and recall of the motion "
        "beats against the rule's beats within 70 ms, their harmonic mean.",
        "- Style acc: the independent style judge (tools/eval/style_judge.py): logistic regression on the kinetic "
        "and geometric features of 4-s windows of real dances, which shares no weights or features with the "
        "encoders, cross-fitted over two folds of the database's dances so that no window is judged by a judge "
        "that saw its material. Each window of a dance is judged against the song's style. *Style (in-sample "
        "judge)*: the same judge fit on the whole database. *Style (encoder)*: each 2-s unit by the nearest "
        "style centroid in the shipped dance encoder's space, which PC-Dance optimises: not independent.",
        "- Real rows: *BAS-tuned offsets* read each test dance with the per-dance offset that maximised BAS "
        "against its song (tools/checks/check_dance_alignment.py); *start position and clock only* uses the "
        "pairing's start position and the set's clock correction, nothing chosen on BAS.",
        "- Skating: mean horizontal speed of contact feet (cm/s). PFC: EDGE's physical foot contact score "
        "(lower is better). Jerk (m/s³) within 2 frames of a cut and elsewhere.",
        "",
        "## Reading the table",
        "",
        "- The intervals come from drawing the songs with replacement, and a seed per drawn song. A draw "
        "repeats dances, which narrows a row's spread of windows, so a bootstrap FID sits above the FID of all "
        "songs; the intervals are moved by that bias, and KID, which has none, stands beside FID. Read an "
        "interval as how much a figure depends on which songs (and seeds) are in the set. Claims are judged on "
        "the paired difference's interval, not on two rows' intervals side by side.",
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
    ]
    return lines


def _real_dance(song) -> Dance:
    """A test song's real dance as the harness holds a dance (no database material)."""
    return Dance(song.name, song.real.positions(), np.zeros(0, int))


def judged_share(h: Harness, results: dict) -> float:
    """The share of PC-Dance (full)'s 4-s windows the cross-fitted judges judged (NaN when not run)."""
    judged = [r.get("Judged windows") for r in results.get("PC-Dance (full)", [])]
    judged = [j for j in judged if j is not None]
    return float(np.mean(judged)) if judged else float("nan")


def real_ceiling(h: Harness) -> tuple[float, int]:
    """The cross-fitted judges' accuracy on the real test dances (Style acc's ceiling) and the number
    of window judgments it is over (each window by both judges)."""
    real_judged = [s.style for s in h.songs], [h.cross_fitted_styles(_real_dance(s), h.db) for s in h.songs]
    hits = [w == style for style, windows in zip(*real_judged, strict=True) for w in windows]
    return float(np.mean(hits)), len(hits)


def eval_record(
    h: Harness,
    results: dict,
    intervals: dict,
    estimates: dict,
    draws: dict,
    baselines: dict,
    claims: list[dict],
    ceiling: tuple[float, int],
) -> dict:
    """What `make figures` keeps of a run (``tools/figures``): every row's estimate and interval per
    column, the style baselines and ``ceiling`` (``real_ceiling``), the share judged and every claim's
    verdict (``claims``, from ``claim_results``), as the report printed them."""
    return {
        "songs": [s.name for s in h.songs],
        "seeds": len(h.seeds),
        "draws": len(next(iter(draws.values()))),
        "rows": {name: {c: [estimates[name][c], *intervals[name][c]] for c in COLUMNS} for name in results},
        "baselines": {"majority": list(baselines["majority"]), "tempo": baselines["tempo"]},
        "ceiling": {"accuracy": ceiling[0], "judgments": ceiling[1]},
        "judged_share": judged_share(h, results),
        "claims": claims,
    }


def _ambiguous(h: Harness) -> str:
    """Which test songs the beat rule leaves out, in words."""
    left = [s.name for s in h.songs if s.beats_rule is None]
    return ", ".join(left) if left else "none of these songs"


def write_report(
    h: Harness,
    results: dict,
    intervals: dict,
    figures: list[str],
    out: Path,
    elapsed: float,
    tiny: bool,
    unseen: list[dict],
    claims: list[dict],
    baselines: dict,
    ceiling: tuple[float, int],
) -> None:
    """eval.md into ``out``: every row with its intervals, the style baselines and ``ceiling``
    (``real_ceiling``), the ``claims`` (``claim_results``), the songs without dances and the figures."""
    lines = [
        "# Evaluation on Dance with Melody (held-out dances)",
        "",
        f"Command: `python -m tools.eval.evaluate{' --tiny' if tiny else ''}` (`make eval`), {elapsed:.0f} s here.",
        "",
        f"Songs: {len(h.songs)} held-out dances of tools/data/split.json ({', '.join(s.name for s in h.songs)}), "
        f"{sum(s.n_units for s in h.songs) * 2} s of music in all. Database: the {len(h.db.sources)} training "
        f"dances, {h.db.n_units} units, graph of {h.graph.n_edges} edges. Seeds: {len(h.seeds)} for the rows "
        "with randomness. A cell is the mean over seeds (± their standard deviation where it exceeds 1 % of the "
        "mean) and [its 90 % bootstrap interval]: one bootstrap for every row, drawing the songs with replacement "
        "and then, per drawn song, one of the row's seeds for each seed slot, with the same draws for every row, "
        "so a difference between two rows is paired; each interval is moved by the bootstrap's own bias (a "
        "draw repeats songs, which raises FID), so it is centred where the estimate is. KID is FID's unbiased "
        'companion (Binkowski et al. 2018). *BAS rule* is BAS by the beat rule of the issue "A dance, not a '
        "loop\" (the medoid of librosa's, essentia's and madmom's beats; songs where they disagree are left "
        f"out: {_ambiguous(h)}); *Beat F* the F-measure of the motion beats against the same beats (70 ms).",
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
    lines += style_lines(baselines, ceiling, judged_share(h, results))
    lines += ["", "## The paper's claims, and PC-Dance's own, on this data", ""]
    lines += [
        "Each claim is judged on the paired difference of the two rows (same song and seed draws). *Better* "
        "holds when the difference's whole interval is on the claimed side of 0; *no worse* when its worse end "
        f"stays within {NO_WORSE_MARGIN:.0%} of the other row's figure (a tie alone is not enough).",
        "",
    ]
    lines += _claims(claims)
    if unseen:
        lines += unseen_lines(unseen)
    lines += metric_lines(h)
    lines += [
        "",
        "## Figures",
        "",
    ]
    lines += [f"![{f}]({f})" for f in figures]
    if h.notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in h.notes]
    write_text_atomic(out / "eval.md", "\n".join(lines) + "\n")
