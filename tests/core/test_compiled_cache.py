# SPDX-License-Identifier: GPL-3.0-or-later
"""The compiled kernels' on-disk cache holds under any package name, in any order, and a damaged or
foreign entry is compiled again with one line saying so (issue: the README's two commands, in order).

Each run is a fresh Python process with the same NUMBA_CACHE_DIR, as `make demo` (batch.py, which
loads the checkout as the package ``pc_dance``) and `make test` (the core as ``pcdance_addon``) are.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Runs the search (search_kernel.step) and the beat warp (beat_sync.chain_steps) under the package
# name in argv[1] and prints their results and numba's cache hits and misses as JSON. With "forge",
# it then relabels its cache entries as the other name's, as an older release's cache left them: an
# entry that name finds for itself but whose code imports a package that process does not have.
DRIVER = r"""
import importlib, importlib.util, json, sys
import numpy as np

name, repo = sys.argv[1], sys.argv[2]
if name == "pc_dance":  # batch.py's load_addon(): the checkout as a package named pc_dance
    spec = importlib.util.spec_from_file_location(name, repo + "/__init__.py", submodule_search_locations=[repo])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    spec.loader.exec_module(package)
    prefix = "pc_dance.pcdance_addon"
else:
    sys.path.insert(0, repo)
    prefix = "pcdance_addon"
search = importlib.import_module(prefix + ".synthesis.search.viterbi")
graph_module = importlib.import_module(prefix + ".synthesis.search.graph")
beat_sync = importlib.import_module(prefix + ".synthesis.beat_sync")
kernel = importlib.import_module(prefix + ".synthesis.search.kernel")

rng = np.random.default_rng(3)
n = 12
src = np.array([i for j in range(n) for i in range(n) if i != j])
dst = np.array([j for j in range(n) for i in range(n) if i != j])
graph = graph_module.MotionGraph(n, src, dst, rng.uniform(0, 20, len(src)), np.zeros(len(src), bool))
result = search.viterbi(graph, rng.uniform(0, 50, (10, n)), rng.normal(0, 1, (n, 2)), rng.uniform(-3, 3, n))
warp = beat_sync.plan_warp(np.arange(0.5, 20, 0.5), np.sort(rng.uniform(0, 20, 30)), 20.0, 21.0)
stats = {}
for label, kernel_function in (("step", kernel.step), ("chain_steps", beat_sync.chain_steps)):
    stats[label] = [sum(kernel_function.stats.cache_hits.values()), sum(kernel_function.stats.cache_misses.values())]
if len(sys.argv) > 3 and sys.argv[3] == "forge":
    other = "pcdance_addon" if name == "pc_dance" else "pc_dance.pcdance_addon"
    for kernel_function in (kernel.step, beat_sync.chain_steps):
        index = kernel_function._cache._cache_file
        entries = index._load_index()
        index._save_index({(*key[:-1], key[-1].replace(prefix, other, 1)): data for key, data in entries.items()})
knots = warp.knots_song.tolist() + warp.knots_dance.tolist()
print(json.dumps({"path": result.path.tolist(), "knots": knots, "stats": stats}))
"""


def run(name: str, cache: Path, *extra: str) -> tuple[dict, str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run(
        [sys.executable, "-c", DRIVER, name, str(REPO), *extra], capture_output=True, text=True, env=env, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    return json.loads(done.stdout.splitlines()[-1]), done.stderr


@pytest.mark.slow
def test_each_package_name_keeps_its_own_compiled_code_in_one_folder_in_any_order(tmp_path):
    batch, batch_log = run("pc_dance", tmp_path)  # make demo first: batch.py compiles
    assert batch["stats"] == {"step": [0, 1], "chain_steps": [0, 1]}, batch_log
    core, core_log = run("pcdance_addon", tmp_path)  # then make test: the core under its own name
    assert core["path"] == batch["path"] and core["knots"] == batch["knots"]
    assert core["stats"] == {"step": [0, 1], "chain_steps": [0, 1]}, core_log  # its own entry, not batch's
    assert "could not be read" not in core_log  # nothing was damaged: no entry to reject
    again, _ = run("pc_dance", tmp_path)  # and batch's entry survived the core's save beside it
    assert again["stats"] == {"step": [1, 0], "chain_steps": [1, 0]}
    assert again["path"] == batch["path"] and again["knots"] == batch["knots"]


@pytest.mark.slow
def test_a_foreign_or_damaged_cache_entry_is_compiled_again_with_a_message(tmp_path):
    reference, _ = run("pc_dance", tmp_path, "forge")  # leaves entries that claim the core's name
    foreign, foreign_log = run("pcdance_addon", tmp_path)
    assert "No module named 'pc_dance'" in foreign_log and "compiling it again" in foreign_log
    assert foreign_log.count("could not be read") == 2  # one line per kernel
    assert foreign["stats"] == {"step": [0, 1], "chain_steps": [0, 1]}
    assert foreign["path"] == reference["path"] and foreign["knots"] == reference["knots"]

    damaged_files = sorted(tmp_path.rglob("*.nb[ic]"))
    assert damaged_files
    for path in damaged_files:
        path.write_bytes(b"not a numba cache file")
    damaged, damaged_log = run("pcdance_addon", tmp_path)
    assert damaged_log.count("could not be read") == 2, damaged_log
    assert damaged["path"] == reference["path"] and damaged["knots"] == reference["knots"]

    rebuilt, rebuilt_log = run("pcdance_addon", tmp_path)  # what was compiled again was kept
    assert rebuilt["stats"] == {"step": [1, 0], "chain_steps": [1, 0]}, rebuilt_log
    assert "could not be read" not in rebuilt_log
