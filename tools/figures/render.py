# SPDX-License-Identifier: GPL-3.0-or-later
"""Each marked figure's Markdown, from the measurements its tool recorded. Rendering only formats:
every pass, verdict and interval was decided by the tool that measured it."""

import numpy as np


def provenance(record: dict) -> str:
    """The line that opens every figure: its command and date, and that `make figures` wrote it."""
    return (
        f"*Measured by `{record['command']}` on {record['date']}; written by `make figures` from "
        f"`tools/figures/measured/{record['figure']}.json` (edit the tool, not this text).*"
    )


def _number(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def _fixed(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _mean_range(values, fmt: str = "{:.3g}") -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    return f"{fmt.format(np.mean(values))} ({_span(values, fmt)})"


def _span(values, fmt: str = "{:.2f}") -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    low, high = fmt.format(min(values)), fmt.format(max(values))
    return low if low == high else f"{low} to {high}"


VARIETY_SETS = {"get-music.sh": "get-music.sh songs", "validation": "Dance with Melody validation songs"}


def variety(record: dict) -> str:
    """`check_variety`'s dances per song set: how many meet each limit of "A dance, not a loop", the
    figures' ranges, and on which songs the beat rule failed."""
    data = record["data"]
    rows, limits = data["rows"], data["limits"]
    heads = {
        "pose_recurrence": "pose rec.",
        "energy_ratio": "energy",
        "largest_source": "largest source",
        "distinct": "distinct",
    }
    lines = [
        provenance(record),
        "",
        "| songs | dances | "
        + " | ".join(f"{heads[k]} {op} {limit:g}" for k, (op, limit) in limits.items())
        + " | beat rule (judged) | skating cm/s | jerk at cuts | jerk elsewhere |",
        "| --- | ---: |" + " ---: |" * (len(limits) + 4),
    ]
    sets = [s for s in VARIETY_SETS if any(r["set"] == s for r in rows)]
    for name in sets:
        group = [r for r in rows if r["set"] == name]
        judged = [r for r in group if r["judged"]]
        counts = [str(sum(r["passes"][k] for r in group)) for k in limits]
        cells = [
            f"{len({r['song'] for r in group})} {VARIETY_SETS[name]}",
            str(len(group)),
            *counts,
            f"{sum(r['passes']['beat'] for r in judged)} of {len(judged)}",
            _mean_range([r["skating_cm_s"] for r in group]),
            _mean_range([r["jerk_at_cuts"] for r in group]),
            _mean_range([r["jerk_elsewhere"] for r in group]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "| songs | pose rec. | energy (of the database's) | largest source | distinct | 3-unit phrases recurring "
        "| structure agreement |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name in sets:
        group = [r for r in rows if r["set"] == name]
        cells = [
            _span([r["pose_recurrence"] for r in group]),
            _span([r["energy_ratio"] for r in group]),
            _span([r["largest_source"] for r in group], "{:.0%}"),
            _span([r["distinct"] for r in group], "{:.0%}"),
            f"{np.mean([r['phrase_recurrence'] for r in group]):.1%} mean",
            _mean_range([r["structure"] for r in group], "{:.2f}"),
        ]
        lines.append(f"| {len({r['song'] for r in group})} {VARIETY_SETS[name]} | " + " | ".join(cells) + " |")
    failed = {}
    for r in rows:
        if r["judged"] and not r["passes"]["beat"]:
            failed.setdefault(r["song"], []).append(r)
    seeds = data["seeds"]
    if failed:
        parts = [
            f"{song} in {len(f)} of {seeds} seeds (BAS {_span([r['bas_medoid'] for r in f], '{:.3f}')} against "
            f"{_span([r['bas_medoid_shifted'] for r in f], '{:.3f}')} shifted, by {f[0]['medoid']}'s beats)"
            for song, f in failed.items()
        ]
        lines += ["", "The beat rule fails on " + "; on ".join(parts) + "."]
    else:
        lines += ["", "The beat rule passes on every judged song and seed."]
    unjudged = sorted({r["song"] for r in rows if not r["judged"]})
    if unjudged:
        lines.append(f"Not judged (the trackers disagree): {', '.join(unjudged)}.")
    return "\n".join(lines)


EVAL_TABLES = [  # realism and variety; then the beat, the style and the motion itself
    ["FID_k", "FID_g", "FID_k held-out", "FID_g held-out", "KID_k", "KID_g", "Div_k", "Div_g", "Pose recurrence",
     "Energy (m/s)"],
    ["BAS rule", "rule shifted", "Beat F", "Style acc", "Style (in-sample judge)", "Skating (cm/s)", "PFC",
     "Jerk at cuts"],
]  # fmt: skip


def _cell(figure) -> str:
    """An estimate with its interval, where it has one."""
    if figure is None or figure[0] is None:
        return "-"
    estimate, low, high = figure
    text = f"{estimate:.3g}"
    return text if low is None or high is None else text + f" [{low:.3g}, {high:.3g}]"


def evaluation(record: dict) -> str:
    """`make eval`'s rows with their intervals over songs and seeds, Style acc's baselines and
    ceiling, and every claim measurable in the run with its paired difference and verdict."""
    data = record["data"]
    lines = [
        provenance(record),
        "",
        f"Test split, {len(data['songs'])} songs, seeds 0 to {data['seeds'] - 1}, {data['draws']} bootstrap draws; "
        "a cell is the estimate and [its 90 % interval].",
    ]
    for columns in EVAL_TABLES:
        lines += ["", "| row | " + " | ".join(columns) + " |", "| --- |" + " ---: |" * len(columns)]
        for name, figures in data["rows"].items():
            lines.append(f"| {name} | " + " | ".join(_cell(figures.get(c)) for c in columns) + " |")
    style, majority = data["baselines"]["majority"]
    ceiling = data["ceiling"]
    lines += [
        "",
        f"Style acc's baselines on the same windows: always {style} (the database's most common style) "
        f"{majority:.3f}, tempo only {data['baselines']['tempo']:.3f}. The cross-fitted judges judged "
        f"{_number(data['judged_share'] and 100 * data['judged_share'], 2)} % of PC-Dance (full)'s windows (the "
        f"rest mix material of both folds); the real test dances score {ceiling['accuracy']:.3f} over "
        f"{ceiling['judgments']} window judgments.",
        "",
        "| claim | difference [90 % interval] | holds here |",
        "| --- | ---: | --- |",
    ]
    for claim in data["claims"]:
        if "difference" in claim:
            low, high = claim["interval"]
            span = "" if low is None or high is None else f" [{low:.3g}, {high:.3g}]"
            lines.append(f"| {claim['claim']} | {_number(claim['difference'])}{span} | {claim['verdict']} |")
    return "\n".join(lines)


def search_bench(record: dict) -> str:
    """`make bench`'s search grid: each graph's time and peak memory beside the paper's Table 4, the
    two targets of "A dance, not a loop", the default database's search, and the Python loop's ratio."""
    data = record["data"]
    lines = [
        provenance(record),
        "",
        f"All eq. 17 path terms on, {data['states_per_node']} path states per node; random graphs of out-degree "
        "50, each in a fresh process (first run, and the best of 5 up to 1M edges).",
        "",
        "| edges | song | nodes | first (s) | best of 5 (s) | peak MB | paper (s) | paper / ours |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    rows = {(r["edges"], r["seconds"]): r for r in data["grid"]}
    for r in data["grid"]:
        best = f"{r['best']:.3f}" if r["edges"] <= 1_000_000 else "-"
        paper = "-" if r["paper"] is None else f"{r['paper']:.2f}"
        ratio = "-" if r["paper"] is None else f"{r['paper'] / r['best']:.0f}x"
        lines.append(
            f"| {r['edges']:,} | {r['seconds']} s | {r['nodes']:,} | {r['time']:.3f} | {best} | "
            f"{r['peak_mb']:.0f} | {paper} | {ratio} |"
        )
    small, large = rows[(100_000, 60)], rows[(10_000_000, 300)]
    small_met = "met" if small["best"] < 0.030 else "**not met**"
    large_met = "met" if large["time"] < 30 and large["peak_mb"] < 2048 else "**not met**"
    db, loop = data["default_database"], data["python_loop"]
    lines += [
        "",
        f"Targets: 100k edges / 60 s under 0.030 s: {small_met} ({small['best']:.3f} s). 10M edges / 300 s under "
        f"30 s in 2 GB: {large_met} ({large['time']:.1f} s, {large['peak_mb']:.0f} MB). The default database's "
        f"graph ({db['units']} units, {db['edges']:,} edges) is built in {db['graph_s']:.2f} s and a 300-s song "
        f"searched on it in {db['search_300s_song_s']:.3f} s. At 100k edges / 60 s with first-order terms only, "
        f"the compiled search takes {loop['compiled_s']:.3f} s and a per-edge Python loop "
        f"{loop['python_s']:.1f} s ({loop['python_s'] / loop['compiled_s']:.0f}x).",
    ]
    return "\n".join(lines)


def style_cross_validation(record: dict) -> str:
    """The song-style classifier's leave-one-dance-out cross-validation, as the tool reports it."""
    return provenance(record) + "\n\n" + record["data"]["report"].strip("\n")


def feet(record: dict) -> str:
    """`check_feet`'s songs, lock on against off, and how many meet each limit of "Animator-ready keys"."""
    rows = record["data"]["rows"]

    def bas(value):
        return "-" if value is None else f"{value:.3f}"

    lines = [
        provenance(record),
        "",
        "| song | contact speed cm/s, on / off | contact frames sliding > 15 cm/s, on / off | least knee bend from "
        "rest, deg, on / off | BAS on / off | beat rule on / off | jerk at contact edges on / off / at cuts |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]

    def rule(value):
        return "-" if value is None else "pass" if value else "fail"

    for r in rows:
        lines.append(
            f"| {r['song']} | {r['contact_speed_on']:.2f} / {r['contact_speed_off']:.2f} | {r['sliding_on']:.1%} / "
            f"{r['sliding_off']:.1%} | {r['knee_min_on']:.1f} / {r['knee_min_off']:.1f} | {bas(r['bas_on'])} / "
            f"{bas(r['bas_off'])} | {rule(r['rule_on'])} / {rule(r['rule_off'])} | {r['jerk_contacts_on']:.0f} / "
            f"{r['jerk_contacts_off']:.0f} / {r['jerk_cuts']:.0f} |"
        )
    counts = []
    for name in rows[0]["verdicts"]:
        met = [r["verdicts"][name] for r in rows if r["verdicts"][name] is not None]
        counts.append(f"{name}: {sum(met)} of {len(met)}")
    lines += ["", f"Songs that meet each limit, seed {rows[0]['seed']}: " + "; ".join(counts) + "."]
    return "\n".join(lines)


def beat_grid(record: dict) -> str:
    """`check_beat_grid`'s songs per beat grid: how many dances pass the beat rule, BAS against its
    shifted score, and the feet and cuts beside them."""
    rows = record["data"]["rows"]
    lines = [
        provenance(record),
        "",
        "| song | Beat Grid | beat rule | BAS (by the medoid's beats) | half-beat shifted | skating cm/s "
        "| jerk at cuts |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for song, grids in record["data"]["cases"].items():
        for grid in grids:
            group = [r for r in rows if r["song"] == song and r["grid"] == grid]
            cells = [
                song,
                grid,
                f"{sum(r['pass'] for r in group)} of {len(group)}",
                _span([r["bas_medoid"] for r in group], "{:.3f}"),
                _span([r["bas_medoid_shifted"] for r in group], "{:.3f}"),
                _mean_range([r["skating_cm_s"] for r in group], "{:.2f}"),
                _mean_range([r["jerk_at_cuts"] for r in group], "{:.0f}"),
            ]
            lines.append("| " + " | ".join(cells) + " |")
    medoids = sorted({(r["song"], r["medoid"]) for r in rows})
    lines += [
        "",
        "Judged by "
        + ", ".join(f"{m}'s beats on {s}" for s, m in medoids)
        + f"; seeds 0 to {record['data']['seeds'] - 1}.",
    ]
    return "\n".join(lines)


BEAT_GROUPS = {
    "DwM test": "Dance with Melody, test split",
    "DwM train": "Dance with Melody, training split",
    "DwM validation": "Dance with Melody, validation split",
    "GPL": "GPL songs (`get-music.sh`)",
}


SHORT_GROUPS = {
    "DwM test": "test split",
    "DwM train": "training split",
    "DwM validation": "validation split",
    "GPL": "GPL",
}


def beat_tracker(record: dict) -> str:
    """`make check-beats`: BeatNet's beats against madmom's per song group, the songs short of the
    good F-measure and why (an octave apart or not), and the click tracks."""
    data = record["data"]
    good = data["good_f"]
    lines = [
        provenance(record),
        "",
        f"| songs | n | mean F | F >= {good:g} | an octave apart |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for g in data["groups"]:
        name = BEAT_GROUPS.get(g["group"], g["group"])
        lines.append(f"| {name} | {g['songs']} | {g['mean_f']:.3f} | {g['good']} | {g['octave_apart']} |")
    total = sum(g["songs"] for g in data["groups"])
    lines += ["", f"- In all, {sum(g['good'] for g in data['groups'])} of {total} songs reach {good:g}."]
    for g in data["groups"]:
        for s in g["short"]:
            kind = (
                f"an octave apart (F {s['f_at_its_tempo']:.3f} against madmom's beats at BeatNet's tempo)"
                if s["octave_apart"]
                else "the same tempo octave"
            )
            lines.append(
                f"- Short of {good:g}: {s['song']} ({SHORT_GROUPS.get(g['group'], g['group'])}), F {s['f']:.3f}, "
                f"BeatNet {s['bpm_beatnet']:.0f} bpm against madmom's {s['bpm_madmom']:.0f}: {kind}."
            )
    low, high = data["clicks_f"]
    names = ", ".join(c["click track"] for c in data["clicks"])
    lines.append(f"- Click tracks ({names}): F {_span([low, high], '{:.3f}')}.")
    return "\n".join(lines)


def musicality(record: dict) -> str:
    """`make check-musicality`: each song's dance with beat sync on (off in brackets) against librosa's,
    essentia's and the medoid's beats, and how many songs pass the rule by each."""
    data = record["data"]
    rows, verdicts = data["rows"], data["verdicts"]
    off = {r["song"]: r for r in rows if not r["beat_sync"]}
    on = [r for r in rows if r["beat_sync"]]

    def pair(value, other):
        return f"{value:.3f} ({other:.3f})"

    lines = [
        provenance(record),
        "",
        "| song | BAS librosa | shifted | BAS essentia | shifted | rule: medoid, BAS / shifted | skating cm/s | "
        "jerk at cuts | trackers agree (F, librosa vs ours) |",
        "| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
    ]
    for r in on:
        o = off[r["song"]]
        rule = (
            "not judged"
            if r.get("bas_medoid") is None
            else f"{r['medoid']}, {r['bas_medoid']:.3f} / {r['bas_medoid_shifted']:.3f}"
            + ("" if r["judged"] else " (not judged)")
        )
        lines.append(
            f"| {r['song']} | {pair(r['bas'], o.get('bas'))} | {r['bas_shifted']:.3f} | "
            f"{_fixed(r['bas_essentia'])} | {_fixed(r['bas_essentia_shifted'])} | {rule} | "
            f"{r['skating_cm_s']:.2f} ({o['skating_cm_s']:.2f}) | {r['jerk_at_cuts']:.0f} ({o['jerk_at_cuts']:.0f}) | "
            f"{r['tracker_f']:.2f} |"
        )
    counted = []
    trackers = (("librosa", "librosa's beats"), ("essentia", "essentia's"), ("rule", "the medoid's (judged songs)"))
    for name, what in trackers:
        met = [v[name] for v in verdicts.values() if v[name] is not None]
        passed = [song for song, v in verdicts.items() if v[name]]
        counted.append(f"against {what} {len(passed)} of {len(met)}" + (f" ({', '.join(passed)})" if passed else ""))
    lines += [
        "",
        f"Beat sync on (off in brackets), seed {data['seed']}, preset {data['preset']}. Songs that pass the rule "
        "(BAS at least 0.30 and twice the shifted score): " + "; ".join(counted) + ".",
    ]
    return "\n".join(lines)


def _paired_rows(rows: dict) -> list[str]:
    """The validation split's table of rows judged against beat sync off on the paired difference
    (``choose_tempo_weight.compare``): figures with intervals, and where a row is not no worse."""
    metrics = list(next(iter(rows.values()))["figures"])
    lines = [
        "| row | " + " | ".join(metrics) + " | no worse than beat sync off |",
        "| --- |" + " ---: |" * len(metrics) + " --- |",
    ]
    for name, row in rows.items():
        cells = [f"{v:.3g} [{lo:.3g}, {hi:.3g}]" for v, lo, hi in row["figures"].values()]
        if "against" not in row:
            verdict = "-"
        elif row["admissible"]:
            verdict = "yes"
        else:
            verdict = "no: " + ", ".join(
                f"{m} {v['difference']:+.3g} [{v['interval'][0]:+.3g}, {v['interval'][1]:+.3g}]"
                for m, v in row["against"].items()
                if not v["verdict"].startswith("holds")
            )
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {verdict} |")
    return lines


def tempo_weight(record: dict) -> str:
    """`choose_tempo_weight`'s table on the validation split: each row's figures with their intervals,
    whether it is no worse than beat sync off (and where not), and the weight chosen."""
    data = record["data"]
    lines = [provenance(record), "", *_paired_rows(data["rows"])]
    chosen = (
        f"**{data['chosen']}**, the highest BAS rule of the admissible weights"
        if data["chosen"]
        else "**none**: no weight is admissible"
    )
    lines += ["", f"Songs: {', '.join(data['songs'])}; seeds 0 to {data['seeds'] - 1}. Chosen: {chosen}."]
    return "\n".join(lines)


RATE_FIGURES = {
    "bas": "BAS (librosa)",
    "bas_shifted": "its shifted score",
    "bas_own": "BAS against the add-on's own beats",
    "skating_cm_s": "foot skating (cm/s)",
    "jerk_at_cuts": "jerk at cuts",
}


def rate_limit(record: dict) -> str:
    """`check_rate_limit`: the validation split's rows against beat sync off, then the shipped database
    on the Dance with Melody songs outside the test split, each limit's passes and clock, and the paired
    differences."""
    data = record["data"]
    validation, shipped = data["validation"], data["shipped"]
    before, after = data["limits"]
    lines = [
        provenance(record),
        "",
        f"**The validation split** (songs {', '.join(validation['songs'])}; seeds 0 to {validation['seeds'] - 1}):",
        "",
        *_paired_rows(validation["rows"]),
        "",
        f"**The shipped database** on {shipped['songs']} Dance with Melody songs outside the test split (a minute "
        f"of each), seeds 0 to {shipped['seeds'] - 1}, measured as `make check-musicality` measures:",
        "",
    ]
    for name, limit in shipped["limits"].items():
        swing = limit["swing"]
        lines.append(
            f"- Limit {name}: {limit['passed']} of {limit['dances']} dances pass the check's rule (librosa); the "
            f"fastest over the slowest rate within 2 s: median {swing['median']:.2f}, 95th percentile "
            f"{swing['p95']:.2f}, at most {swing['most']:.2f}."
        )
    differences = "; ".join(
        f"{RATE_FIGURES.get(m, m)} {v['difference']:+.3f} [{v['interval'][0]:+.3f}, {v['interval'][1]:+.3f}]"
        for m, v in shipped["differences"].items()
    )
    lines.append(f"- {after} minus {before}, per song over the seeds, 90 % interval over the songs: {differences}.")
    return "\n".join(lines)


def analysis_bench(record: dict) -> str:
    """`bench --only analysis`: each song's analysis warm and cold, the very first use, and the targets."""
    data = record["data"]
    lines = [
        provenance(record),
        "",
        "| song | run | decode (s) | features (s) | beats (s) | total (s) | peak MB |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for seconds, r in data["songs"].items():
        for kind, what in (("warm", "warm"), ("cold", "cold, fresh process (numba's cache kept)")):
            t = r[kind]
            lines.append(
                f"| {seconds} s | {what} | {t['decode']:.2f} | {t['features']:.2f} | {t['beats']:.2f} | "
                f"{t['total']:.2f} | {r['peak_mb']:.0f} |"
            )
    first = data["first_use"]
    targets = "; ".join(
        f"{t['what']} under {t['target']:g} s: {'met' if t['met'] else '**not met**'} ({t['seconds']:.2f} s)"
        for t in data["targets"]
    )
    lines += [
        "",
        f"The very first use, a 10-s song with an empty numba cache: {first['total']:.2f} s (features "
        f"{first['features']:.2f} s: numba compiling). Targets: {targets}.",
    ]
    return "\n".join(lines)


def crowd_bench(record: dict) -> str:
    """`bench --only crowd`: each crowd's time, searches, memory and closest two, and its time against
    that many single runs."""
    data = record["data"]
    rows, scaling = data["rows"], data["scaling"]
    one = rows["1"]["time"]
    lines = [
        provenance(record),
        "",
        "| dancers | time | per dancer past the first | searches per dancer | peak memory | closest two | "
        "time / (dancers x one dancer) |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for n, r in rows.items():
        scale = scaling.get(n)
        past = f"{scale['per_dancer_past_first']:.3f} s" if scale else ""
        ratio = f"{scale['ratio']:.2f}" + ("" if scale["linear"] else " (worse than linear)") if scale else ""
        closest = f"{r['closest_cm']:.0f} cm" if int(n) > 1 else ""
        lines.append(
            f"| {n} | {r['time']:.2f} s | {past} | {sum(r['tries']) / int(n):.2f} | {r['peak_mb']:.0f} MB | "
            f"{closest} | {ratio} |"
        )
    lines += ["", f"One dancer alone: {one:.2f} s, on the 12-s fixture song with its analysis cached."]
    return "\n".join(lines)


def crowd_musicality(record: dict) -> str:
    """`check_musicality --crowd N`: each song's crowd, its dancers' BAS against librosa's beats (and
    shifted), how many pass the check's rule and the beat rule, and how close the closest two came."""
    data = record["data"]
    crowds = data["crowds"]
    lines = [
        provenance(record),
        "",
        "| song | seeds | closest two | BAS librosa / shifted, each dancer | pass (librosa) | pass (beat rule) | "
        "exactly on the add-on's beats |",
        "| --- | --- | ---: | --- | ---: | ---: | ---: |",
    ]
    for c in crowds:
        dancers = c["dancers"]
        scores = ", ".join(f"{d['bas']:.3f} / {d['bas_shifted']:.3f}" for d in dancers)
        judged = [v for v in c["rule_passed"] if v is not None]
        rule = f"{sum(judged)} of {len(judged)}" if judged else "not judged"
        ceiling = f"{dancers[0]['ceiling']:.3f} / {dancers[0]['ceiling_shifted']:.3f}"
        lines.append(
            f"| {c['song']} | {', '.join(map(str, c['seeds']))} | {c['closest_cm']:.0f} cm | {scores} | "
            f"{c['passed']} of {len(dancers)} | {rule} | {ceiling} |"
        )
    total = sum(len(c["dancers"]) for c in crowds)
    judged = [v for c in crowds for v in c["rule_passed"] if v is not None]
    lines += [
        "",
        f"Crowds of {data['crowd']}, preset {data['preset']}: {sum(c['passed'] for c in crowds)} of {total} dancers "
        f"pass the check's rule against librosa's beats (BAS at least 0.30 and twice the shifted score); by the beat "
        f"rule (the medoid's beats) {sum(judged)} of {len(judged)} judged dancers.",
    ]
    return "\n".join(lines)
