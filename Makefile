# SPDX-License-Identifier: GPL-3.0-or-later
# `make demo` and `make test` each do their own setup on a fresh machine (Python 3.11 needed).

PYTHON ?= python3.11
VENV := .venv
VENV45 := .venv45
VENV42 := .venv42
BPY := 5.0.1
BPY45 := 4.5.17
BPY42 := 4.2.23
PY := $(VENV)/bin/python
PY45 := $(VENV45)/bin/python
PY42 := $(VENV42)/bin/python
EXT_TEST_DIR := build/ext-test

.PHONY: setup demo test lint format test-core test-blender extension extension-test models train eval bench check-musicality check-beats beat-model check-wheels clean

setup: $(VENV)/.installed $(VENV45)/.installed $(VENV42)/.installed

# The main environment: bpy 5.0.1 (real Blender as a module) and every package the core uses.
$(VENV)/.installed: requirements.txt requirements-dev.txt requirements-farm.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt -r requirements-dev.txt \
		-r requirements-farm.txt bpy==$(BPY)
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

test-core: $(VENV)/.installed
	$(PY) -m pytest -q tests/core tests/real_data

extension-test: $(VENV)/.installed
	$(PY) -m tools.build_extension --platforms linux-x64 --out $(EXT_TEST_DIR)

# The Blender tier: the built zip installed into bpy 5.0.1, 4.5 LTS and 4.2 LTS as a user installs it.
test-blender: setup extension-test
	PCDANCE_EXT_ZIP=$$(ls $(EXT_TEST_DIR)/pc_dance-*-linux_x64.zip) $(PY) -m pytest -q -p no:cacheprovider tests/blender
	PCDANCE_EXT_ZIP=$$(ls $(EXT_TEST_DIR)/pc_dance-*-linux_x64.zip) $(PY45) -m pytest -q -p no:cacheprovider tests/blender
	PCDANCE_EXT_ZIP=$$(ls $(EXT_TEST_DIR)/pc_dance-*-linux_x64.zip) $(PY42) -m pytest -q -p no:cacheprovider tests/blender

test: setup lint check-wheels test-core test-blender

# Every platform's wheel set resolves (pip's dry run, metadata only): the zips can be built.
check-wheels: $(VENV)/.installed
	$(PY) -m tools.build_extension --check-wheels

extension: $(VENV)/.installed
	$(PY) -m tools.build_extension --out dist

models: $(VENV)/.installed
	$(PY) -m tools.build_default_db

# Encoders: pairs from Dance with Melody (corrected clock, augmented copies, three splits), every
# variant (full, without triplet, without rhythm alignment, untrained floor) with 3 seeds into
# build/train, seed 0's full model shipped into models/, the model card with intervals over the test
# dances, the default database re-embedded, then the song-style classifier (its card reads the database).
train: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	$(PY) -m tools.paired_dataset
	$(PY) -m tools.train_seeds --ship
	$(PY) -m tools.write_model_card
	$(PY) -m tools.build_default_db
	$(PY) -m tools.fit_style_head

# The evaluation (issue: the paper's tables): every row runs on the held-out Dance with Melody
# dances; the encoder rows use build/train's 3 seeds (trained here when missing); writes
# reports/eval.md and figures.
eval: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	test -f build/pairs.npz || $(PY) -m tools.paired_dataset
	$(PY) -m tools.train_seeds --variants full no_triplet no_rhythm --missing-only
	$(PY) -m tools.evaluate --out reports

bench: $(VENV)/.installed
	$(PY) -m tools.bench

# Does the music drive the dance? BAS on the get-music.sh songs against three beat trackers.
check-musicality: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -r requirements-check.txt
	$(PY) -m tools.check_musicality

# The default tracker (BeatNet) against madmom on every real song, and on click tracks.
check-beats: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -r requirements-check.txt
	$(PY) -m tools.check_beat_tracker

# BeatNet's network, exported from its PyPI wheel to models/beat_tracker.onnx (needs torch).
beat-model: $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	$(PY) -m tools.export_beat_model

clean:
	rm -rf build dist .pytest_cache .ruff_cache
