"""Drone and car vehicles, mixed teams (Fleet) and their parts in the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

import perimctl as pc


def _circle_world(team, **kw):
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    hz = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    return pc.World(hz, team, dt=0.05, **kw)


@pytest.fixture(scope="module")
def mixed_run():
    team = pc.Team.mixed(
        [[6.0, 0.0, 0.0], [-6.0, 0.0, 0.0], [0.0, 6.0, 0.0], [0.0, -6.0, 1.0]],
        [pc.Unicycle(), pc.Drone(v_max=0.8), pc.Car(), pc.Drone(lag=0.2)],
        radii=(0.2, 0.3, 0.25, 0.3),
    )
    world = _circle_world(team)
    return world, world.run(duration=30.0)


def test_mixed_team_tracks_and_reports_models(mixed_run):
    world, res = mixed_run
    assert not world.plan.fused
    s = res.summary()
    assert [r["model"] for r in s["robots"]] == ["unicycle", "drone", "car", "drone"]
    assert s["robots"][1]["limits"] == {"v_max": 0.8, "lag": 0.0}
    assert s["robots"][2]["limits"]["steer_max"] == 0.6
    assert [r["radius"] for r in s["robots"]] == [0.2, 0.3, 0.25, 0.3]
    for r in s["robots"]:
        assert r["time_to_converge"] is not None and r["rms_tracking_error"] < 0.06
    assert (res.phase[-1] == res.phase_code("tracking")).all()


def test_limits_are_never_exceeded(mixed_run):
    world, res = mixed_run
    c = res.commands
    assert np.all(np.abs(c[:, 0, 0]) <= 0.5 + 1e-12)  # unicycle
    assert np.all(np.abs(c[:, 0, 1]) <= math.pi / 8 + 1e-12)
    assert np.all(np.hypot(c[:, 1, 0], c[:, 1, 1]) <= 0.8 + 1e-12)  # drone
    assert np.all(np.hypot(c[:, 3, 0], c[:, 3, 1]) <= 0.5 + 1e-12)
    assert np.all((c[:, 2, 0] >= 0) & (c[:, 2, 0] <= 0.5 + 1e-12))  # car: forward only
    assert np.all(np.abs(c[:, 2, 1]) <= 1.5 + 1e-12)
    step = np.hypot(*np.diff(res.poses[:, :, :2], axis=0).transpose(2, 0, 1))
    speeds = np.array([0.5, 0.8, 0.5, 0.5])
    assert np.all(step <= speeds * res.dt + 1e-9)
    # the car's steering angle (its own state): turning rate v tan(delta) / L within limits
    car = world.team.vehicle.vehicles[2]
    dth = np.abs(np.angle(np.exp(1j * np.diff(res.poses[:, 2, 2]))))
    bound = 0.5 * math.tan(car.steer_max) / car.wheelbase * res.dt
    assert np.all(dth <= bound + 1e-9)
    assert np.all(np.abs(car.steering(1)) <= car.steer_max)


def test_footprints_are_kept():
    """Head-on on one circle (as collision_course): a drone and a car (no turn on the spot)."""
    per = pc.Perimeter(pc.circle(n=40, radius=2.0), name="C", degree=5)
    hz = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    team = pc.Team.mixed([[2.0, -0.6, math.pi / 2], [2.0, 0.6, -math.pi / 2]],
                         [pc.Drone(), pc.Car()], radii=(0.3, 0.25))  # fmt: skip
    res = pc.World(hz, team, dt=0.05).run(duration=12.0)
    assert res.interrobot_distance().min() >= 0.55 - 1e-9
    off = pc.World(hz, team, dt=0.05, avoidance=None).run(duration=12.0)
    assert off.interrobot_distance().min() < 0.55  # the layer is what keeps them apart


def test_footprint_layer_one_step():
    av = pc.FootprintAvoidance((0.3, 0.2), ("drone", "unicycle"), margin=0.05)
    poses = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, math.pi]])
    cmd = np.array([[0.5, 0.0], [0.5, 0.1]])  # straight at each other
    out = av.adjust(poses, cmd, np.zeros((2, 2)), np.zeros(2, bool), 0.1)
    assert out[1, 1] == 0.1  # the turn command is kept
    new = poses[:, :2] + 0.1 * np.array([out[0], [-out[1, 0], 0.0]])
    assert np.hypot(*(new[0] - new[1])) >= 0.55 - 1e-9
    assert out[0, 0] > 0  # slowed, not stopped: 0.05 m of the gap may still close


def test_allocation_uses_each_robots_speed():
    team = pc.Team.mixed([[8.0, 0.0, 0.0], [0.0, 8.0, 0.0]], [pc.Unicycle(), pc.Drone(v_max=1.2)])
    assert team.allocation_speeds().tolist() == [0.5, 1.2]
    uniform = pc.Team([[8.0, 0.0, 0.0], [0.0, 8.0, 0.0]])
    assert uniform.allocation_speeds() == 0.5


def test_drone_team_and_car_team_default_parts():
    for vehicle in (pc.Drone(), pc.Car()):
        team = pc.Team([[6.0, 0.0, 0.0], [-6.0, 0.0, 0.0]], vehicle=vehicle)
        res = _circle_world(team).run(duration=25.0)
        s = res.summary()
        assert all(r["model"] == vehicle.kind for r in s["robots"])
        assert all(r["rms_tracking_error"] is not None for r in s["robots"])


def test_vehicle_states_commit_only_on_real_steps():
    car = pc.Car()
    p = np.zeros((1, 3))
    car.step(p, np.array([[0.3, 1.0]]), 0.1)
    assert car.steering(1)[0] == 0.0  # not yet committed
    car.commit()
    assert car.steering(1)[0] == pytest.approx(0.1)
    car.reset()
    assert car.steering(1)[0] == 0.0


def test_bad_vehicle_parameters():
    with pytest.raises(pc.InputError, match=r"robot.steer_max: must be a finite number in \(0"):
        pc.Car(steer_max=2.0)
    with pytest.raises(pc.InputError, match=r"robot\.lag: must be a finite number >= 0"):
        pc.Drone(lag=-0.1)
    with pytest.raises(pc.InputError, match=r"team\.vehicle: the fleet has 1 models for 2 robots"):
        pc.Team([[0, 0, 0], [2, 0, 0]], vehicle=pc.Fleet([pc.Drone()]))


def test_scenario_robot_models():
    sc = pc.load_scenario("exp7_mixed")
    assert [r.model for r in sc.robots] == ["drone", "drone", "car", "unicycle"]
    world = pc.World.from_scenario(sc)
    assert world.team.kinds == ("drone", "drone", "car", "unicycle")
    assert world.team.speeds.tolist() == [0.7, 0.5, 0.5, 0.5]
    assert pc.World.from_scenario(
        pc.load_scenario("exp7_dynamic_multi")
    ).plan.fused  # thesis robots: kernel
    doc = {"robots": [{"pose": [0.0, -4.0, 0.0], "model": "boat"}],
           "perimeters": [{"shape": {"kind": "circle", "radius": 2.0}}]}  # fmt: skip
    with pytest.raises(pc.ScenarioError, match=r"robots\[0\].model"):
        pc.scenario_from_dict(doc)


def test_mixed_team_through_a_merge():
    """merge_demo with a drone and a car: the merge reallocates, both end on the merged one."""
    import tomllib
    from importlib.resources import files

    doc = tomllib.loads(files("perimctl.sim").joinpath("scenarios/merge_demo.toml").read_text())
    doc["robots"][0].update(model="drone", radius=0.25)
    doc["robots"][1].update(model="car")
    doc["simulation"]["duration"] = 20.0
    res = pc.World.from_scenario(pc.scenario_from_dict(doc, source="merge_mixed")).run()
    assert [e.kind for e in res.events] == ["merge"]
    assert [m["model"] for m in res.robot_models] == ["drone", "car"]
    final = {res.assigned_id(len(res.time) - 1, r) for r in range(2)}
    assert final == {res.events[0].after[0]}
    assert res.interrobot_distance().min() >= 0.25 + 0.2 - 1e-9


@pytest.mark.parametrize("vehicle", [pc.Drone(lag=0.2), pc.Car()], ids=repr)
def test_simulated_decay_rate_matches_the_design(vehicle):
    """In the World (dt = 0.05 s, saturation, reference governor): the position error after
    the switch to tracking decays at xi wn = 0.7 within 10 %, about its steady floor."""
    per = pc.Perimeter(pc.circle(n=80, radius=3.0), name="C", degree=5)
    hz = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    team = pc.Team([[3.25, 0.0, math.pi / 2]], vehicle=vehicle)
    res = pc.World(hz, team, dt=0.05).run(duration=20.0)
    tr = res.phase[:, 0] == res.phase_code("tracking")
    t0 = res.time[int(np.argmax(tr))]
    pe = np.hypot(res.errors[:, 0, 0], res.errors[:, 0, 1])
    floor = float(np.median(pe[res.time > 17.0]))
    assert floor < 1e-4  # (without the mid-step rotation of a drone's velocity: ~1 mm)
    sel = tr & (res.time > t0 + 1.0) & (pe > 30 * floor)
    assert sel.sum() > 30
    rate = -np.polyfit(res.time[sel], np.log(pe[sel] - floor), 1)[0]
    assert rate == pytest.approx(0.7, rel=0.1)


@pytest.mark.parametrize("model", [pc.Car(), pc.Drone(lag=0.2)])
def test_a_shared_model_asked_first_for_one_robot_of_its_group_keeps_the_whole_group(model):
    # two robots share one model (equal parameters in a scenario); at a run's start the
    # first tracks (the controller asks for robot 0), the second is in transit: the states
    # were sized for one robot, and the call for robot 1 raised IndexError (index 1 is out
    # of bounds for axis 0 with size 1)
    fleet = pc.Fleet([model, model])
    fleet.reset()
    poses = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 1.0]])
    assert model.model_state(poses[[0]], robots=np.array([0])).shape == (1, 4)
    x = model.model_state(poses[[1]], robots=np.array([1]))
    assert x.shape == (1, 4) and (x[0, 3:] == 0.0).all() and (x[0, :2] == [3.0, 0.0]).all()
    both = model.model_state(poses, robots=np.array([0, 1]))
    assert both.shape == (2, 4)
    cmd = np.array([[0.5, 0.3], [0.5, 0.3]])
    fleet.step(poses, fleet.saturate(cmd), 0.1)
    fleet.commit()
    after = model.model_state(poses[[1]], robots=np.array([1]))
    assert np.all(after[0, 3:] != 0.0)  # robot 1's own state, moved by the step
