# SPDX-License-Identifier: GPL-3.0-or-later
"""`make bench`: speed and memory figures measured on this machine, in one run.

- music analysis of a 60-s and a 3-min song (real xmoto music, looped), split into decode,
  features and beat tracking; each song in a fresh process ("cold": imports, numba's cached
  compilation, the beat network loading) and then again in the same process ("warm"), with
  the process's peak memory, and a first use with an empty numba cache; ``--hour`` adds a
  one-hour song.
- the motion database build from the CMU clips (mirrored, as the default database is);
- beat sync on a 5-min song: the tempo term, the warp's plan and the resampling, beside composing;
- the Viterbi search on random graphs of the paper's Table 4 sizes and larger, each in a fresh
  process for its peak memory, with the ratio to the paper's figure and to a per-edge Python loop.
"""

import argparse
import importlib
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tools.data.shared_data import REPO, shared_dir
from tools.figures.measurements import record_argument, write_measurement


def peak_mb() -> float:
    """This process's peak resident memory (MB). Linux keeps ru_maxrss across exec, so a child
    started from a parent that had loaded Blender would report the parent's peak; VmHWM is the
    process's own."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def write_song(source: Path, seconds: float, out: Path) -> Path:
    """Loop ``source`` to ``seconds`` and write it as Ogg Vorbis in blocks (libsndfile 1.2.2 crashed
    writing a ~200-s Vorbis file in one call)."""
    import numpy as np
    import soundfile as sf

    music, rate = sf.read(source, dtype="float32", always_2d=True)
    total = int(seconds * rate)
    with sf.SoundFile(out, "w", rate, music.shape[1], format="OGG", subtype="VORBIS") as handle:
        done = 0
        while done < total:
            n = min(len(music), total - done, 10 * rate)
            start = done % len(music)
            n = min(n, len(music) - start)
            handle.write(np.ascontiguousarray(music[start : start + n]))
            done += n
    return out


def analyse_once(path: str) -> None:
    """Child process: analyse twice, print timings and peak memory as JSON."""
    from pcdance_addon.music.analysis import analyze

    t0 = time.perf_counter()
    cold = analyze(path)
    t1 = time.perf_counter()
    warm = analyze(path)
    t2 = time.perf_counter()
    print(
        json.dumps(
            {
                "duration": cold.duration,
                "cold": {**cold.timings, "total": t1 - t0},
                "warm": {**warm.timings, "total": t2 - t1},
                "peak_mb": peak_mb(),
                "tracker": cold.tracker,
            }
        )
    )


def _analyse_in_fresh_process(song: Path, env: dict | None = None) -> dict:
    import os

    out = subprocess.run(
        [sys.executable, "-m", "tools.checks.bench", "--analyse-one", str(song)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, **(env or {})},
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_analysis(hour: bool) -> dict:
    """Issue "Beats for every user": a 60-s song warm under 1 s, a 3-min one warm under 3 s and
    cold (a fresh process, numba's compiled code kept on disk as the add-on keeps it) under 8 s.
    A 10-s song runs first with an empty numba cache: the very first use. Printed; returns the
    figures: each song's stage times warm and cold, the first use and each target met or not."""
    from tools.checks.check_music import music_dir

    source = music_dir() / "batcave.ogg"
    lengths = [60.0, 180.0] + ([3600.0] if hour else [])
    print("music analysis (s)                decode  features  beats   total | peak MB | s per audio minute")
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        numba_cache = Path(tmp) / "numba"
        kept = {"NUMBA_CACHE_DIR": str(numba_cache)}
        song0 = write_song(source, 10.0, Path(tmp) / "song_10.ogg")
        first = _analyse_in_fresh_process(song0, kept)  # fills the empty numba cache
        for seconds in lengths:
            song = write_song(source, seconds, Path(tmp) / f"song_{int(seconds)}.ogg")
            rows[seconds] = r = _analyse_in_fresh_process(song, kept)
            for kind in ("cold", "warm"):
                t = r[kind]
                label = f"{seconds:6.0f}-s song, {kind}" + (" (numba cache kept)" if kind == "cold" else "")
                print(
                    f"  {label:32s}{t['decode']:6.2f}  {t['features']:8.2f}  {t['beats']:5.2f}  "
                    f"{t['total']:6.2f} | {r['peak_mb']:7.0f} | {60 * t['total'] / r['duration']:.2f}"
                )
    t = first["cold"]
    print(f"  10-s song, cold, empty numba cache: {t['total']:.2f} s (features {t['features']:.2f} s: numba compiling)")
    print(f"  tracker: {rows[60.0]['tracker']}")
    short, three, cold = rows[60.0]["warm"]["total"], rows[180.0]["warm"]["total"], rows[180.0]["cold"]["total"]
    print(f"  warm 3-min / 60-s time ratio: {three / short:.2f} (linear would be {rows[180.0]['duration'] / 60:.2f})")
    targets = []
    for what, value, target in (("60-s warm", short, 1.0), ("3-min warm", three, 3.0), ("3-min cold", cold, 8.0)):
        print(f"  target: {what} under {target:.0f} s: {'met' if value < target else 'NOT met'} ({value:.2f} s)")
        targets.append({"what": what, "seconds": value, "target": target, "met": value < target})
    return {"songs": {f"{s:.0f}": r for s, r in rows.items()}, "first_use": first["cold"], "targets": targets}


def bench_database() -> None:
    from pcdance_addon.formats.database import build_database, load_database, save_database
    from tools.build.build_default_db import load_default_motions

    t0 = time.perf_counter()
    motions, _ = load_default_motions(progress=lambda msg: None)
    t1 = time.perf_counter()
    db = build_database(motions, mirror=True)
    t2 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = save_database(db, Path(tmp) / "db.npz")
        t3 = time.perf_counter()
        load_database(path)
        t4 = time.perf_counter()
    seconds_of_motion = sum(m.duration for m in motions)
    print(f"database: {len(motions)} clips, {seconds_of_motion / 60:.1f} min of motion, {db.n_units} units")
    print(f"  read + map onto the canonical skeleton: {t1 - t0:6.2f} s")
    print(f"  mirror + resample + cut + features + beats: {t2 - t1:6.2f} s")
    print(f"  save: {t3 - t2:.2f} s   load: {t4 - t3:.2f} s")
    print(f"  build speed: {seconds_of_motion / (t2 - t0):.0f} x real time")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hour", action="store_true", help="also analyse a one-hour song")
    parser.add_argument(
        "--only",
        choices=["analysis", "database", "search", "beatsync", "keyframes", "encoders", "crowd"],
        help="run one part",
    )
    parser.add_argument("--analyse-one", help=argparse.SUPPRESS)
    parser.add_argument("--crowd-one", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--search-one", help=argparse.SUPPRESS)
    parser.add_argument(
        "--record",
        type=record_argument,
        help="with --only search, analysis or crowd: also write its figures as JSON there",
    )
    args = parser.parse_args(argv)
    if args.record and args.only not in ("search", "analysis", "crowd"):
        parser.error("--record: give --only search, analysis or crowd too (only their figures are recorded)")
    if args.analyse_one:
        analyse_once(args.analyse_one)
        return
    if args.search_one:
        search_once(args.search_one)
        return
    if args.crowd_one:
        crowd_once(args.crowd_one)
        return
    if args.only in (None, "encoders"):
        bench_encoders()
    if args.only in (None, "keyframes"):
        bench_keyframes()
    if args.only in (None, "search"):
        search = bench_search()
        if args.record:
            write_measurement(args.record, search)
    if args.only in (None, "beatsync"):
        bench_beat_sync()
    if args.only in (None, "crowd"):
        crowd = bench_crowd()
        if args.record and crowd is not None:
            write_measurement(args.record, crowd)
    if args.only in ("search", "beatsync", "keyframes", "encoders", "crowd"):
        return
    if shared_dir() is None:
        print("../shared/data is not beside the repository: nothing to benchmark on")
        return
    if args.only in (None, "analysis"):
        analysis = bench_analysis(args.hour)
        if args.record:
            write_measurement(args.record, analysis)
    if args.only in (None, "database"):
        bench_database()


PAPER_TABLE4 = {(100_000, 60): 1.54, (100_000, 120): 3.20, (200_000, 60): 3.31, (200_000, 120): 6.47}


def random_graph(n_edges: int, out_degree: int = 50, seed: int = 0):
    import numpy as np

    from pcdance_addon.synthesis.search.graph import MotionGraph

    rng = np.random.default_rng(seed)
    n_nodes = max(n_edges // out_degree, 2)
    src = rng.integers(0, n_nodes, n_edges)
    dst = (src + 1 + rng.integers(0, n_nodes - 1, n_edges)) % n_nodes  # never a self loop
    # One edge per pair, as in a real graph: a repeated pair would give a path two gaps.
    pairs = np.unique(dst.astype(np.int64) * n_nodes + src)
    src, dst = pairs % n_nodes, pairs // n_nodes  # sorted by destination, then source
    n = len(pairs)
    return MotionGraph(n_nodes, src, dst, rng.uniform(0, 20, n), np.zeros(n, bool))


def python_loop_viterbi(graph, node_cost, w):
    """The plain per-edge loop the compiled search replaces (first-order terms only), for the ratio."""
    import math

    acc = list(node_cost[0])
    for t in range(1, len(node_cost)):
        best = [math.inf] * graph.n_nodes
        for s, d, g in zip(graph.src.tolist(), graph.dst.tolist(), graph.gap.tolist(), strict=True):
            c = acc[s] + w.lambda4 * g
            if c < best[d]:
                best[d] = c
        acc = [b + node_cost[t, j] for j, b in enumerate(best)]
    return min(acc)


def bench_search() -> dict:
    """The search grid (see the module's docstring), printed; returns its figures: each graph's row,
    the default database's graph and search, and the compiled search against a per-edge Python loop."""
    import numpy as np

    from pcdance_addon.synthesis.search.viterbi import STATES_PER_NODE, viterbi
    from pcdance_addon.synthesis.settings import SearchWeights

    print(f"search (Viterbi over edges, all eq. 17 path terms on, {STATES_PER_NODE} path states per node)")
    print("  edges       song   nodes   first (s)  best of 5  peak MB | paper (s)  paper / ours (best)")
    grid = [(100_000, 60), (100_000, 120), (200_000, 60), (200_000, 120), (1_000_000, 60), (1_000_000, 300)]
    grid += [(10_000_000, 300)]
    measured = {}
    for n_edges, seconds in grid:
        out = subprocess.run(
            [sys.executable, "-m", "tools.checks.bench", "--search-one", f"{n_edges},{seconds}"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        )
        r = json.loads(out.stdout.strip().splitlines()[-1])
        measured[(n_edges, seconds)] = r
        paper = PAPER_TABLE4.get((n_edges, seconds))
        ratio = f"{paper:6.2f}  {paper / r['best']:8.0f}x" if paper else "     -          -"
        best = f"{r['best']:9.3f}" if n_edges <= 1_000_000 else "        -"
        print(
            f"  {n_edges:>10,}  {seconds:4d} s {r['nodes']:7d}  {r['time']:9.3f}  {best}  {r['peak_mb']:7.0f} | {ratio}"
        )
    small, large = measured[(100_000, 60)], measured[(10_000_000, 300)]
    met = {True: "met", False: "NOT met"}
    print(f"  target: 100k edges / 60 s under 0.030 s warm: {met[small['best'] < 0.030]} ({small['best']:.3f} s)")
    print(
        f"  target: 10M edges / 300 s under 30 s in under 2 GB: {met[large['time'] < 30 and large['peak_mb'] < 2048]} "
        f"({large['time']:.1f} s, {large['peak_mb']:.0f} MB)"
    )
    from pcdance_addon import DEFAULT_DATABASE
    from pcdance_addon.formats.database import load_database
    from pcdance_addon.synthesis.search.graph import build_graph
    from pcdance_addon.synthesis.synthesize import unit_travel

    db = load_database(DEFAULT_DATABASE)
    t0 = time.perf_counter()
    real = build_graph(db)
    t1 = time.perf_counter()
    travel, turn = unit_travel(db)
    costs = np.random.default_rng(3).uniform(0, 50, (150, real.n_nodes))
    t2 = time.perf_counter()
    viterbi(real, costs, travel, turn)
    t3 = time.perf_counter()
    print(
        f"  default database: graph of {real.n_nodes} units and {real.n_edges:,} edges built in {t1 - t0:.3f} s; "
        f"a 300-s song searched in {t3 - t2:.3f} s"
    )
    default_db = {"units": real.n_nodes, "edges": real.n_edges, "graph_s": t1 - t0, "search_300s_song_s": t3 - t2}
    graph = random_graph(100_000)
    rng = np.random.default_rng(1)
    node_cost = rng.uniform(0, 50, (30, graph.n_nodes))
    flat = SearchWeights(lambda6=0.0, lambda7=0.0)
    t0 = time.perf_counter()
    fast = viterbi(graph, node_cost, np.zeros((graph.n_nodes, 2)), np.zeros(graph.n_nodes), flat)
    t1 = time.perf_counter()
    slow = python_loop_viterbi(graph, node_cost, flat)
    t2 = time.perf_counter()
    assert abs(fast.cost - slow) < 1e-6 * max(1.0, abs(slow))
    print(
        f"  100k edges / 60 s, first-order terms: compiled search {t1 - t0:.3f} s, per-edge Python loop "
        f"{t2 - t1:.2f} s: {(t2 - t1) / (t1 - t0):.0f}x (same optimum {slow:.2f})"
    )
    return {
        "states_per_node": STATES_PER_NODE,
        "grid": [{"edges": e, "seconds": s, "paper": PAPER_TABLE4.get((e, s))} | r for (e, s), r in measured.items()],
        "default_database": default_db,
        "python_loop": {"compiled_s": t1 - t0, "python_s": t2 - t1},
    }


def bench_beat_sync(seconds: float = 300.0) -> None:
    """Beat sync's own cost for a 5-min song on the default database: the tempo term over every
    (song unit, database unit), the warp's plan (its DP over beat pairs) and the resampling, each
    the best of 3, against composing the same path (which beat sync comes on top of)."""
    import numpy as np

    from pcdance_addon import DEFAULT_DATABASE
    from pcdance_addon.formats.database import load_database
    from pcdance_addon.synthesis.beat_sync import (
        extra_dance,
        music_intervals,
        path_beats,
        plan_warp,
        tempo_cost,
        warp_motion,
    )
    from pcdance_addon.synthesis.compose import compose

    db = load_database(DEFAULT_DATABASE)
    rng = np.random.default_rng(0)
    n_units = int(seconds // 2)
    path = rng.integers(0, db.n_units, int(np.ceil(n_units * (1 + extra_dance()))) + 1)
    # 126 bpm with a little tracker jitter: what a pop song gives.
    beats = np.arange(0.3, seconds, 60 / 126) + rng.normal(0, 0.01, len(np.arange(0.3, seconds, 60 / 126)))

    def best_of(fn, runs=3):
        times = []
        for _ in range(runs):
            t0 = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - t0)
        return min(times), out

    t_compose, composed = best_of(lambda: compose(db, path))
    motion = composed.motion
    t_tempo, _ = best_of(lambda: tempo_cost(db.beat_interval, music_intervals(beats, n_units)))
    times, confidence = path_beats(db.beat_times, db.beat_confidence, path)
    t_plan, warp = best_of(lambda: plan_warp(beats, times, seconds, motion.duration, confidence))
    t_warp, _ = best_of(lambda: warp_motion(motion, warp, int(seconds * motion.fps)))
    total = t_tempo + t_plan + t_warp
    print(
        f"beat sync, {seconds:.0f}-s song ({len(beats)} beats, {len(times)} motion beats, {db.n_units} units): "
        f"tempo term {t_tempo:.3f} s, plan {t_plan:.3f} s, warp {t_warp:.3f} s; total {total:.3f} s = "
        f"{total / t_compose:.2f}x composing the path ({t_compose:.3f} s); {warp.matched} beats matched"
    )


CROWD_SIZES = (1, 10, 50)


def crowd_once(n: int) -> None:
    """Child process: a crowd of ``n`` on the fixture song (analysis cached first, as in a session)."""
    from pcdance_addon.music.analysis import analyze_cached
    from pcdance_addon.synthesis.crowd.dances import generate_crowd

    song = REPO / "tests" / "fixtures" / "xmoto_madeirastew_trim.ogg"
    analyze_cached(song)
    t0 = time.perf_counter()
    crowd = generate_crowd(song, n)
    elapsed = time.perf_counter() - t0
    print(json.dumps({"time": elapsed, "peak_mb": peak_mb(), "closest_cm": crowd.closest_cm, "tries": crowd.tries}))


LINEAR = 1.1  # a crowd of n within 1.1 times n single runs counts as linear (the machine's noise)


def bench_crowd() -> dict | None:
    """Time and peak memory for crowds of 1, 10 and 50 on one song, each in a fresh process: the
    analysis and graph are shared, so time grows with the dancers' searches only. Printed; returns
    each crowd's figures and its time against that many single runs (None if a crowd failed)."""
    rows = {}
    for n in CROWD_SIZES:
        out = subprocess.run(
            [sys.executable, "-m", "tools.checks.bench", "--crowd-one", str(n)],
            cwd=REPO,
            capture_output=True,
            text=True,
        )
        if out.returncode:
            print(f"crowd of {n}: failed\n{out.stderr[-1000:]}")
            return None
        rows[n] = json.loads(out.stdout.strip().splitlines()[-1])
        r = rows[n]
        print(
            f"crowd of {n:2d} on the 12-s fixture song: {r['time']:6.2f} s ({r['time'] / n:.3f} s per dancer), "
            f"peak {r['peak_mb']:.0f} MB, {sum(r['tries'])} searches ({sum(r['tries']) / n:.2f} per dancer)"
            + (f", closest two {r['closest_cm']:.0f} cm apart" if n > 1 else "")
        )
    per_one = rows[1]["time"]
    scaling = {}
    for n in CROWD_SIZES[1:]:
        ratio = rows[n]["time"] / (n * per_one)
        verdict = "linear or better" if ratio <= LINEAR else "WORSE than linear"
        extra = (rows[n]["time"] - per_one) / (n - 1)
        per_search = (rows[n]["time"] - per_one) / max(sum(rows[n]["tries"]) - 1, 1)
        scaling[n] = {"ratio": ratio, "linear": ratio <= LINEAR, "per_dancer_past_first": extra}
        print(
            f"  time for {n} / ({n} x time for 1): {ratio:.2f} ({verdict}); each dancer past the first {extra:.3f} s, "
            f"each search past the first {per_search:.3f} s"
        )
    last = CROWD_SIZES[-1]
    grow = rows[last]["peak_mb"] - rows[1]["peak_mb"]
    print(f"  peak memory grows {grow:.0f} MB from 1 to {last} dancers ({grow / (last - 1):.1f} MB per dancer)")
    return {"rows": {str(n): r for n, r in rows.items()}, "scaling": {str(n): v for n, v in scaling.items()}}


def search_once(spec: str) -> None:
    import numpy as np

    from pcdance_addon.synthesis.search.viterbi import viterbi

    n_edges, seconds = (int(v) for v in spec.split(","))
    graph = random_graph(n_edges)
    rng = np.random.default_rng(2)
    steps = seconds // 2
    node_cost = rng.uniform(0, 50, (steps, graph.n_nodes))
    disp = rng.normal(0, 0.5, (graph.n_nodes, 2))
    turn = rng.uniform(-1, 1, graph.n_nodes)
    times = []
    # The first run in a fresh process pays numpy's warm-up (page faults of the first allocations);
    # later runs show the steady state an add-on session sees. Small cases are run five times.
    for _ in range(5 if n_edges <= 1_000_000 else 1):
        t0 = time.perf_counter()
        viterbi(graph, node_cost, disp, turn)
        times.append(time.perf_counter() - t0)
    peak = peak_mb()
    print(json.dumps({"time": times[0], "best": min(times), "peak_mb": peak, "nodes": graph.n_nodes}))


def bench_keyframes() -> None:
    """A 3-min dance written with foreach_set, against per-key keyframe_insert on a 10-s clip."""
    import bpy
    import numpy as np

    from batch import load_addon
    from pcdance_addon import DEFAULT_DATABASE
    from pcdance_addon.formats.database import load_database
    from pcdance_addon.motion.skeleton import JOINT_NAMES, OFFSETS, PARENTS, REST_PELVIS_HEIGHT
    from pcdance_addon.synthesis.compose import compose

    addon = load_addon().__name__
    aw = importlib.import_module(f"{addon}.scene.action_writer")
    rig_binding = importlib.import_module(f"{addon}.scene.rig_binding")
    bpy.ops.wm.read_homefile(use_empty=True)
    db = load_database(DEFAULT_DATABASE)
    path = np.random.default_rng(0).integers(0, db.n_units, 90)  # 90 units = 180 s
    motion = compose(db, path).motion
    obj = aw.create_dancer(bpy.context, JOINT_NAMES, PARENTS, OFFSETS, REST_PELVIS_HEIGHT)
    t0 = time.perf_counter()
    aw.write_action(obj, motion, 30.0, "bench", rig_binding.binding_for(obj))
    fast = time.perf_counter() - t0
    keys_fast = motion.n_frames * (4 * len(JOINT_NAMES) + 3)
    # The slow way on 10 s: set each pose, keyframe_insert every channel of every bone per frame.
    short = 300
    obj.animation_data.action = None
    t0 = time.perf_counter()
    for f in range(short):
        for name in JOINT_NAMES:
            pb = obj.pose.bones[name]
            pb.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
            pb.keyframe_insert("rotation_quaternion", frame=f + 1)
        obj.pose.bones[JOINT_NAMES[0]].keyframe_insert("location", frame=f + 1)
    slow = time.perf_counter() - t0
    keys_slow = short * (4 * len(JOINT_NAMES) + 3)
    print(f"keyframes (Blender {bpy.app.version_string}):")
    print(f"  3-min dance, {keys_fast:,} keys with foreach_set: {fast:.3f} s ({keys_fast / fast:,.0f} keys/s)")
    print(f"  10-s clip, {keys_slow:,} keys with keyframe_insert: {slow:.3f} s ({keys_slow / slow:,.0f} keys/s)")
    print(
        f"  per key, foreach_set is {(slow / keys_slow) / (fast / keys_fast):.0f}x faster; target 3-min under 1 s: "
        f"{'met' if fast < 1.0 else 'NOT met'}"
    )


def bench_encoders() -> None:
    """Encoder inference for 150 units (a 5-min song), music and dance, after one warm-up run."""
    import numpy as np

    from pcdance_addon.synthesis.encoders import embed_dance, embed_music

    rng = np.random.default_rng(0)
    logmel = rng.uniform(-1, 1, (150, 1, 96, 200)).astype(np.float32)
    rhythm = rng.uniform(0, 1, (150, 2, 200)).astype(np.float32)
    rot6d = rng.uniform(-1, 1, (150, 6, 22, 60)).astype(np.float32)
    drhythm = rng.uniform(0, 1, (150, 5, 60)).astype(np.float32)
    embed_music(logmel[:2], rhythm[:2])
    embed_dance(rot6d[:2], drhythm[:2])
    t0 = time.perf_counter()
    embed_music(logmel, rhythm)
    t1 = time.perf_counter()
    embed_dance(rot6d, drhythm)
    t2 = time.perf_counter()
    print(f"encoders (onnxruntime, 150 units = a 5-min song): music {t1 - t0:.3f} s, dance {t2 - t1:.3f} s")


if __name__ == "__main__":
    main()
