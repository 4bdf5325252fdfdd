"""The seven Chapter 4 experiment scenarios: short runs and full-length claims."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf
from perimctl.figures.conventions import with_reading

KEYS = [s.key for s in pf.EXPERIMENTS]


@pytest.fixture(scope="module")
def short_runs():
    return {k: pf.run_experiment(pf.experiment_by_key(k), duration=6.0) for k in KEYS}


@pytest.mark.parametrize("key", KEYS)
def test_scenario_is_builtin_with_the_thesis_team(key):
    sc = pc.load_scenario(pf.experiment_by_key(key).scenario)
    assert sc.robot_names == ("red", "green", "blue", "black")
    assert tuple(r.colour for r in sc.robots) == ("red", "green", "blue", "black")
    np.testing.assert_allclose([sc.robot.v_max, sc.robot.w_max], [0.5, np.pi / 8], rtol=1e-12)
    assert (sc.perimeter.degree, sc.perimeter.n_calculated) == (20, 1000)
    assert sc.description.startswith(f"Experiment {key[-1]} (thesis Sec.")


@pytest.mark.parametrize("key", KEYS)
def test_short_run_respects_limits_and_never_collides(short_runs, key):
    res = short_runs[key]
    np.testing.assert_allclose(res.time[-1], 6.0, atol=1e-9)
    assert np.all(np.abs(res.commands[..., 0]) <= 0.5 * (1 + 1e-12))
    assert np.all(np.abs(res.commands[..., 1]) <= np.pi / 8 * (1 + 1e-12))
    assert res.interrobot_distance().min() >= 2 * res.robot_radius
    assert np.isfinite(res.poses).all()


@pytest.mark.parametrize("name", ["exp5_static_top", "exp6_static_bottom", "exp7_dynamic_multi"])
def test_large_perimeter_samples_are_the_documented_generator(name):
    large = next(p for p in pc.load_scenario(name).perimeters if p.name == "large")
    np.testing.assert_allclose(large.samples, pf.smooth_blob(n=160), atol=6e-5)


def test_experiments_1_and_3_share_their_initial_samples():
    a = pc.load_scenario("exp1_expanding").perimeters[0].samples
    b = pc.load_scenario("exp3_split").perimeters[0].samples
    np.testing.assert_array_equal(a, b)


def _final(res):
    return [res.assigned_id(len(res.time) - 1, r) for r in range(res.n_robots)]


def _run(key: str, reading: str | None = None) -> pc.SimulationResult:
    sc = pc.load_scenario(pf.experiment_by_key(key).scenario)
    if reading is not None:
        sc = with_reading(sc, reading)
    return pc.World.from_scenario(sc).run()


@pytest.mark.slow
def test_experiment_3_one_split_then_the_thesis_swaps_into_one_crowd():
    # Eq. 3.7 as printed (the pre-registered reading): C_e grows with N, so at their exit
    # points Green and Blue leave the left piece for the right one (the thesis's
    # direction) and nobody comes back: every robot ends on the right piece
    res = _run("exp3")
    splits = [e for e in res.events if e.kind == "split"]
    assert len(splits) == 1 and not [e for e in res.events if e.kind == "merge"]
    assert 15.0 <= splits[0].t <= 40.0
    assert [(w.robot, w.t > splits[0].t) for w in res.swaps] == [("green", True), ("blue", True)]
    assert len(set(_final(res))) == 1
    assert (res.phase[-1] == res.phase_code("tracking")).all()


@pytest.mark.slow
def test_experiment_3_per_robot_share_keeps_two_per_piece():
    res = _run("exp3", "divide")
    splits = [e for e in res.events if e.kind == "split"]
    assert res.swaps == ()
    assert sorted(_final(res).count(p) for p in splits[0].after) == [2, 2]


@pytest.mark.slow
def test_experiment_7_one_merge_one_split():
    res = _run("exp7")
    assert sorted(e.kind for e in res.events) == ["merge", "split"]
    cs = pf.coverage_series(res)
    # printed Eq. 3.7: the robots gather on the merged perimeter, the pieces uncovered
    assert cs.n_perimeters[-1] == 3 and cs.n_covered[-1] == 1
    assert res.interrobot_distance().min() >= 2 * res.robot_radius
    cs = pf.coverage_series(_run("exp7", "divide"))
    assert cs.n_perimeters[-1] == 3 and cs.n_covered[-1] == 3


@pytest.mark.slow
def test_experiment_5_allocation_then_the_swaps_of_printed_eq_3_7():
    res = _run("exp5")
    assert [(w.robot, w.before, w.after) for w in res.swaps] == [
        ("black", "circle", "large"), ("blue", "rough", "large")]  # fmt: skip
    assert set(_final(res)) == {"large"}
    final = dict(zip(res.robot_names, _final(_run("exp5", "divide")), strict=True))
    assert final["red"] == final["green"] == "large"
    assert {final["blue"], final["black"]} == {"rough", "circle"}
