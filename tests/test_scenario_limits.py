"""Resource limits: the memory of a run is estimated from the scenario and checked first."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
from perimctl.sim.scenario.limits import LOG_BYTES_PER_ROBOT_STEP, check_run, estimate_run


def test_the_estimate_counts_what_the_engine_allocates():
    sc = pc.load_scenario("exp3_split")
    est = estimate_run(sc)
    steps = sc.simulation.duration / sc.simulation.dt
    assert est.steps == pytest.approx(steps)
    assert est.log_bytes == pytest.approx(2 * (steps + 1) * (4 * LOG_BYTES_PER_ROBOT_STEP + 10))
    eng_bytes = 8 * (3 + 2 + 5 + 3) + 2 + 1  # pose, cmd, ref, err (float64), asg int16, phase int8
    assert LOG_BYTES_PER_ROBOT_STEP == eng_bytes
    res = pc.World.from_scenario(sc.with_overrides(duration=2.0)).run()
    per_step = sum(a.nbytes for a in (res.poses, res.commands, res.references, res.errors,
                                      res.assigned, res.phase)) / len(res.time)  # fmt: skip
    assert per_step <= 4 * LOG_BYTES_PER_ROBOT_STEP + 1e-9  # the estimate bounds the log


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"simulation": {"duration": 1e9, "dt": 1e-3}}, "simulation.duration"),
        ({"simulation": {"dt": 1e-300}}, "simulation.duration"),
        ({"simulation": {"dt": 5e-324}}, "simulation.duration"),
        (
            {
                "simulation": {"duration": 1e7, "snapshot_interval": 1.0, "dt": 1.0},
                "perimeter": {"update_interval": 1.0},
            },
            "simulation.snapshot_interval",
        ),
    ],
)
def test_runs_that_cannot_fit_are_refused_with_the_numbers(overrides, key):
    doc = {
        "robots": [{"pose": [0.0, -4.0, 0.0]}],
        "perimeters": [{"shape": {"kind": "circle", "radius": 2.0, "n": 40}}],
        **overrides,
    }
    with pytest.raises(
        pc.ScenarioError,
        match=rf"^x\.toml: {key}: a run needs .* memory \(.* x .*\), more than the .* available; ",
    ):
        pc.scenario_from_dict(doc, source="x.toml")


def test_the_limit_is_this_machines_memory_and_overrides_are_checked():
    sc = pc.load_scenario("single_circle")
    assert check_run(sc).total_bytes < 1e8
    with pytest.raises(pc.ScenarioError, match=r"simulation\.duration: a run needs about"):
        check_run(sc, available=10**5)
    check_run(sc, available=None)  # no limit
    with pytest.raises(pc.ScenarioError, match=r"--duration|simulation\.duration"):
        sc.with_overrides(duration=1e9)
    assert np.isfinite(estimate_run(sc).total_bytes)
