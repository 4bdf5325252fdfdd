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

.PHONY: all venv test test-fast lint figures animations bench docs clean

all: test

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,bench,study,ros,docs]'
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

# the API reference and user guide; tests/test_docs.py runs the same build with -W
docs: $(STAMP)
	$(PY) -m sphinx -b html -W --keep-going docs docs/_build/html

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis docs/_build
