"""No avoidance deadlock in the documented parameter ranges: the right-hand rule.

A cluster of robots starting close together outside one circle must untangle: every
robot with a task keeps moving, none comes closer than twice the radius, nothing is
NaN -- for every setting in the avoidance's documented deadlock-free ranges
(``repel_speed`` in [0.05, 0.5] m/s, ``turn_gain`` in [0.5, 5]: the repulsion and the
turn are what separate a jammed cluster; ``slow_speed`` > 0 is enforced). Without the
right-hand rule (``unblock = false``) a cluster with ``keep_right`` near its upper bound
(the repulsion almost tangential) stays pressed together at the clearance: the rule is
what removes the deadlock.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import perimctl as pc


def _cluster(seed: int, n_robots: int, spread: float = 1.2) -> list[dict]:
    rng = np.random.default_rng(seed)
    pts: list[np.ndarray] = []
    while len(pts) < n_robots:
        q = rng.uniform(-spread, spread, 2) + np.array([0.0, -6.0])
        if all(np.hypot(*(q - p)) > 0.5 for p in pts):
            pts.append(q)
    return [{"pose": [float(x), float(y), float(rng.uniform(-3, 3))]} for x, y in pts]


def _run(robots: list[dict], avoidance: dict, duration: float = 80.0) -> pc.SimulationResult:
    doc = {
        "simulation": {"duration": duration},
        "robots": robots,
        "navigation": {"avoidance": avoidance},
        "perimeters": [{"shape": {"kind": "circle", "radius": 3.0, "n": 60}}],
    }
    return pc.World.from_scenario(pc.scenario_from_dict(doc, source="cluster.toml")).run()


def _stalled(res: pc.SimulationResult, *, slow_speed: float = 0.05, window: float = 20.0) -> int:
    """Robots with a task that moved (almost) nothing during the last ``window`` seconds.

    "Almost nothing": less than a quarter of what a robot yielding at ``slow_speed``
    covers (and at most 0.2 m), so that a robot still yielding does not count.
    """
    k = round(window / res.dt)
    path = np.linalg.norm(np.diff(res.poses[-1 - k :, :, :2], axis=0), axis=2).sum(axis=0)
    active = res.phase[-1] != res.phase_names.index("idle")
    return int(((path < min(0.2, 0.25 * slow_speed * window)) & active).sum())


def test_the_cluster_deadlocks_without_the_rule_and_not_with_it():
    robots = _cluster(2, 6)  # a cluster that deadlocks at keep_right = 1.5 without the rule
    stuck = _run(robots, {"keep_right": 1.5, "unblock": False})
    assert _stalled(stuck) >= 3
    free = _run(robots, {"keep_right": 1.5})
    assert _stalled(free) == 0
    assert free.interrobot_distance().min() >= 2 * free.robot_radius


def test_a_yielding_robot_must_keep_moving():
    with pytest.raises(pc.InputError, match=r"avoidance\.slow_speed: must be a finite number > 0"):
        pc.AvoidanceConfig(slow_speed=0.0)


@settings(max_examples=8, deadline=None)
@example(  # keep_right next to its bound: the repulsion almost tangential
    seed=2, n_robots=6, keep_right=1.55, repel_speed=0.25, turn_gain=3.0, slow_speed=0.05,
    priority=True, closing_only=True, yield_rule="larger",
)  # fmt: skip
@given(
    seed=st.integers(0, 2**16),
    n_robots=st.integers(2, 6),
    keep_right=st.floats(0.0, math.pi / 2 - 0.02),
    repel_speed=st.floats(0.05, 0.5),  # the documented deadlock-free range
    turn_gain=st.floats(0.5, 5.0),
    slow_speed=st.floats(0.01, 0.2),  # > 0 (0 is refused: a robot yielding at 0 stands)
    priority=st.booleans(),
    closing_only=st.booleans(),
    yield_rule=st.sampled_from(["larger", "smaller"]),
)
def test_random_clusters_untangle_within_the_documented_ranges(
    seed,
    n_robots,
    keep_right,
    repel_speed,
    turn_gain,
    slow_speed,
    priority,
    closing_only,
    yield_rule,
):
    av = {
        "keep_right": keep_right,
        "repel_speed": repel_speed,
        "turn_gain": turn_gain,
        "slow_speed": slow_speed,
        "priority": priority,
        "closing_only": closing_only,
        "yield_rule": yield_rule,
    }
    res = _run(_cluster(seed, n_robots), av)
    assert np.isfinite(res.poses).all() and np.isfinite(res.commands).all()
    assert res.interrobot_distance().min() >= 2 * res.robot_radius
    assert np.abs(res.commands[:, :, 0]).max() <= res.v_max + 1e-12
    assert _stalled(res, slow_speed=slow_speed) == 0
