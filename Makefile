# make sim    run the main job on the built-in default scene, results in build/sim/
# make test   run the whole test suite
# make bench  measure speed, results in docs/benchmarks.md
# Each target creates .venv and installs the project into it when missing or stale.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: sim test bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

sim: $(STAMP)
	$(BIN)/cpproc golden --model fixed --out build/sim/frame.npz --png build/sim/frame.png

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

bench: $(STAMP)
	$(BIN)/python -m sim.bench --out docs/benchmarks.md

clean:
	rm -rf build
