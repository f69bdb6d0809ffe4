# One-command set-up: both targets create .venv on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# the native kernels (sixdof_id/kernels/csrc) are compiled by the install: a change to
# them reinstalls
NATIVE_SRC := setup.py sixdof_id/kernels/source_hash.py $(wildcard sixdof_id/kernels/csrc/*)

$(VENV)/.installed: $(BIN)/python pyproject.toml $(NATIVE_SRC)
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: $(BIN)/python pyproject.toml $(NATIVE_SRC)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

demo: $(VENV)/.installed
	$(BIN)/sixdof-id info configs/paper_robot.yaml
	$(BIN)/sixdof-id solve configs/paper_robot.yaml data/paper_motion.csv --time 1.2 --method paper

lint: $(VENV)/.installed-test
	$(BIN)/ruff check sixdof_id tests benchmarks
	$(BIN)/ruff format --check sixdof_id tests benchmarks

# JOBS test processes (pytest-xdist, one file per process at a time): the suite on both
# cores of the reference machine, the compiled kernels' first compile beside the rest
JOBS ?= 2

test: $(VENV)/.installed-test lint
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n $(JOBS) --dist loadfile

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info sixdof_id/kernels/_native*.so
