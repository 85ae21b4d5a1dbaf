# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`'s report: reports/eval.md, the table with intervals, the claims judged on them, the
songs without dances, and what each metric is."""

from pathlib import Path

import numpy as np

from tools.eval.harness import COLUMNS, FULL_SEEDS, REAL, Harness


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
        "median interval, the score of a dance that ignores the beat. The claims use BAS madmom.",
        "- Style acc: the independent style judge (tools/eval/style_judge.py): logistic regression on the kinetic "
        "and geometric features of 4-s windows of the real training dances, which shares no weights or "
        "features with the encoders. Each window of a dance is judged against the song's style. *Style "
        "(encoder)*: the earlier measure, each 2-s unit by the nearest style centroid in the shipped dance "
        "encoder's space, which PC-Dance optimises: not independent.",
        "- Real rows: *BAS-tuned offsets* read each test dance with the per-dance offset that maximised BAS "
        "against its song (tools/checks/check_dance_alignment.py); *start position and clock only* uses the "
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
    ]
    return lines


def write_report(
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
        f"Command: `python -m tools.eval.evaluate{' --tiny' if tiny else ''}` (`make eval`), {elapsed:.0f} s here.",
        "",
        f"Songs: {len(h.songs)} held-out dances of tools/data/split.json ({', '.join(s.name for s in h.songs)}), "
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
    (out / "eval.md").write_text("\n".join(lines) + "\n")
