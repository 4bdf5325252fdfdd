# One-command entry points. Each target builds .venv on first use.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

# Tiny dense solves (spline refits, 3x3 eigenproblems) are slower with threaded BLAS on a
# shared 2-core machine: 0.2 ms single-threaded vs 7-74 ms threaded under load (measured).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

.PHONY: all venv test test-fast lint figures animations bench clean

all: test

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,bench,study]'
	$(PY) -m ipykernel install --sys-prefix --name python3 >/dev/null
	@touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m ruff check .
	$(PY) -m mypy
	MPLBACKEND=Agg $(PY) -m pytest perimctl tests

test-fast: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest perimctl tests -m "not slow" -x -q

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy

figures: $(STAMP)
	MPLBACKEND=Agg $(PY) -m perimctl.figures

animations: $(STAMP)
	MPLBACKEND=Agg $(PY) -m perimctl.figures --animations

bench: $(STAMP)
	$(PY) analysis/bench_interpolation.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
