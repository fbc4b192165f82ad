# make sim    the main job: the default scene on the Verilator backend; results in build/sim/
# make test   the whole test suite
# make bench  speed, results in docs/benchmarks.md
# make synth  synthesis for every target, form and formats point; results in docs/
# make pictures  the airfield drawn by the hardware (Verilator), for the README: docs/airfield.png
# Each target creates .venv and installs the project into it when missing or stale.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: sim test bench synth clean fuzz pictures

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,synth]'
	touch $@

sim: $(STAMP)
	$(BIN)/cpproc sim --backend verilator --out build/sim

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

# The property tests with ten times CI's examples, new ones on every run.
fuzz: $(STAMP)
	HYPOTHESIS_PROFILE=explore $(BIN)/python -m pytest -n 2 -q -m hypothesis

bench: $(STAMP)
	$(BIN)/python -m sim.reports.bench --out docs/benchmarks.md

synth: $(STAMP)
	$(BIN)/python -m sim.fpga.sweep --out build/synth --docs docs

pictures: $(STAMP)
	$(BIN)/cpproc sim scenes/airfield.toml --backend verilator --out build/airfield
	cp build/airfield/frame.png docs/airfield.png

clean:
	rm -rf build
