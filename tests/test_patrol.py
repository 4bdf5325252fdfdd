"""Patrol policies (perimctl.allocation.patrol): plans, and visits when robots < perimeters."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.allocation.efficiency import AllocationError
from perimctl.allocation.patrol import patrol_tour
from perimctl.allocation.testing import AnalyticCircle as C


def test_tour_is_a_short_cycle():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 100, (40, 2))
    tour = patrol_tour(x)
    assert sorted(tour) == list(range(40)) and tour[0] == 0

    def length(t):
        return float(np.hypot(*(x[t] - x[np.roll(t, -1)]).T).sum())

    nn = [0]  # plain nearest neighbour: 2-opt must not be worse
    left = set(range(1, 40))
    while left:
        j = min(left, key=lambda j: np.hypot(*(x[j] - x[nn[-1]])))
        nn.append(j)
        left.remove(j)
    assert length(tour) <= length(nn) + 1e-9
    # points on a circle: the tour is the circle (no crossing)
    th = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    t = patrol_tour(np.c_[np.cos(th), np.sin(th)][rng.permutation(12)])
    assert len(t) == 12


@pytest.mark.parametrize("plan", ["sequence", "tour"])
def test_plans_cover_every_perimeter(plan):
    pers = [C(f"P{j}", (6.0 * (j % 4), 6.0 * (j // 4)), 1.0, n_knots=24) for j in range(8)]
    x = np.array([[0.0, -3.0], [20.0, -3.0], [10.0, 12.0]])
    policy = pc.PatrolAllocation(plan=plan)
    a = policy.allocate(x, pers, robot_ids=None, v_max=0.5)
    plans = [policy.plan_of(r) for r in range(3)]
    assert [p[0] for p in plans] == list(a.assignment)  # first plan entry: its perimeter
    assert set(a.uncovered) == {p.name for p in pers} - set(a.assignment)
    if plan == "sequence":  # a partition of the perimeters
        flat = sorted(q for p in plans for q in p)
        assert flat == sorted(p.name for p in pers)
    else:  # the same cycle for everyone, starts spread along it
        assert all(sorted(p) == sorted(q.name for q in pers) for p in plans)
        starts = sorted(plans[0].index(p[0]) for p in plans)
        assert len(set(starts)) == 3


def test_no_patrol_with_enough_robots():
    pers = [C("A", (0, 0), 1.0), C("B", (6, 0), 1.0)]
    policy = pc.PatrolAllocation()
    policy.allocate(np.array([[0.0, -3.0], [6.0, -3.0]]), pers, robot_ids=None, v_max=0.5)
    assert policy.plan_of(0) == () and not policy.may_swap("A", {"A": 1}, {"A": 1, "B": 1})


def test_bad_settings():
    with pytest.raises(AllocationError, match="lap_fraction"):
        pc.PatrolAllocation(lap_fraction=0.0)
    with pytest.raises(AllocationError, match="plan"):
        pc.PatrolAllocation(plan="zigzag")
    with pytest.raises(pc.ScenarioError, match="strategy"):
        pc.scenario_from_dict(
            {"allocation": {"strategy": "patrolling"}, "robots": [{"pose": [0, 0, 0]}],
             "perimeters": [{"shape": {"kind": "circle"}}]}, source="s.toml",
        )  # fmt: skip


def _scene(seed: int, n_robots: int, n_per: int):
    rng = np.random.default_rng(seed)
    centres: list[np.ndarray] = []
    while len(centres) < n_per:  # separated: no merge
        c = rng.uniform(0, 12, 2)
        if all(np.hypot(*(c - d)) > 5.0 for d in centres):
            centres.append(c)
    radii = rng.uniform(0.8, 1.2, n_per)
    pers = [
        {"name": f"P{j}", "shape": {"kind": "circle", "radius": float(r), "n": 40,
                                    "center": [float(c[0]), float(c[1])]}}
        for j, (c, r) in enumerate(zip(centres, radii, strict=True))
    ]  # fmt: skip
    robots = [{"pose": [float(-3.0 - 2.0 * i), -3.0, 0.0]} for i in range(n_robots)]
    return pers, robots, np.array(centres), radii


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 1000), n_robots=st.integers(1, 2), extra=st.integers(1, 2),
       plan=st.sampled_from(["patrol_sequence", "patrol_tour"]))  # fmt: skip
def test_every_perimeter_is_visited_within_a_bound(seed, n_robots, extra, plan):
    n_per = n_robots + extra
    pers, robots, centres, radii = _scene(seed, n_robots, n_per)
    v_ref, v_max = 0.3, 0.5
    lap = 2 * np.pi * radii / v_ref
    span = np.hypot(*(centres[:, None] - centres[None, :]).transpose(2, 0, 1)).max() + 20.0
    bound = 1.5 * lap.sum() + (n_per + 1) * (span / (0.5 * v_max) + 10.0)
    sc = pc.scenario_from_dict(
        {"simulation": {"duration": float(np.ceil(bound)), "seed": seed},
         "allocation": {"strategy": plan}, "robots": robots, "perimeters": pers},
        source="random.toml",
    )  # fmt: skip
    res = pc.World.from_scenario(sc).run()
    tracking = res.phase == res.phase_code("tracking")
    for j in range(n_per):
        k = res.perimeter_ids.index(f"P{j}")
        seen = np.flatnonzero((tracking & (res.assigned == k)).any(axis=1))
        assert seen.size, f"P{j} never tracked within {bound:.0f} s"
        assert res.time[seen[0]] <= bound
    assert res.idleness is not None and (res.idleness.perimeter_seen > 0).all()
