# SPDX-License-Identifier: GPL-3.0-or-later
# `make demo` and `make test` each do their own setup on a fresh machine (Python 3.11 and 3.13 needed).

PYTHON ?= python3.11
# Python 3.13, for Blender 5.1 to 5.3: on PATH, else pyenv's (this machine's kind has it there).
PYTHON313 ?= $(shell for p in python3.13 $$(pyenv root 2>/dev/null)/versions/3.13*/bin/python3.13; do \
	$$p -c 'import sys; assert sys.version_info[:2] == (3, 13)' 2>/dev/null && { command -v $$p; break; }; done)
VENV := .venv
VENV313 := .venv313
VENV53 := .venv53
VENV45 := .venv45
VENV42 := .venv42
BPY := 5.0.1
BPY53 := 5.3.1
BPY45 := 4.5.17
BPY42 := 4.2.23
PY := $(VENV)/bin/python
PY313 := $(VENV313)/bin/python
PY53 := $(VENV53)/bin/python
PY45 := $(VENV45)/bin/python
PY42 := $(VENV42)/bin/python
EXT_TEST_DIR := build/ext-test
export PYTHON313

.PHONY: setup demo test lint format test-core test-core-all test-blender extension extension-test models train eval bench figures check-musicality check-beats beat-model check-wheels need-python313 clean

setup: $(VENV)/.installed $(VENV313)/.installed $(VENV53)/.installed $(VENV45)/.installed $(VENV42)/.installed

need-python313:
	@test -n "$(PYTHON313)" || { echo "Python 3.13 is needed (Blender 5.1 to 5.3 run it): install it, e.g. 'pyenv install 3.13', or give its path as PYTHON313=/path/to/python3.13"; exit 2; }

# The main environment: bpy 5.0.1 (real Blender as a module) and every package the core uses.
$(VENV)/.installed: requirements.txt requirements-dev.txt requirements-farm.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt -r requirements-dev.txt \
		-r requirements-farm.txt bpy==$(BPY)
	@touch $@

# The core on Python 3.13 and numpy 2 (Blender 5.1 to 5.3's): the same pins, and bpy 5.3.1 for the
# farm's batch jobs (the core itself never imports it).
$(VENV313)/.installed: requirements.txt requirements-dev.txt requirements-farm.txt | need-python313
	@test -x $(PY313) || $(PYTHON313) -m venv $(VENV313)
	$(PY313) -m pip install --quiet --disable-pip-version-check -r requirements.txt -r requirements-dev.txt \
		-r requirements-farm.txt bpy==$(BPY53)
	@touch $@

# Blender 5.3 with nothing else: the add-on must run there on the cp313 wheels its zip bundles.
$(VENV53)/.installed: requirements-dev.txt | need-python313
	@test -x $(PY53) || $(PYTHON313) -m venv $(VENV53)
	$(PY53) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt bpy==$(BPY53)
	@touch $@

# Blender 4.5 LTS with nothing else: the add-on must run there on the wheels its zip bundles.
$(VENV45)/.installed: requirements-dev.txt
	@test -x $(PY45) || $(PYTHON) -m venv $(VENV45)
	$(PY45) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt bpy==$(BPY45)
	@touch $@

# Blender 4.2 LTS, the manifest's minimum, likewise bare (its bpy module is built without audio).
$(VENV42)/.installed: requirements-dev.txt
	@test -x $(PY42) || $(PYTHON) -m venv $(VENV42)
	$(PY42) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt bpy==$(BPY42)
	@touch $@

demo: $(VENV)/.installed
	$(PY) -m tools.demo

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(VENV)/.installed
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

# The core on both Pythons: 3.11 with numpy 1.26 (Blender 4.2 to 5.0), 3.13 with numpy 2.5 (5.1 to 5.3).
# test-core skips the tests marked slow (5 s or more each: fresh processes, a Dask farm, the style
# cross-validation), for a quick run while working; make test runs every test (test-core-all).
test-core: $(VENV)/.installed $(VENV313)/.installed
	$(PY) -m pytest -q -m "not slow" tests/core tests/real_data
	$(PY313) -m pytest -q -p no:cacheprovider -m "not slow" tests/core

test-core-all: $(VENV)/.installed $(VENV313)/.installed
	$(PY) -m pytest -q tests/core tests/real_data
	$(PY313) -m pytest -q -p no:cacheprovider tests/core

# The Linux zip and the opt-in madmom tracker's zip, as the Blender tier installs them.
extension-test: $(VENV)/.installed | need-python313
	$(PY) -m tools.build.build_extension --platforms linux-x64 --out $(EXT_TEST_DIR)

# The Blender tier: the built zip installed into bpy 5.3.1, 5.0.1, 4.5 LTS and 4.2 LTS as a user
# installs it; the madmom zip too, part way through (tests/blender/test_madmom_tracker.py).
BLENDER_ZIPS = PCDANCE_EXT_ZIP=$$(ls $(EXT_TEST_DIR)/pc_dance-*-linux_x64.zip) \
	PCDANCE_MADMOM_ZIP=$$(ls $(EXT_TEST_DIR)/pc_dance_madmom-*-linux_x64.zip)
test-blender: setup extension-test
	$(BLENDER_ZIPS) $(PY53) -m pytest -q -p no:cacheprovider tests/blender
	$(BLENDER_ZIPS) $(PY) -m pytest -q -p no:cacheprovider tests/blender
	$(BLENDER_ZIPS) $(PY45) -m pytest -q -p no:cacheprovider tests/blender
	$(BLENDER_ZIPS) $(PY42) -m pytest -q -p no:cacheprovider tests/blender

test: setup lint check-wheels test-core-all test-blender

# Every platform's wheel set resolves for both Pythons (pip's dry run, metadata only): the zips can be built.
check-wheels: $(VENV)/.installed | need-python313
	$(PY) -m tools.build.build_extension --check-wheels

# Every platform's zip (each with Python 3.11's and 3.13's wheels) and the opt-in madmom zip (Linux).
extension: $(VENV)/.installed | need-python313
	$(PY) -m tools.build.build_extension --out dist

models: $(VENV)/.installed
	$(PY) -m tools.build.build_default_db

# Encoders: pairs from Dance with Melody (corrected clock, augmented copies, three splits), every
# variant (full, without triplet, without rhythm alignment, untrained floor) with 3 seeds into
# build/train, seed 0's full model shipped into models/, the model card with intervals over the test
# dances, the default database re-embedded, then the song-style classifier (with its cross-validation)
# and the style prototypes, from every song as the add-on analyses it.
train: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	$(PY) -m tools.data.paired_dataset
	$(PY) -m tools.train.train_seeds --ship
	$(PY) -m tools.train.write_model_card
	$(PY) -m tools.build.build_default_db
	$(PY) -m tools.train.style_song_features
	$(PY) -m tools.train.fit_song_style
	$(PY) -m tools.train.fit_style_prototypes

# The evaluation (issue: the paper's tables): every row runs on the held-out Dance with Melody
# dances; the encoder rows use build/train's 3 seeds (trained here when missing); writes
# reports/eval.md and figures.
eval: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	test -f build/pairs.npz || $(PY) -m tools.data.paired_dataset
	$(PY) -m tools.train.train_seeds --variants full no_triplet no_rhythm --missing-only
	$(PY) -m tools.eval.evaluate --out reports

bench: $(VENV)/.installed
	$(PY) -m tools.checks.bench

# The README's marked figures, measured again by their tools and written between their markers
# (tools/figures/registry.py lists each tool; about an hour here; a card's figure is measured by
# make train, with the model it describes).
# Without measuring: python -m tools.figures.write_figures; the check: --check (make test runs it).
figures: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -r requirements-check.txt
	$(PY) -m tools.figures.write_figures --run

# Does the music drive the dance? BAS on the get-music.sh songs against three beat trackers.
check-musicality: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -r requirements-check.txt
	$(PY) -m tools.checks.check_musicality

# The default tracker (BeatNet) against madmom on every real song, and on click tracks.
check-beats: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -r requirements-check.txt
	$(PY) -m tools.checks.check_beat_tracker

# BeatNet's network, exported from its PyPI wheel to models/beat_tracker.onnx (needs torch).
beat-model: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	$(PY) -m tools.train.export_beat_model

clean:
	rm -rf build dist .pytest_cache .ruff_cache
