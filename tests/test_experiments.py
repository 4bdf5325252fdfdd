"""The seven Chapter 4 experiment scenarios: short runs and full-length claims."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf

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


@pytest.mark.slow
def test_experiment_3_one_split_then_two_robots_per_piece():
    res = pf.run_experiment(pf.experiment_by_key("exp3"))
    splits = [e for e in res.events if e.kind == "split"]
    assert len(splits) == 1 and not [e for e in res.events if e.kind == "merge"]
    assert 15.0 <= splits[0].t <= 40.0
    final = _final(res)
    assert sorted(final.count(p) for p in splits[0].after) == [2, 2]
    assert (res.phase[-1] == res.phase_code("tracking")).all()


@pytest.mark.slow
def test_experiment_7_one_merge_one_split_everything_covered_at_the_end():
    res = pf.run_experiment(pf.experiment_by_key("exp7"))
    kinds = sorted(e.kind for e in res.events)
    assert kinds == ["merge", "split"]
    cs = pf.coverage_series(res)
    assert cs.n_perimeters[-1] == 3 and cs.n_covered[-1] == 3
    assert res.interrobot_distance().min() >= 2 * res.robot_radius


@pytest.mark.slow
def test_experiment_5_red_and_green_share_the_largest_perimeter():
    res = pf.run_experiment(pf.experiment_by_key("exp5"))
    final = dict(zip(res.robot_names, _final(res), strict=True))
    assert final["red"] == final["green"] == "large"
    assert {final["blue"], final["black"]} == {"rough", "circle"}
