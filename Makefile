# One-command entry points. Each target builds .venv on first use, from the committed lock.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

# uv installs the environment from uv.lock. It is pinned and bootstrapped with pip into a
# folder of its own (.uv/), so a fresh machine needs nothing but Python; uv must not live in
# .venv, since an exact sync removes what the lock does not name.
UV_VERSION := 0.13.15
UV_HOME    := .uv
UV         := $(UV_HOME)/bin/uv
# never fetch a Python build: use the interpreter this machine has
export UV_PYTHON_DOWNLOADS := never

# Tiny dense solves (spline refits, 3x3 eigenproblems) are slower with threaded BLAS on a
# shared 2-core machine: 0.2 ms single-threaded vs 7-74 ms threaded under load (measured).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

LATEST     := .venv-latest
EXTRAS     := $(shell $(PYTHON) -c "import tomllib; print(','.join(tomllib.load(open('pyproject.toml','rb'))['project']['optional-dependencies']))")

.PHONY: all venv test test-fast test-latest lint lock warmup figures controllers animations bench docs clean

all: test

$(UV):
	$(PYTHON) -m venv $(UV_HOME)
	$(UV_HOME)/bin/python -m pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)

# every extra of pyproject.toml, each package at the version uv.lock names; then the notebooks'
# kernel, and every compiled kernel of the simulator (so the first simulation runs warm)
$(STAMP): pyproject.toml uv.lock | $(UV)
	$(UV) sync --frozen --all-extras --python $(PYTHON)
	$(PY) -m ipykernel install --sys-prefix --name python3 >/dev/null
	$(PY) -m perimctl warmup
	@touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m ruff check .
	$(PY) -m mypy
	MPLBACKEND=Agg $(PY) -m pytest -n auto perimctl tests

test-fast: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest perimctl tests -m "not slow" -x -q

# the newest release of every dependency that pyproject.toml admits (no lock): catches an
# upstream break before `make lock` takes it in
test-latest:
	@test -x $(LATEST)/bin/python || $(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet --upgrade --upgrade-strategy eager -e '.[$(EXTRAS)]'
	$(LATEST)/bin/python -m ipykernel install --sys-prefix --name python3 >/dev/null
	MPLBACKEND=Agg $(LATEST)/bin/python -m ruff check .
	$(LATEST)/bin/python -m mypy
	PERIMCTL_UNLOCKED=1 MPLBACKEND=Agg $(LATEST)/bin/python -m pytest -n auto perimctl tests

# refresh uv.lock: the newest versions pyproject.toml admits (commit it with the change)
lock: | $(UV)
	$(UV) lock --upgrade --python $(PYTHON)

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy

warmup: $(STAMP)
	$(PY) -m perimctl warmup

figures: $(STAMP)
	MPLBACKEND=Agg $(PY) -m perimctl.figures

# the controllers study (report/CONTROLLERS.md): about half an hour of one core, so not in figures
controllers: $(STAMP)
	MPLBACKEND=Agg $(PY) -m perimctl.figures --only controllers

animations: $(STAMP)
	MPLBACKEND=Agg $(PY) -m perimctl.figures --animations

bench: $(STAMP)
	$(PY) analysis/bench_interpolation.py

# the user guide, the examples gallery (sphinx-gallery runs examples/*.py into the generated
# docs/auto_examples/) and the API reference; tests/test_docs.py runs the same build with -W
docs: $(STAMP)
	$(PY) -m sphinx -b html -W --keep-going docs docs/_build/html

clean:
	rm -rf $(VENV) $(LATEST) $(UV_HOME) .pytest_cache .ruff_cache .hypothesis docs/_build
