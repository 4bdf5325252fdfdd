"""The World built from parts: step(), state, reset(), and users' own parts.

(Tests of :mod:`perimctl.sim.world` beyond the scenario runs of ``test_world.py``.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import perimctl as pc
from perimctl.sim.result import _ARRAYS

DT = 0.05


def _circle_world(**parts):
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    team = parts.pop("team", None)
    if team is None:
        team = pc.Team([[6.0, 0.0, np.pi], [-6.0, 0.5, 0.0]])
    return pc.World(pset, team, **{"dt": DT, **parts})


def _same_logs(a, b, *, atol=0.0):
    for name in _ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        if atol == 0.0 or x.dtype.kind not in "fc":
            assert_array_equal(x, y, err_msg=name)
        else:
            assert_allclose(x, y, rtol=0, atol=atol, err_msg=name)
    assert a.events == b.events and a.swaps == b.swaps


# ----------------------------------------------------------------- from parts = from file


@pytest.mark.parametrize("name", ["single_circle", "dynamic_demo", "merge_demo"])
def test_world_from_parts_equals_world_from_scenario(name):
    """The parts a scenario names, assembled by hand, give the bit-identical run."""
    sc = pc.load_scenario(name)
    from_file = pc.World.from_scenario(sc).run(duration=8.0)
    w = pc.World.from_scenario(sc)
    by_hand = pc.World(
        w.perimeters,
        w.team,
        controller=w.controller,
        transit=w.transit,
        allocation=w.allocation,
        avoidance=w.avoidance,
        tracker=w.tracker,
        dt=w.dt,
        update_interval=w.update_interval,
        snapshot_interval=w.snapshot_interval,
        name=w.name,
    ).run(duration=8.0)
    _same_logs(from_file, by_hand)


def test_stepping_by_hand_equals_run():
    world = pc.World.from_scenario(pc.load_scenario("dynamic_demo"))
    ran = world.run(duration=6.0)
    world.reset()
    states = [world.step() for _ in range(round(6.0 / world.dt))]
    _same_logs(ran, world.result())
    assert states[-1].step == 120 and states[-1].t == pytest.approx(6.0, abs=1e-12)
    assert_array_equal(states[-1].poses, ran.poses[-1])
    assert_array_equal(states[-2].commands, ran.commands[-3])  # held during step 118
    # result() does not disturb the state: stepping on continues the same run
    world.step()
    _same_logs(world.run(duration=6.05), world.result())


def test_reset_restarts_and_state_is_read_only():
    world = _circle_world()
    first = [world.step().poses for _ in range(30)]
    s0 = world.reset()
    assert s0.step == 0 and s0.t == 0.0
    assert_array_equal(s0.poses, world.team.poses)
    assert np.isnan(s0.commands).all()
    again = [world.step().poses for _ in range(30)]
    assert_array_equal(np.array(first), np.array(again))
    with pytest.raises(ValueError, match="read-only"):
        world.state.poses[0, 0] = 1.0


def test_events_and_swaps_of_the_step_are_reported():
    world = pc.World.from_scenario(pc.load_scenario("merge_demo"))
    seen = []
    for _ in range(round(20.0 / world.dt)):
        s = world.step()
        seen.extend(s.events)
    res = world.result()
    assert seen == list(res.events) and len(seen) >= 1
    assert seen[0].kind == "merge"


def test_external_poses_drive_the_loop():
    """A loop driven from outside: measured poses replace the simulated ones."""
    world = _circle_world(avoidance=None)
    sim = _circle_world(avoidance=None)
    for _ in range(20):  # an external simulator reporting exactly the predicted poses
        s = sim.step()
        world.step(poses=world.state.poses)
    assert_array_equal(world.state.poses, s.poses)
    moved = world.state.poses + np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.0]])
    nudged = world.step(poses=moved)
    assert not np.allclose(nudged.poses, sim.step().poses)
    assert_array_equal(world.result().poses[-2], moved)  # the row of the measured poses
    with pytest.raises(pc.InputError, match=r"poses: must have shape \(2, 3\)"):
        world.step(poses=np.zeros((3, 3)))
    with pytest.raises(pc.InputError, match="poses: contain NaN"):
        world.step(poses=np.full((2, 3), np.nan))


# ----------------------------------------------------------------- users' own parts


class PythonTangentLaw:
    """The thesis's law written as a user would: not a built-in type (Python path)."""

    def __init__(self, schedule=None, nonlinear=False):
        self.inner = (pc.DeLucaController if nonlinear else pc.TangentLinearController)(
            schedule or pc.GainSchedule()
        )

    def command(self, poses, references, dt):
        return self.inner.command(poses, references, dt)


class PythonStraightLine:
    def command(self, poses, goals, *, dt, perimeters):
        return pc.StraightLineTransit().command(poses, goals, dt=dt, v_max=0.5)


@pytest.mark.parametrize("nonlinear", [False, True])
def test_a_user_controller_runs_and_matches_the_compiled_law(nonlinear):
    sc = pc.load_scenario("dynamic_demo")
    ref = pc.World.from_scenario(sc)
    if nonlinear:
        ref = pc.World(ref.perimeters, ref.team, controller=pc.DeLucaController(),
                       allocation=ref.allocation, tracker=ref.tracker, dt=ref.dt)  # fmt: skip
    mine = pc.World(ref.perimeters, ref.team, controller=PythonTangentLaw(nonlinear=nonlinear),
                    allocation=ref.allocation, tracker=ref.tracker, dt=ref.dt)  # fmt: skip
    assert ref.plan.fused and not mine.plan.fused
    a, b = ref.run(duration=5.0), mine.run(duration=5.0)
    # the same arithmetic through numpy instead of one kernel: equal to rounding
    _same_logs(a, b, atol=1e-9)
    assert (b.phase == 2).any()  # the user's law did track


def test_a_user_transit_planner_runs_and_matches_the_built_in():
    ref = _circle_world()
    mine = _circle_world(transit=PythonStraightLine())
    a, b = ref.run(duration=8.0), mine.run(duration=8.0)
    _same_logs(a, b, atol=1e-9)
    assert (a.phase[0] == 1).any()


class Holonomic:
    """A holonomic single integrator: commands are the velocity (v_x, v_y)."""

    input_names = ("vx", "vy")
    v_max = 0.5

    def saturate(self, commands):
        c = np.asarray(commands, dtype=float)
        n = np.hypot(c[:, 0], c[:, 1])
        scale = np.minimum(1.0, self.v_max / np.maximum(n, 1e-300))
        return c * scale[:, None]

    def step(self, poses, commands, dt):
        out = np.array(poses, dtype=float)
        out[:, :2] += dt * commands
        moving = np.hypot(commands[:, 0], commands[:, 1]) > 1e-12
        out[moving, 2] = np.arctan2(commands[moving, 1], commands[moving, 0])
        return out


class HolonomicTracker:
    """Feed-forward along the tangent plus proportional correction of the position."""

    def command(self, poses, references, dt):
        th = references[:, 2]
        ff = references[:, 3:4] * np.column_stack([np.cos(th), np.sin(th)])
        return ff + 2.0 * (references[:, :2] - poses[:, :2])


class HolonomicTransit:
    def command(self, poses, goals, *, dt, perimeters):
        return 2.0 * (goals[:, :2] - poses[:, :2])


def test_a_holonomic_vehicle_with_its_own_parts_tracks_the_perimeter():
    team = pc.Team([[6.0, 0.0, 0.0], [-6.0, 0.5, 0.0]], vehicle=Holonomic())
    world = _circle_world(team=team, controller=HolonomicTracker(), transit=HolonomicTransit(),
                          avoidance=None)  # fmt: skip
    res = world.run(duration=30.0)
    assert np.all(np.hypot(res.commands[..., 0], res.commands[..., 1]) <= 0.5 + 1e-12)
    end = res.poses[-1, :, :2]
    assert_allclose(np.hypot(end[:, 0], end[:, 1]), 3.0, atol=0.02)  # on the circle
    tracking = res.phase[-200:] == 2
    assert tracking.all()
    assert np.nanmax(np.hypot(res.errors[-200:, :, 0], res.errors[-200:, :, 1])) < 0.02
    # the summary's command peaks are keyed by the vehicle's own input names
    robot = res.summary()["robots"][1]
    assert robot["inputs"] == ["vx", "vy"] and "max_abs_u1" not in robot
    assert_allclose([robot["max_abs_vx"], robot["max_abs_vy"]],
                    np.abs(res.commands[:, 1]).max(axis=0), rtol=0, atol=0)  # fmt: skip


@pytest.mark.parametrize("part", ["controller", "transit", "avoidance"])
def test_built_in_unicycle_parts_refuse_another_vehicle(part):
    team = pc.Team([[6.0, 0.0, 0.0]], vehicle=Holonomic())
    parts = {"controller": HolonomicTracker(), "transit": HolonomicTransit(), "avoidance": None}
    parts.pop(part)
    if part == "avoidance":
        parts["avoidance"] = pc.AvoidanceConfig()
    with pytest.raises(pc.InputError, match=rf"{part}: the built-in {part} commands a unicycle"):
        _circle_world(team=team, **parts)


class NearestPerimeter:
    """A user's allocation policy: every robot takes the perimeter closest to it."""

    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        from perimctl.allocation import allocate_robots

        base = allocate_robots(positions, list(perimeters), v_max=v_max, robot_ids=robot_ids)
        d = np.array([[p.closest_point(q[None]).distance[0] for p in perimeters]
                      for q in positions])  # fmt: skip
        names = tuple(perimeters[j].name for j in d.argmin(axis=1))
        import dataclasses

        return dataclasses.replace(base, assignment=names)

    def reallocate(self, previous, positions, perimeters, events, *, v_max):
        raise AssertionError("no events in this scene")


def test_a_user_allocation_policy_decides_the_assignment():
    # a long perimeter A attracts by coverage efficiency (Eq. 3.4-3.7) though B is nearer
    a = pc.Perimeter(pc.circle(n=60, radius=3.0, center=(-6.0, 0.0)), name="A", degree=5)
    b = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(4.0, 0.0)), name="B", degree=5)
    pset = pc.PerimeterSet([a, b], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    team = pc.Team([[-1.0, 0.0, 0.0], [0.5, 2.0, 0.0], [1.0, -2.0, 0.0]])
    thesis = pc.World(pset, team).run(duration=1.0)
    nearest = pc.World(pset, team, allocation=NearestPerimeter()).run(duration=1.0)
    got = [nearest.assigned_id(0, r) for r in range(3)]
    assert got == ["A", "B", "B"]
    assert got != [thesis.assigned_id(0, r) for r in range(3)]  # the policy made a difference


class StopWhenClose:
    """A user's collision avoidance: any robot within 1 m of another stops."""

    def __init__(self):
        self.calls = 0

    def adjust(self, poses, commands, goals, parked, dt):
        self.calls += 1
        d = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        out = commands.copy()
        out[d.min(axis=1) < 1.0] = 0.0
        return out


def test_a_user_collision_avoidance_adjusts_the_commands():
    """Two robots meeting head-on: without avoidance they pass closer than 1 m."""
    w = pc.World.from_scenario(pc.load_scenario("collision_course"))

    def run(avoidance):
        return pc.World(w.perimeters, w.team, allocation=w.allocation, tracker=w.tracker,
                        avoidance=avoidance).run(duration=20.0)  # fmt: skip

    av = StopWhenClose()
    stopped, free = run(av), run(None)
    assert av.calls == 401  # every step, and the final row
    assert free.interrobot_distance().min() < 0.5
    assert stopped.interrobot_distance().min() >= 1.0 - 2 * 0.5 * w.dt  # stopped in time


class NaNLaw:
    def command(self, poses, references, dt):
        return np.full((poses.shape[0], 2), np.nan)


def test_a_non_finite_command_from_a_user_part_is_a_named_error():
    world = _circle_world(controller=NaNLaw(), team=pc.Team([[3.1, 0.0, np.pi / 2]]))
    with pytest.raises(pc.SimulationError, match=r"robot 'robot0': the controller returned a "
                       r"non-finite command at step \d+"):  # fmt: skip
        world.run(duration=2.0)


class StringLaw:
    def __init__(self, out):
        self.out = out

    def command(self, poses, references, dt):
        return self.out


@pytest.mark.parametrize(
    "out",
    [[["fast", "left"]], [[0.1, 0.0, 0.2], [0.1]], "0.1 0.0"],
    ids=["strings", "ragged", "one-string"],
)
def test_a_user_law_returning_no_numbers_is_a_named_error(out):
    world = _circle_world(controller=StringLaw(out), team=pc.Team([[3.1, 0.0, np.pi / 2]]))
    with pytest.raises(pc.SimulationError, match=r"^controller returned (list|str) that is "
                       r"not an \(1, 2\) array of numbers at step \d+"):  # fmt: skip
        world.run(duration=2.0)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"controller": object()}, "controller: must have a command"),
        ({"transit": object()}, "transit: must have a command"),
        ({"allocation": object()}, "allocation: must have allocate"),
        ({"avoidance": object()}, "avoidance: must be an AvoidanceConfig"),
        ({"dt": 0.0}, "dt: must be a finite number > 0"),
        ({"update_interval": 0.07}, "update_interval: 0.07 s must be a whole number"),
        ({"tracker": pc.TrackerConfig(speed=0.6)}, r"tracker.speed: 0.6 m/s must be below"),
    ],
)
def test_bad_parts_and_settings_are_named(kw, match):
    with pytest.raises(pc.InputError, match=match):
        _circle_world(**kw)


def test_world_needs_a_perimeter_set_and_a_team():
    with pytest.raises(pc.InputError, match="perimeters: must be a PerimeterSet"):
        pc.World([pc.Perimeter(pc.circle(n=40), degree=5)], pc.Team([[5.0, 0.0, 0.0]]))
    with pytest.raises(pc.InputError, match="team: must be a Team"):
        _circle_world(team=np.zeros((1, 3)))


class RecordingTransit(pc.TransitBase):
    """A planner with a state per robot: its declared command receives the team indices
    of its rows and the vehicle's top speed."""

    def __init__(self):
        self.seen: set[int] = set()
        self.v_max: set[float] = set()

    def command(self, poses, goals, *, dt, perimeters, robots, v_max):
        assert len(robots) == len(poses)
        self.seen.update(int(r) for r in robots)
        self.v_max.add(v_max)
        return pc.StraightLineTransit().command(poses, goals, dt=dt, v_max=0.5)


class PlainTransit:
    """The protocol's command only (no base class): it keeps working, without extras."""

    def __init__(self):
        self.calls = 0

    def command(self, poses, goals, *, dt, perimeters):
        self.calls += 1
        return pc.StraightLineTransit().command(poses, goals, dt=dt, v_max=0.5)


def test_parts_that_declare_robots_get_the_team_indices():
    plan = RecordingTransit()
    res = _circle_world(transit=plan).run(duration=2.0)
    assert plan.seen == {0, 1} and plan.v_max == {0.5}
    assert (res.phase[1:] == 1).all()  # both were in transit throughout
    plain = PlainTransit()
    again = _circle_world(transit=plain).run(duration=2.0)
    assert plain.calls == 41  # every step and the final row, with the protocol's arguments
    np.testing.assert_allclose(again.poses, res.poses, rtol=0, atol=1e-12)


def test_a_controller_whose_command_is_not_callable_is_refused_at_construction():
    class NotCallable:
        command = 3.0

    with pytest.raises(pc.InputError, match=r"^controller: must have a command\("):
        _circle_world(controller=NotCallable())


@pytest.mark.parametrize(
    "poses,match",
    [
        ("abc", r"^poses: must be an \(R, 3\) array of numbers"),
        ([[0.0, 1.0, 0.0], [1.0]], r"^poses: must be an \(R, 3\) array of numbers"),
        ([["a", "b", "c"]], r"^poses: must be an \(R, 3\) array of numbers"),
        (np.zeros((7, 2)), r"^poses: must have shape"),
    ],
)
def test_step_refuses_poses_that_are_not_an_array_of_numbers(poses, match):
    world = _circle_world()
    with pytest.raises(pc.InputError, match=match):
        world.step(poses=poses)


def test_a_cbf_config_is_the_barrier_filter_of_the_team():
    """collision_course: the CBF filter keeps the pair apart where no avoidance collides."""
    sc = pc.load_scenario("collision_course")
    w = pc.World.from_scenario(sc, avoidance=pc.CBFConfig())
    res = w.run(duration=20.0)
    assert isinstance(w.avoidance, pc.CBFSafetyFilter)
    assert res.interrobot_distance().min() >= 2 * w.team.radius
    stats = w.avoidance.stats
    assert stats.steps == 401 and stats.fallbacks == 0 and stats.solved > 0
    assert pc.World.from_scenario(
        sc, avoidance=None
    ).run(duration=20.0).interrobot_distance().min() < 0.2
    w.run(duration=1.0)  # a new run starts the counters afresh
    assert w.avoidance.stats.steps == 21


def test_the_cbf_filter_is_for_unicycle_teams():
    sc = pc.load_scenario("exp7_drones")
    with pytest.raises(pc.InputError, match=r"avoidance: the CBF safety filter is for "
                       r"unicycle teams, not Fleet"):  # fmt: skip
        pc.World.from_scenario(sc, avoidance=pc.CBFConfig())
