"""Every script in ``examples/`` runs, measures its claim and passes it (each exits non-zero
when its own check fails), and writes its figure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parents[1] / "examples").glob("[0-9]*.py"))


def test_there_are_examples_of_every_part():
    names = " ".join(p.stem for p in EXAMPLES)
    for part in ("scenario", "step", "controller", "vehicle", "motion", "allocation", "transit",
                 "learning"):
        assert part in names


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_and_its_check_holds(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, str(script), str(tmp_path)],
        capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    assert "ok: " in out.stdout and "FAILED" not in out.stdout
    pngs = list(tmp_path.glob("*.png"))
    if "plt" in script.read_text() or ".plot()" in script.read_text():
        assert pngs and all(p.stat().st_size > 1000 for p in pngs)
