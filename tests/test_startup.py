"""The perimctl command's start-up (perimctl._startup): one BLAS thread unless told otherwise."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from perimctl._startup import SERIAL_BLAS, blas_defaults

ROOT = Path(__file__).parents[1]


def test_defaults_only_what_is_unset_and_only_before_numpy():
    assert blas_defaults({}, set()) == dict.fromkeys(SERIAL_BLAS, "1")
    assert blas_defaults({"OPENBLAS_NUM_THREADS": "8"}, set()) == {"MKL_NUM_THREADS": "1"}
    assert blas_defaults({}, {"numpy"}) == {}  # too late: BLAS has read them


def _log(tmp_path, name, **env):
    """poses and references of ``perimctl simulate exp3_split`` past its split (27.25 s)."""
    e = {k: v for k, v in os.environ.items() if k not in (*SERIAL_BLAS, "OMP_NUM_THREADS")}
    e.update(env, PYTHONPATH=str(ROOT))
    out = tmp_path / name
    cmd = [sys.executable, "-m", "perimctl", "simulate", "exp3_split", "--duration", "29",
           "--out", str(out)]  # fmt: skip
    subprocess.run(cmd, env=e, check=True, capture_output=True, cwd=tmp_path)
    with np.load(out / "log.npz") as z:
        return z["poses"], z["references"]


@pytest.mark.slow
def test_the_command_runs_bit_identical_with_the_blas_threads_unset(tmp_path):
    unset = _log(tmp_path, "unset")
    one = _log(tmp_path, "one", OPENBLAS_NUM_THREADS="1")
    for a, b in zip(unset, one, strict=True):
        np.testing.assert_array_equal(a, b)
    if (os.cpu_count() or 1) >= 2:  # the cause: a threaded LAPACK rounds the split's refit
        two = _log(tmp_path, "two", OPENBLAS_NUM_THREADS="2")
        assert not np.array_equal(two[0], one[0])
