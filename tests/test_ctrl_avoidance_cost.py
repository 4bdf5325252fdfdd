"""The CBF filter's cost (perimctl.figures.ctrl_avoidance_cost): a small measurement, a
dense baseline skipped for its memory, and bad arguments."""

from __future__ import annotations

import math

import pytest

from perimctl.errors import InputError
from perimctl.figures.ctrl_avoidance_cost import run_filter_cost


def test_filter_cost_small():
    cost = run_filter_cost(sizes=(16, 9), steps=2, world_robots=16, world_steps=4, warmup=1)
    df = cost.to_dataframe()
    assert df["robots"].tolist() == [9, 16] and (df["dense"] == "run").all()
    assert (df["max_command_difference"] < 1e-4).all() and (df["sparse_ms"] > 0).all()
    w = cost.world
    assert w["robots"] == 16 and w["stats"]["steps"] == 5 and math.isfinite(w["share"])
    assert "skipped" not in cost.markdown() and "share of the step" in cost.markdown()
    big = run_filter_cost(sizes=(2000,), steps=1, world_robots=None, dense_memory_gb=0.01)
    assert big.rows[0]["dense"].startswith("its constraint matrix needs")
    assert "skipped: its constraint matrix" in big.markdown()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: run_filter_cost(sizes=(1,)), r"^sizes: must be an integer in 2\.\.100000"),
        (lambda: run_filter_cost(sizes=()), r"^sizes: must name at least one team size$"),
        (lambda: run_filter_cost(steps=0), r"^steps: must be an integer in 1\.\.100000"),
        (lambda: run_filter_cost(world_robots=1), r"^world_robots: must be an integer"),
        (lambda: run_filter_cost(spacing=-6.0), r"^spacing: must be a finite number > 0"),
        (lambda: run_filter_cost(freeze_gc="yes"), r"^freeze_gc: must be True or False"),
    ],
)
def test_bad_arguments(call, match):
    with pytest.raises(InputError, match=match):
        call()
