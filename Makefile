# Quick start on a fresh machine (Python 3.11+ and make): `make demo`, then `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: setup demo test adversarial lint bench images sitl-test clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/wyfiwyg plan shots/*.yaml --out-dir out/plans

# pytest-xdist workers: more than the cores, as the simulated flights still wait on their sockets. Each
# test file runs whole in one worker: its module fixtures are made once, the documented commands run in order.
TEST_WORKERS ?= 4
test: $(STAMP)
	$(BIN)/python -m ruff check wyfiwyg_cli tests bench
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

# Hostile input with many more hypothesis examples than `make test` draws (minutes; nightly).
adversarial: $(STAMP)
	WYFIWYG_ADVERSARIAL_PROFILE=nightly $(BIN)/python -m pytest tests/e2e/test_adversarial*.py -p no:randomly

lint: $(STAMP)
	$(BIN)/python -m ruff check wyfiwyg_cli tests bench

bench: $(STAMP)
	$(BIN)/python bench/bench.py

# The README's pictures (docs/images) and the figures they show, from fresh plans of shots/reveal.yaml and hillside.yaml.
images: $(STAMP)
	$(BIN)/python docs/make_images.py

# Flies every bundled shot on ArduPilot's own firmware: needs a built SITL (SITL_DIR=path/to/ardupilot,
# with build/sitl/bin/arducopter); without one it says how to get one. Not part of `make test`.
SITL_DIR ?=
SITL_ARGS ?= --wind
sitl-test: $(STAMP)
	$(BIN)/python tests/sitl/flights.py --sitl-dir "$(SITL_DIR)" --json out/sitl/flights.json $(SITL_ARGS)

clean:
	rm -rf out .pytest_cache .ruff_cache .hypothesis
