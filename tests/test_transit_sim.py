"""Hazard-aware transit in the simulator: scenarios, exposure, limits, allocation, safety."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.sim.exposure import HazardLog, exposure_totals, leaving_rows


class _Fixed:
    """An allocation policy that sends robot i to perimeter ``names[i]`` (test scenes)."""

    def __init__(self, *names):
        self.names = names

    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        ids = [p.name for p in perimeters]
        d = np.full((len(positions), len(perimeters)), 1e6)
        for i, n in enumerate(self.names):
            d[i, ids.index(n)] = 0.0
        return pc.greedy_allocation([p.length for p in perimeters], d, v_max=v_max,
                                    robot_ids=robot_ids, perimeter_ids=ids)  # fmt: skip

    def reallocate(self, previous, positions, perimeters, events, *, v_max):
        raise AssertionError("no events in this scene")


def _independent_exposure(res):
    """(T, R) footprint-in-another-region flags, recomputed from the snapshots (static scenes)."""
    snap = res.snapshots[0]
    flags = np.zeros(res.assigned.shape, dtype=bool)
    for name, c in snap.calculated.items():
        region = shapely.Polygon(c)
        pid = res.perimeter_ids.index(name)
        d = shapely.distance(region, shapely.points(res.poses[..., :2].reshape(-1, 2)))
        flags |= (d.reshape(flags.shape) < res.robot_radius) & (res.assigned != pid)
    return flags


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name, duration in (("transit_two_regions", 40.0), ("transit_ring_gap", 30.0)):
        for transit in ("straight", "hazard_aware"):
            sc = pc.load_scenario(name).with_overrides(transit=transit, duration=duration)
            world = pc.World.from_scenario(sc)
            out[name, transit] = (world, world.run())
    return out


@pytest.mark.parametrize("name", ["transit_two_regions", "transit_ring_gap"])
def test_new_scenarios_straight_crosses_the_planner_does_not(runs, name):
    _, straight = runs[name, "straight"]
    world, planned = runs[name, "hazard_aware"]
    s, p = straight.summary(), planned.summary()
    red = 0
    assert straight.assigned_id(0, red) == planned.assigned_id(0, red)
    assert s["robots"][red]["hazard_exposure_transit_s"] > 1.0  # the thesis drives through
    for rob in p["robots"]:  # no robot in transit enters a region with the planner
        assert rob["hazard_exposure_transit_s"] == 0.0
        assert rob["hazard_exposure_s"] == 0.0
    assert planned.phase[-1, red] == planned.phase_code("tracking")  # and red arrives
    assert world.transit.reports == ()
    # the recorded flags are the footprint test done independently (static scenes)
    assert np.array_equal(straight.hazard, _independent_exposure(straight))
    assert np.array_equal(planned.hazard, _independent_exposure(planned))
    # limits hold
    assert np.all(np.abs(planned.commands[..., 0]) <= planned.v_max * (1 + 1e-12))
    assert np.all(np.abs(planned.commands[..., 1]) <= planned.w_max * (1 + 1e-12))
    assert planned.interrobot_distance().min() >= 2 * planned.robot_radius


def test_the_ring_is_passed_through_its_gap(runs):
    _, planned = runs["transit_ring_gap", "hazard_aware"]
    tr = planned.phase[:, 0] == planned.phase_code("transit")
    xy = planned.poses[tr, 0, :2]
    r = np.hypot(*xy.T)
    cross = np.flatnonzero((r[:-1] >= 6.0) & (r[1:] < 6.0))  # where red crosses the ring
    assert cross.size >= 1
    ang = np.degrees(np.arctan2(xy[cross, 1], xy[cross, 0]))
    assert np.all(np.abs(ang) < 17.5)  # the gap between the discs at +-30 degrees


@pytest.mark.parametrize("name", ["exp6_static_bottom", "exp7_dynamic_multi"])
def test_experiments_6_and_7_without_exposure_in_transit(name):
    # 6: the transits of blue and black end by ~80 s; 7: blue's transit after the split
    # at 87.75 s ends by ~110 s
    duration = {"exp6_static_bottom": 85.0, "exp7_dynamic_multi": 112.0}[name]
    from perimctl.figures.conventions import with_reading

    # (the per-robot share of Eq. 3.7, under which these transits are the ones timed above;
    # under the printed reading robots swap onto one perimeter and transit again)
    sc = with_reading(pc.load_scenario(name), "divide")
    sc = sc.with_overrides(transit="hazard_aware", duration=duration)
    world = pc.World.from_scenario(sc)
    res = world.run()
    s = res.summary()
    for rob in s["robots"]:
        assert rob["hazard_exposure_transit_s"] == 0.0, rob["name"]
    assert all(res.phase[-1] == res.phase_code("tracking"))
    assert np.all(np.abs(res.commands[..., 0]) <= res.v_max * (1 + 1e-12))
    assert np.all(np.abs(res.commands[..., 1]) <= res.w_max * (1 + 1e-12))
    if name == "exp7_dynamic_multi":
        blue = s["robots"][res.robot_names.index("blue")]
        # blue leaves the merged perimeter it tracked (inside its band) and says so
        assert 0.0 < blue["time_leaving_s"] < 5.0
        assert [r.kind for r in world.transit.reports] == ["inside"]


def test_the_planner_cruises_at_the_vehicle_limit():
    per = pc.Perimeter(pc.circle(n=48, radius=1.5, center=(10.0, 0.0)), name="T", degree=5)
    pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    for v_max in (0.5, 0.8):
        team = pc.Team.from_robot([[0.0, 0.0, 0.0]], pc.RobotParams(v_max=v_max))
        res = pc.World(pset, team, transit=pc.HazardAwareTransit()).run(duration=3.0)
        assert_allclose(np.abs(res.commands[5:, 0, 0]).max(), v_max, rtol=1e-9)


def test_a_robot_starting_inside_a_region_leaves_by_the_shortest_way():
    # robot inside disc "H" (radius 1.5 at the origin), 0.5 m from its right edge;
    # its target lies far to the left, so straight transit would cross all of H
    h = pc.Perimeter(pc.circle(n=48, radius=1.5, center=(0.0, 0.0)), name="H", degree=5)
    t = pc.Perimeter(pc.circle(n=48, radius=2.5, center=(-10.0, 0.0)), name="T", degree=5)
    pset = pc.PerimeterSet([h, t], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    team = pc.Team([[1.0, 0.0, math.pi / 2], [-3.0, 4.0, 0.0]])
    policy = _Fixed("T", "H")
    straight = pc.World(pset, team, allocation=policy).run(duration=8.0)
    plan = pc.HazardAwareTransit()
    res = pc.World(pset, team, transit=plan, allocation=policy).run(duration=8.0)
    assert res.assigned_id(0, 0) == "T"
    s, s0 = res.summary()["robots"][0], straight.summary()["robots"][0]
    assert s["started_inside"] and s0["started_inside"]
    # out through the near (right) edge: 0.5 m + the radius, turning at pi/8 rad/s first
    assert s["time_leaving_s"] < s0["time_leaving_s"]
    k_out = round(s["time_leaving_s"] / res.dt)
    assert res.poses[k_out, 0, 0] > 1.0  # it left to the right, not across the disc
    assert s["hazard_exposure_transit_s"] == 0.0
    assert ("inside", "T") in [(r.kind, r.target) for r in plan.reports]


def test_a_region_closing_the_gap_triggers_a_replan_and_is_reported():
    # the target sits in a ring of discs with a gap on the right; a disc drives into it
    ring = [(f"R{k}", (4.0 * math.cos(a), 4.0 * math.sin(a)), 1.0)
            for k, a in enumerate(np.linspace(0, 2 * np.pi, 9, endpoint=False)[1:])]  # fmt: skip
    pers = [pc.Perimeter(pc.circle(n=40, radius=r, center=c), name=n, degree=5)
            for n, c, r in [*ring, ("T", (0.0, 0.0), 1.5), ("M", (12.0, 0.0), 1.3)]]  # fmt: skip

    class Left:
        max_speed, is_static = 1.0, False

        def displace(self, samples, t, dt, rng):
            return np.tile([-1.0 * dt if t < 8.0 else 0.0, 0.0], (len(samples), 1))

    pset = pc.PerimeterSet(pers, merge_distance=0.2, split_delta=0.4, fov_area=math.pi,
                           motions={"M": Left()})  # fmt: skip
    team = pc.Team([[9.0, -5.0, math.pi / 2]])
    plan = pc.HazardAwareTransit()
    world = pc.World(pset, team, transit=plan, allocation=_Fixed("T"))
    world.reset()
    assert world.state.assignment == ("T",)
    n0 = None
    for _ in range(round(10.0 / world.dt)):
        world.step()
        if n0 is None and plan.n_plans:
            n0 = plan.n_plans
    assert n0 == 1
    assert plan.n_plans > n0  # M moved into the gap across the path: replanned
    assert ("unreachable", "T") in [(r.kind, r.target) for r in plan.reports]


def test_allocation_ranks_by_the_planned_path():
    # robot 0 at the left; "near" is 3 m away in a straight line but behind the wall "W"
    # (robot 1 stands by the wall and takes it); "open" is 4 m away with nothing between:
    # by the straight distance robot 0 goes to near, by the planned path to open
    wall = pc.Perimeter(np.array([[-0.4, -4.0], [0.4, -4.0], [0.4, 4.0], [-0.4, 4.0]]),
                        name="W", degree=1)  # fmt: skip
    near = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(2.0, 0.0)), name="near", degree=5)
    open_ = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(-2.0, 5.0)), name="open",
                         degree=5)  # fmt: skip
    x = np.array([[-2.0, 0.0], [0.0, -5.0]])
    pers = [near, open_, wall]
    plan = pc.HazardAwareTransit()
    inp = pc.efficiency_inputs(x, pers, travel=plan.travel_distances)
    plain = pc.efficiency_inputs(x, pers)
    assert inp.distances[0, 0] > 9.0 > 3.0 + 1e-9 > plain.distances[0, 0]  # round the wall
    assert_allclose(inp.distances[0, 1:], plain.distances[0, 1:], rtol=0, atol=0)  # clear
    kw = dict(robot_ids=("r", "s"), v_max=0.5)
    straight = pc.GreedyAllocation(team="divide").allocate(x, pers, **kw)
    routed = pc.GreedyAllocation(team="divide", travel=plan.travel_distances)
    routed = routed.allocate(x, pers, **kw)
    assert straight.assignment == ("near", "W")
    assert routed.assignment == ("open", "W")
    # without the hook the distances are the straight ones, bit for bit
    want = np.hypot(*(plain.entry_points - x[:, None]).transpose(2, 0, 1))
    assert_allclose(plain.distances, want, rtol=0, atol=0)


def test_avoidance_never_pushes_a_robot_into_a_region():
    # two robots meet head-on in a corridor between two regions; the repulsion turns both
    # right, towards the walls; the region constraint stops them instead
    top = pc.Perimeter(np.array([[-3.0, 0.75], [3.0, 0.75], [3.0, 2.0], [-3.0, 2.0]]),
                       name="top", degree=1)  # fmt: skip
    bottom = pc.Perimeter(np.array([[-3.0, -2.0], [3.0, -2.0], [3.0, -0.75], [-3.0, -0.75]]),
                          name="bottom", degree=1)  # fmt: skip
    left = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(-8.0, 0.0)), name="L", degree=5)
    right = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(8.0, 0.0)), name="R", degree=5)
    pset = pc.PerimeterSet([top, bottom, left, right], merge_distance=0.3, split_delta=0.6,
                           fov_area=math.pi)  # fmt: skip
    team = pc.Team([[-4.5, 0.0, 0.0], [4.5, 0.0, math.pi], [-8.0, 2.5, 0.0], [8.0, -2.5, 0.0]])
    policy = _Fixed("R", "L", "top", "bottom")

    class NoKeepOut(pc.HazardAwareTransit):
        def keep_out(self, poses, planned, adjusted, **kw):
            return adjusted  # the cause removed: nothing constrains the avoidance

    results = {}
    for kind in (NoKeepOut, pc.HazardAwareTransit):
        plan = kind(clearance=0.3, tolerance=0.04)
        res = pc.World(pset, team, transit=plan, allocation=policy).run(duration=30.0)
        results[kind] = (plan, res)
    _, free = results[NoKeepOut]
    plan, kept = results[pc.HazardAwareTransit]
    assert free.assigned_id(0, 0) == "R" and free.assigned_id(0, 1) == "L"
    free_s = free.summary()["hazard_exposure_transit_s"]
    kept_s = kept.summary()["hazard_exposure_transit_s"]
    assert free_s > 0.0  # the repulsion pushes them into the walls
    assert kept_s == 0.0 and plan.n_kept_out >= plan.n_kept_out_avoidance > 0
    assert kept.interrobot_distance().min() >= 2 * kept.robot_radius


def test_hazard_log_batches_and_totals():
    a = pc.Perimeter(pc.circle(n=40, radius=1.0), name="A", degree=5)
    log = HazardLog(1, radius=0.2, capacity=1)
    x = np.array([[[1.1, 0.0]], [[1.3, 0.0]], [[0.5, 0.0]]])
    log.record(x, np.full((3, 1), -1), [a], {"A": 0})
    assert log.result(3)[:, 0].tolist() == [True, False, True]
    s, m = exposure_totals(log.result(3), x, 0.1)
    assert_allclose(s, [0.1]) and assert_allclose(m, [0.2])
    transit = np.ones((3, 1), dtype=bool)
    assert leaving_rows(log.result(3), transit)[:, 0].tolist() == [True, False, False]


def test_scenario_keys_and_errors():
    sc = pc.load_scenario("single_circle")
    assert sc.transit == "straight" and sc.transit_planner() is None
    with pytest.raises(pc.ScenarioError, match=r"--transit: must be one of"):
        sc.with_overrides(transit="teleport")
    toml = (
        '[navigation]\ntransit = "hazard_aware"\n[navigation.planner]\nmargin = 0.3\n'
        "lookahead = 1.0\n[[robots]]\npose = [5.0, 0.0, 0.0]\n"
        '[[perimeters]]\nshape = { kind = "circle", radius = 2.0, n = 40 }\n'
    )
    sc2 = pc.scenario_from_toml(toml, source="p.toml")
    plan = sc2.transit_planner()
    assert_allclose([plan.clearance, plan.lookahead], [0.5, 1.0], rtol=0, atol=1e-12)
    world = pc.World.from_scenario(sc2)
    assert world.transit is not None and world.allocation.travel is not None
    msg = r"^p\.toml: navigation\.planner\.margin: must be in \(0, 1e\+06\], got 0"
    with pytest.raises(pc.ScenarioError, match=msg):
        pc.scenario_from_toml(toml.replace("margin = 0.3", "margin = 0"), source="p.toml")
    with pytest.raises(pc.ScenarioError, match=r"navigation\.planner\.speed: unknown key"):
        pc.scenario_from_toml(toml.replace("margin = 0.3", "speed = 1"), source="p.toml")
    with pytest.raises(pc.ScenarioError, match=r"navigation\.planner\.tolerance: 0\.6 m must be"):
        pc.scenario_from_toml(toml.replace("margin = 0.3", "tolerance = 0.6"), source="p.toml")


def test_cli_runs_a_hazard_aware_scenario(tmp_path, capsys):
    import json

    from perimctl.cli import main

    src = tmp_path / "s.toml"
    from importlib.resources import files

    body = (files("perimctl.sim") / "scenarios" / "transit_two_regions.toml").read_text("utf-8")
    src.write_text(body + '\n[navigation]\ntransit = "hazard_aware"\n', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["simulate", str(src), "--duration", "25", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["hazard_exposure_transit_s"] == 0.0 and s["transit_time_s"] > 0.0
    bad = tmp_path / "bad.toml"
    bad.write_text(body + '\n[navigation]\ntransit = "fly"\n', encoding="utf-8")
    assert main(["simulate", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "navigation.transit" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["exp7_drones", "exp7_cars", "exp7_mixed"])
def test_every_built_in_vehicle_takes_the_hazard_aware_planner(name):
    # each robot follows the planner's paths with the law of its kind; every robot reaches
    # its perimeter, entering other regions no more than with the straight transit
    out = {}
    for transit in ("straight", "hazard_aware"):
        sc = pc.load_scenario(name).with_overrides(transit=transit, duration=40.0)
        world = pc.World.from_scenario(sc)
        out[transit] = (world, world.run())
    world, res = out["hazard_aware"]
    assert isinstance(world.transit, pc.HazardAwareFleetTransit) and world.transit.n_plans > 0
    tk = res.phase_code("tracking")
    assert (res.phase == tk).any(axis=0).all()  # every robot tracks
    exposure = {k: r.summary()["hazard_exposure_transit_s"] for k, (_, r) in out.items()}
    assert exposure["hazard_aware"] <= exposure["straight"]


@pytest.mark.parametrize("models", [("drone",), ("car",)])
def test_drones_and_cars_keep_out_of_the_regions_on_their_way(models):
    # the robot's straight line to T crosses A and B (test_planning's scene), whatever
    # its kind; the planner's path goes round them
    make = {"drone": pc.Drone, "car": pc.Car, "unicycle": pc.Unicycle}
    discs = (("A", (-3.0, 0.0), 1.0), ("B", (1.0, 0.3), 0.8), ("T", (8.0, 0.0), 2.5))
    pers = [pc.Perimeter(pc.circle(n=48, radius=r, center=c), name=n, degree=5)
            for n, c, r in discs]  # fmt: skip
    pset = pc.PerimeterSet(pers, merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    fleet = pc.Fleet([make[m]() for m in models])
    poses = [[-7.0, 0.0, 0.0]]
    policy = _Fixed("T")
    straight = pc.World(pset, pc.Team(poses, vehicle=fleet), allocation=policy).run(duration=45.0)
    plan = pc.HazardAwareTransit()
    world = pc.World(pset, pc.Team(poses, vehicle=fleet), transit=plan, allocation=policy)
    planned = world.run(duration=45.0)
    assert world.transit.planner is plan and world.transit.reports == plan.reports == ()
    assert straight.summary()["hazard_exposure_transit_s"] > 1.0
    assert planned.summary()["hazard_exposure_transit_s"] == 0.0
    assert (planned.phase[-1] == planned.phase_code("tracking")).all()


class _PythonLaw:
    """The built-in tracking law as a user's part (forces the Python path of every step)."""

    def __init__(self, schedule):
        self.inner = pc.TangentLinearController(schedule)

    def command(self, poses, references, dt):
        return self.inner.command(poses, references, dt)


@pytest.mark.parametrize("name", ["transit_two_regions", "single_circle"])
def test_compiled_steps_off_transit_match_the_python_path(name):
    # with only the planner the user's, the steps with nobody in transit run compiled;
    # a run whose every step takes the Python path must give the same arrays
    sc = pc.load_scenario(name).with_overrides(transit="hazard_aware", duration=30.0)
    fast = pc.World.from_scenario(sc)
    assert fast.plan.compiled_without_transit
    slow = pc.World.from_scenario(
        sc, controller=_PythonLaw(fast.schedule), transit=sc.transit_planner()
    )
    assert not slow.plan.compiled_without_transit
    a, b = fast.run(), slow.run()
    tr = a.phase_code("transit")
    assert (a.phase == tr).any() and (a.phase != tr).all(axis=1).any()  # both kinds of step
    for field in ("poses", "commands", "references", "phase", "hazard"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_robot_entering_transit_in_a_compiled_step_gets_the_python_step():
    # a tracking robot moved 3 m off its curve enters transit inside the compiled step
    # (hysteresis): that step is retaken on the Python path from the restored state
    sc = pc.load_scenario("dynamic_demo").with_overrides(transit="hazard_aware")
    fast = pc.World.from_scenario(sc)
    slow = pc.World.from_scenario(
        sc, controller=_PythonLaw(fast.schedule), transit=sc.transit_planner()
    )
    tr = int(fast.run(duration=30.0).phase_code("transit"))
    states = []
    for world in (fast, slow):
        world.reset()
        for _ in range(500):
            s = world.step()
        assert (s.phase != tr).all()  # nobody in transit: the fast world steps compiled
        moved = np.array(s.poses)
        moved[0, :2] += 3.0 * moved[0, :2] / np.linalg.norm(moved[0, :2])
        s = world.step(poses=moved)
        assert s.phase[0] == tr and (s.phase[1:] != tr).all()
        for _ in range(40):
            s = world.step()
        states.append(world.result())
    a, b = states
    for field in ("poses", "commands", "references", "phase"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_robot_held_in_place_is_reported_and_replanned():
    # the target is enclosed by a ring of regions 0.2 m apart: no path reaches it, the
    # robot drives straight and the region constraint stops it at the ring; it never gets
    # there, and the planner says so (once per target) rather than leaving it standing
    # unreported (replanned, it leaves the clearance and is stopped again)
    ring = [(f"R{k}", (3.2 * math.cos(a), 3.2 * math.sin(a)), 1.125)
            for k, a in enumerate(np.linspace(0, 2 * np.pi, 8, endpoint=False))]  # fmt: skip
    pers = [pc.Perimeter(pc.circle(n=40, radius=r, center=c), name=n, degree=5)
            for n, c, r in [*ring, ("T", (0.0, 0.0), 0.8)]]  # fmt: skip
    pset = pc.PerimeterSet(pers, merge_distance=0.05, split_delta=0.1, fov_area=math.pi)
    plan = pc.HazardAwareTransit(stall_time=3.0)
    team = pc.Team([[9.0, 0.0, math.pi]])
    res = pc.World(pset, team, transit=plan, allocation=_Fixed("T")).run(duration=25.0)
    assert (res.phase[:, 0] == res.phase_code("transit")).all()
    assert plan.n_kept_out > 0
    kinds = [(r.robot, r.kind, r.target) for r in plan.reports]
    assert kinds[:2] == [(0, "unreachable", "T"), (0, "stalled", "T")]
    assert set(kinds) == {(0, "unreachable", "T"), (0, "stalled", "T"), (0, "inside", "T")}
    x, y = plan.reports[1].position  # where it stood: a radius from R0
    r0 = shapely.Polygon(pers[0].calculated_samples)
    assert_allclose(r0.distance(shapely.Point(x, y)), res.robot_radius, atol=0.03)
    with pytest.raises(pc.InputError, match=r"transit\.stall_time"):
        pc.HazardAwareTransit(stall_time=0.0)


def _passing_scene(model: str, angle: float) -> dict:
    """r0 tracks P0 (radius 2) from the angle ``angle`` on it; r1 passes P0 on its way to P1."""
    x0, y0 = 2.0 * math.cos(angle), 2.0 * math.sin(angle)
    return {
        "format": "perimctl-scenario/1",
        "simulation": {"duration": 90.0, "dt": 0.05},
        "robot": {"radius": 0.2},
        "robots": [
            {"name": "r0", "pose": [x0, y0, angle + math.pi / 2], "model": model, "radius": 0.25},
            {"name": "r1", "pose": [-4.0, 0.5, 0.0], "model": model, "radius": 0.25},
        ],
        "perimeters": [
            {"name": "P0", "shape": {"kind": "circle", "radius": 2.0, "n": 60}},
            {
                "name": "P1",
                "shape": {"kind": "circle", "radius": 1.0, "n": 40, "center": [5.0, 0.0]},
            },
        ],
        "navigation": {"transit": "hazard_aware"},
    }


@pytest.mark.parametrize("angle", [0.0, math.pi / 4, 7 * math.pi / 4])
@pytest.mark.parametrize("model", ["drone", "car"])
def test_a_robot_passing_a_tracked_region_is_not_held_by_its_tracker(model, angle):
    # r1's path round P0 meets r0, which tracks P0's outline, head-on. Its clearance from
    # P0 (robot.radius + planner.margin = 0.35 m) was below what collision avoidance keeps
    # between the two centres (0.25 + 0.25 + avoidance.margin 0.02 = 0.52 m): both were
    # slowed to a stop, for good (reported "stalled" and replanned onto the same path)
    sc = pc.scenario_from_dict(_passing_scene(model, angle))
    world = pc.World.from_scenario(sc)
    res = world.run()
    track = res.phase_code("tracking")
    assert (res.phase[-1] == track).all(), res.summary()["robots"][1]
    assert 0.0 < res.summary()["robots"][1]["transit_time_s"] < 30.0
    assert [r.kind for r in world.transit.reports if r.kind == "stalled"] == []
    assert res.summary()["min_interrobot_distance"] >= 0.52 - 1e-9
    assert world.transit.planner.clearance >= 0.25 + 0.25 + 0.02
