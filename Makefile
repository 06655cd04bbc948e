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

# Flies every bundled shot on the autopilots' own firmware: ArduCopter SITL (SITL_DIR=path/to/ardupilot, with
# build/sitl/bin/arducopter) and/or PX4 SITL (PX4_DIR=path/to/PX4-Autopilot, with build/px4_sitl_offline/bin/px4
# or build/px4_sitl_default/bin/px4; run as root, for its network namespace). Without either it says how to get
# them (docs/autopilots.md). Not part of `make test`.
SITL_DIR ?=
SITL_ARGS ?= --wind
PX4_DIR ?=
PX4_ARGS ?=
sitl-test: $(STAMP)
	@if [ -z "$(SITL_DIR)$(PX4_DIR)" ]; then \
		echo "make sitl-test needs SITL_DIR=path/to/ardupilot (ArduCopter SITL) and/or PX4_DIR=path/to/PX4-Autopilot" \
			"(PX4 SITL): docs/autopilots.md says how to build each" >&2; exit 2; fi
	@rc=0; \
	if [ -n "$(SITL_DIR)" ]; then $(BIN)/python tests/sitl/flights.py --sitl-dir "$(SITL_DIR)" \
		--json out/sitl/flights.json $(SITL_ARGS) || rc=$$?; fi; \
	if [ -n "$(PX4_DIR)" ]; then $(BIN)/python tests/sitl/px4.py --px4-dir "$(PX4_DIR)" \
		--json out/px4/flights.json $(PX4_ARGS) || rc=$$?; fi; \
	exit $$rc

clean:
	rm -rf out .pytest_cache .ruff_cache .hypothesis
