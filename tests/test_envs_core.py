"""Decision points and command bounds of the environments' core (perimctl.envs._core)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import perimctl as pc
from perimctl.envs import PerimeterParallelEnv
from perimctl.envs._core import command_bounds


def _steps(env):
    """(t, infos) at the end of every step of one episode (action 0)."""
    env.reset()
    out = []
    while env.agents:
        _obs, _, _, _, infos = env.step({a: 0 for a in env.agents})
        out.append((infos[env.possible_agents[0]]["t"], infos))
    return out


def test_without_events_the_interval_sets_the_decisions():
    env = PerimeterParallelEnv("single_circle", level="task", duration=45.0, decision_interval=10.0)
    times = [t for t, _ in _steps(env)]
    assert times == [10.0, 20.0, 30.0, 40.0, 45.0]


def test_a_split_is_a_decision_point_for_every_robot():
    env = PerimeterParallelEnv("split_demo", level="task", decision_interval=None)
    split = [e.t for e in pc.World.from_scenario(pc.load_scenario("split_demo")).run().events]
    ends = _steps(env)
    at = [(t, inf) for t, inf in ends if any(abs(t - s) < 1e-9 for s in split)]
    assert at, f"no step ended at the split times {split}"
    assert all(v["decision"] for v in at[0][1].values())


def test_a_lap_is_a_decision_point():
    """One robot on a static circle: the first decision after the start is a whole lap."""
    sc = pc.load_scenario("single_circle")
    env = PerimeterParallelEnv(sc, level="task", decision_interval=None)
    t_lap = _steps(env)[0][0]
    res = env.world.result()
    tracking = np.flatnonzero(res.phase[:, 0] == 2)
    t0 = res.time[tracking[0]]
    length = env.world.perimeters.perimeters["circle"].length
    assert_allclose(t_lap - t0, length / sc.tracker_config().speed, rtol=0.03)


def test_exit_points_are_decision_points_of_the_robot_there():
    from perimctl.figures.conventions import with_reading

    # (the per-robot share of Eq. 3.7: exit points are met without a swap to follow)
    scene = with_reading(pc.load_scenario("exp7_dynamic_multi"), "divide")
    env = PerimeterParallelEnv(scene, level="task", duration=120.0,
                               decision_interval=None)  # fmt: skip
    env.reset()
    checked = 0
    while env.agents:
        _obs, _, _, _, infos = env.step({a: 0 for a in env.agents})
        s = env.core.state
        who = [i for i, a in enumerate(env.possible_agents) if infos[a]["decision"]]
        if not env.agents or s.events or len(who) == len(env.possible_agents):
            continue
        exits = pc.exit_points(list(s.perimeters.values()))
        for i in who:  # a lone decision: an exit point, or a lap (a lap takes > 60 s here)
            per = s.perimeters[s.assignment[i]]
            kp = per.knot_params
            j = int((np.searchsorted(kp, s.params[i] % 1.0, side="right") - 1) % kp.size)
            assert exits.is_exit(per.name, j), (s.t, env.possible_agents[i])
            checked += 1
    assert checked >= 3


@pytest.mark.parametrize(
    ("name", "lo", "hi"),
    [
        ("single_circle", [-0.5, -np.pi / 8], [0.5, np.pi / 8]),
        ("exp7_drones", [-0.5, -0.5], [0.5, 0.5]),
    ],
)
def test_command_bounds_are_the_vehicle_limits(name, lo, hi):
    w = pc.World.from_scenario(pc.load_scenario(name))
    low, high = command_bounds(w.team.vehicle, w.team.size)
    assert_allclose(low, np.tile(lo, (w.team.size, 1)), atol=1e-12)
    assert_allclose(high, np.tile(hi, (w.team.size, 1)), atol=1e-12)


def test_command_bounds_of_a_mixed_team_are_per_robot():
    """Against each robot's recorded limits: drones +-v_max on both axes, a car's speed
    forward only and its steering rate, a unicycle's v_max and w_max."""
    sc = pc.load_scenario("exp7_mixed")
    w = pc.World.from_scenario(sc)
    low, high = command_bounds(w.team.vehicle, w.team.size)
    kinds = set()
    for i, r in enumerate(sc.robots):
        v = r.vehicle(sc.robot)
        m = {"model": v.kind, "limits": v.limits()}
        kinds.add(v.kind)
        lim = m["limits"]
        if m["model"] == "drone":
            want = ([-lim["v_max"]] * 2, [lim["v_max"]] * 2)
        elif m["model"] == "car":
            want = ([0.0, -lim["steer_rate_max"]], [lim["v_max"], lim["steer_rate_max"]])
        else:
            want = ([-lim["v_max"], -lim["w_max"]], [lim["v_max"], lim["w_max"]])
        assert_allclose([low[i], high[i]], want, atol=1e-12, err_msg=m["model"])
    assert kinds == {"drone", "car", "unicycle"}


def test_a_control_action_is_scaled_to_the_limits():
    env = PerimeterParallelEnv("single_circle", level="control", duration=1.0)
    env.reset()
    env.step({"red": [0.5, -1.0]})  # 75 % of the speed range from -v_max, full right turn
    assert_array_equal(env.core.state.commands[0].round(12), np.round([0.25, -np.pi / 8], 12))
