"""The benchmark scene: team size, perimeter count, valid starts, the dynamic kinds."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
from perimctl.sim.scenario.grid import grid_scenario


@pytest.mark.parametrize("n", [1, 4, 16, 256])
def test_grid_scenario_scales_perimeters_with_the_team(n):
    sc = grid_scenario(n, duration=2.0)
    n_per = max(1, round(0.75 * n))
    assert len(sc.robots) == n and len(sc.perimeters) == n_per
    starts = sc.start_poses[:, :2]
    d = np.hypot(*(starts[:, None] - starts[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 2 * sc.robot.radius  # valid start poses
    assert {p.motion[0].kind if isinstance(p.motion, tuple) else p.motion.kind
            for p in sc.perimeters} <= {"random_walk", "noise", "radial"}  # fmt: skip


def test_grid_scenario_rejects_a_bad_team_size():
    with pytest.raises(pc.InputError, match="n_robots"):
        grid_scenario(0, duration=1.0)


def test_grid_scenario_is_the_package_level_function():
    assert pc.grid_scenario is grid_scenario


@pytest.mark.parametrize("n", [3, 7])
def test_grid_scene_layout(n):
    """Perimeter j sits at (10 (j mod cols), 10 (j div cols)); robot i 4 m below perimeter i."""
    sc = grid_scenario(n, duration=1.0, seed=5)
    n_per = len(sc.perimeters)
    cols = int(np.ceil(np.sqrt(n_per)))
    for j, p in enumerate(sc.perimeters):
        centre = np.array([10.0 * (j % cols), 10.0 * (j // cols)])
        assert_close = np.abs(p.samples.mean(axis=0) - centre).max()
        assert assert_close < 0.3, (j, assert_close)
    for i in range(min(n, n_per)):
        x, y = sc.start_poses[i, :2]
        c = sc.perimeters[i].samples.mean(axis=0)
        assert abs(x - c[0]) < 0.3 and abs(y - (c[1] - 4.0)) < 0.3
    assert sc.simulation.seed == 5 and sc.simulation.dt == pc.SimulationSettings().dt
    assert sc.format == "perimctl-scenario/1"


def test_a_static_grid_has_the_same_shapes_and_no_motion():
    dyn, static = grid_scenario(8, duration=2.0), grid_scenario(8, duration=2.0, dynamic=False)
    assert [p.shape for p in dyn.perimeters] == [p.shape for p in static.perimeters]
    res = pc.World.from_scenario(static).run()
    first, last = res.snapshots[0].samples, res.snapshots[-1].samples
    assert all(np.array_equal(first[k], last[k]) for k in first)
    moved = pc.World.from_scenario(dyn).run().snapshots
    assert any(not np.array_equal(moved[0].samples[k], moved[-1].samples[k]) for k in first)
