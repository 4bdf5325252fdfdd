"""The clearance layer of mixed teams (FootprintAvoidance) with each model's dynamics.

A drone with a velocity lag keeps moving after its command drops, so the layer bounds
every robot's reach over the step from its model and states (``step_reach``) and keeps the
robots' coasting segments apart: the sum of two robots' radii holds at every step.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import tomllib
from importlib.resources import files

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.navigation.fleet import FootprintAvoidance

DT = 0.05


def _pair_distances(poses: np.ndarray) -> dict[tuple[int, int], float]:
    return {(i, j): float(np.hypot(*(poses[i, :2] - poses[j, :2])))
            for i, j in itertools.combinations(range(poses.shape[0]), 2)}  # fmt: skip


def _nominal(models, poses, goals):
    """Straight at the goal: a drone's velocity, a ground robot's pursuit ``(v, w)``."""
    cmd = np.zeros((len(models), 2))
    for k, m in enumerate(models):
        d = goals[k] - poses[k, :2]
        if isinstance(m, pc.Drone):
            cmd[k] = d * 10.0
        else:
            bearing = (math.atan2(d[1], d[0]) - poses[k, 2] + math.pi) % (2 * math.pi) - math.pi
            if isinstance(m, pc.Car):
                target = min(max(bearing, -m.steer_max), m.steer_max)
                cmd[k] = [m.v_max, 4.0 * (target - m.steering(1)[0])]
            else:
                cmd[k] = [m.v_max * max(math.cos(bearing), 0.0), 2.0 * bearing]
    return cmd


def _fly(models, radii, poses, goals, steps, *, margin=0.05):
    """Run the layer with the models' own steps; the smallest distance minus the radii."""
    fleet = pc.Fleet(models)
    fleet.reset()
    av = FootprintAvoidance(tuple(radii), fleet.kinds, margin=margin, vehicles=fleet)
    p = np.array(poses, dtype=float)
    worst = math.inf
    for _ in range(steps):
        cmd = fleet.saturate(_nominal(models, p, goals))
        cmd = av.adjust(p, cmd, goals, np.zeros(len(models), bool), DT)
        p = fleet.step(p, cmd, DT)
        fleet.commit()
        for (i, j), d in _pair_distances(p).items():
            worst = min(worst, d - radii[i] - radii[j])
    return worst


@pytest.mark.parametrize("lag", [0.281, 0.0])
def test_head_on_drones_keep_the_sum_of_radii(lag):
    """Two drones (0.25 m) fly head-on; one lags. Before the fix: 0.41 m apart with lag."""
    models = [pc.Drone(lag=lag), pc.Drone()]
    worst = _fly(models, (0.25, 0.25), [[-2.0, 0.0, 0.0], [2.0, 0.05, math.pi]],
                 np.array([[3.0, 0.0], [-3.0, 0.0]]), 240)  # fmt: skip
    assert worst >= 0.05 - 1e-9  # the margin too


def test_scenario_with_a_lagged_drone_keeps_the_clearance():
    """exp7_drones with red lagging 0.281 s (all at 0.5 m/s): red and black came 0.484 m
    apart near 139 s (sum of radii 0.5 m) before the layer used the velocity state."""
    doc = tomllib.loads(files("perimctl.sim").joinpath("scenarios/exp7_drones.toml").read_text())
    for i, r in enumerate(doc["robots"]):
        r.pop("v_max", None)
        r["lag"] = 0.281 if i == 0 else 0.0
    res = pc.World.from_scenario(pc.scenario_from_dict(doc, source="lagged_drones")).run()
    radii = [r["radius"] for r in doc["robots"]]
    for i, j in itertools.combinations(range(res.n_robots), 2):
        d = np.hypot(*(res.poses[:, i, :2] - res.poses[:, j, :2]).T)
        assert d.min() >= radii[i] + radii[j] - 1e-9, (i, j, d.min())


_MODEL = st.one_of(
    st.builds(lambda lag: pc.Drone(lag=lag), st.floats(0.0, 0.5)),
    st.builds(lambda lag: pc.Drone(v_max=0.8, lag=lag), st.floats(0.0, 0.5)),
    st.just("unicycle"),
    st.just("car"),
)


@settings(max_examples=25, deadline=None)
@given(
    first=st.floats(0.05, 0.5),
    others=st.lists(_MODEL, min_size=1, max_size=2),
    radii=st.lists(st.floats(0.15, 0.3), min_size=3, max_size=3),
    turn=st.floats(0.0, 2 * math.pi),
    jitter=st.floats(-0.3, 0.3),
)
def test_random_mixed_teams_on_crossing_courses_keep_clearance(first, others, radii, turn,
                                                               jitter):  # fmt: skip
    """Two or three robots (a lagged drone and random others) cross the centre of a circle
    of 2.5 m towards the antipodal point: every pair keeps the sum of its radii."""
    models = [pc.Drone(lag=first)] + [
        pc.Unicycle() if m == "unicycle" else pc.Car() if m == "car" else m for m in others
    ]
    n = len(models)
    ang = turn + 2 * math.pi * np.arange(n) / n + np.array([0.0, jitter, -jitter][:n])
    start = 2.5 * np.column_stack([np.cos(ang), np.sin(ang)])
    poses = np.column_stack([start, ang + math.pi])  # facing the centre
    goals = -1.2 * start  # beyond the antipodal point
    worst = _fly(models, radii[:n], poses, goals, 260)
    assert worst >= -1e-9


def test_two_lagged_drones_coming_to_rest_head_on_keep_the_clearance():
    """Two lagged drones meet head-on and come to rest 0.05 m beyond the sum of their
    radii; their short coasting segments then lie on one line. The segment test took that
    for a crossing (its parameters are ratios of rounding errors there), let both fly on
    and they came 0.016 m inside each other's footprint."""
    models = [pc.Drone(lag=1 / 3), pc.Drone(lag=0.31193424863111735)]
    radii = [0.18195315994454697, 0.24713791818128972]
    ang = 4.28125 + np.array([0.0, math.pi])
    start = 2.5 * np.column_stack([np.cos(ang), np.sin(ang)])
    poses = np.column_stack([start, ang + math.pi])
    assert _fly(models, radii, poses, -1.2 * start, 260) >= 0.05 - 1e-9


def _run_hash(models, radii, poses, goals, steps):
    fleet = pc.Fleet(models)
    fleet.reset()
    av = FootprintAvoidance(tuple(radii), fleet.kinds, margin=0.05, vehicles=fleet)
    p = np.array(poses, dtype=float)
    h = hashlib.sha256()
    for _ in range(steps):
        cmd = av.adjust(p, fleet.saturate(_nominal(models, p, goals)), goals,
                        np.zeros(len(models), bool), DT)  # fmt: skip
        p = fleet.step(p, cmd, DT)
        fleet.commit()
        h.update(cmd.tobytes() + p.tobytes())
    return h.hexdigest()[:16]


def test_lag_free_teams_are_unchanged():
    """Without lag the layer does what it did before it knew the models (the hash is the
    old layer's, from its velocity-is-the-command rule): lag-free drones, a car, a unicycle
    crossing."""
    models = [pc.Drone(), pc.Drone(v_max=0.8), pc.Car(), pc.Unicycle()]
    ang = 0.3 + np.pi / 2 * np.arange(4)
    start = 2.5 * np.column_stack([np.cos(ang), np.sin(ang)])
    poses = np.column_stack([start, ang + math.pi])
    digest = _run_hash(models, (0.25, 0.3, 0.25, 0.2), poses, -1.2 * start, 200)
    assert digest == "1695859e07e1373c"


def test_drone_reach_is_its_step():
    """``step_reach`` of a lagged drone is affine in the command factor and exact."""
    drone = pc.Drone(lag=0.3)
    p = np.zeros((2, 3))
    for _ in range(7):
        drone.step(p, np.array([[0.5, 0.1], [-0.2, 0.3]]), DT)
        drone.commit()
    c = np.array([[0.1, -0.4], [0.3, 0.0]])
    r = drone.step_reach(p, c, DT)
    for alpha in (0.0, 0.4, 1.0):
        new = drone.step(p, alpha * c, DT)
        np.testing.assert_allclose(new[:, :2], r.drift + alpha * r.rate * DT, atol=1e-15)
        u1 = drone._extra.pending
        np.testing.assert_allclose(u1 * drone.lag, r.hold + alpha * r.hold_rate, atol=1e-15)
    np.testing.assert_allclose(r.coast, drone.velocity(2) * drone.lag)


class _Boat:
    """A vehicle model that does not say how far it can go in a step."""

    input_names = ("u1", "u2")
    v_max = 0.5
    kind = "boat"

    def saturate(self, commands):
        return np.asarray(commands, dtype=float)

    def step(self, poses, commands, dt):
        return np.asarray(poses, dtype=float)


def test_a_model_without_reach_is_refused():
    fleet = pc.Fleet([pc.Drone(), _Boat()])
    with pytest.raises(pc.InputError, match=r"^avoidance: robot 1 \(boat\): _Boat has no "
                                            r"step_reach\(poses, commands, dt\)"):  # fmt: skip
        FootprintAvoidance((0.2, 0.2), fleet.kinds, vehicles=fleet)
    with pytest.raises(
        pc.InputError, match=r"^avoidance: robot 0 \(boat\): no vehicle model to bound its motion$"
    ):
        FootprintAvoidance((0.2,), ("boat",))
