"""The bridge's logic without DDS: lockstep equality with the simulator, stale and
returning robots, perimeter updates, merges, rejected samples."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
from perimctl.bridge import BridgeCore, bridge_config_from_toml
from perimctl.bridge.core import tracking_status

CFG = """
[bridge]
rate = 20.0
odom_timeout = 0.5
[[robots]]
name = "red"
[[robots]]
name = "blue"
[[perimeters]]
name = "A"
[[perimeters]]
name = "B"
[perimeter]
degree = 5
n_calculated = 200
"""

SCENE = """
[simulation]
duration = 6.0
dt = 0.05
[[robots]]
name = "red"
pose = [2.6, 0.0, 2.356]
[[robots]]
name = "blue"
pose = [-2.6, 0.0, -0.785]
[perimeter]
degree = 5
n_calculated = 200
[[perimeters]]
name = "A"
shape = { kind = "circle", radius = 2.0, n = 40 }
"""


def _core(text=CFG):
    return BridgeCore(bridge_config_from_toml(text))


def test_lockstep_equals_the_simulator():
    """Fed the poses its own commands produce, the bridge runs exactly the simulation."""
    sc = pc.scenario_from_toml(SCENE)
    sim = pc.World.from_scenario(sc).run(duration=6.0)
    core = _core(CFG.replace('[[perimeters]]\nname = "B"\n', ""))
    core.perimeter("A", sc.perimeters[0].samples, now=0.0)
    poses = np.array(sc.start_poses)
    veh = pc.Unicycle()
    cmds, errors = [], []
    for k in range(120):
        t = k * 0.05
        for i, n in enumerate(("red", "blue")):
            core.odometry(n, poses[i], stamp=t, now=t)
        out = core.tick(t)
        c = np.array([out.commands["red"], out.commands["blue"]])
        cmds.append(c)
        errors.append(out.errors)
        poses = veh.step(poses, c, 0.05)
    np.testing.assert_allclose(np.array(cmds), sim.commands[:120], atol=1e-9)
    # the tracking errors of the tick are the simulator's, for the tracking robots only
    tracking = sim.phase[:120] == int(pc.NavigationPhase.TRACKING)
    assert tracking[:, 0].any() and not tracking[:5].any()  # transit first, then tracking
    for k, got in enumerate(errors):
        want = {n: np.hypot(*sim.errors[k, i, :2]) for i, n in enumerate(("red", "blue"))
                if tracking[k, i]}  # fmt: skip
        assert got.keys() == want.keys(), k
        np.testing.assert_allclose([got[n] for n in want], list(want.values()), atol=1e-9)
    assert 0.0 < errors[-1]["red"] < 0.3
    np.testing.assert_allclose(poses, sim.poses[120], atol=1e-9)
    assert core.rebuilds == 1
    ((_, seg),) = core.segments
    np.testing.assert_allclose(seg.errors[:120], sim.errors[:120], atol=1e-9, equal_nan=True)


def _feed(core, t, poses):
    for n, p in poses.items():
        core.odometry(n, p, stamp=t, now=t)
    return core.tick(t)


def test_robots_appear_go_stale_and_return():
    core = _core()
    core.perimeter("A", pc.circle(n=40, radius=2.0), now=0.0)
    core.perimeter("B", pc.circle(n=40, radius=1.0, center=(8.0, 0.0)), now=0.0)
    out = _feed(core, 0.0, {"red": (3.0, 0.0, 0.0)})
    assert out.assignment == {"red": "A"} and "blue" not in out.commands
    # blue appears near B: allocated again, both perimeters covered
    out = _feed(core, 0.05, {"red": (3.0, 0.0, 0.0), "blue": (10.0, 0.0, 0.0)})
    assert out.assignment == {"red": "A", "blue": "B"} and core.rebuilds == 2
    assert any(m.startswith("allocation:") for m in out.messages)
    # the allocation is that of a world built from scratch at these poses
    ref = pc.World(
        pc.PerimeterSet(list(core.world.perimeters.perimeters.values()), merge_distance=0.5,
                        split_delta=0.5, fov_area=np.pi),
        pc.Team([[3.0, 0.0, 0.0], [10.0, 0.0, 0.0]], names=("red", "blue")),
    )  # fmt: skip
    assert ref.state.assignment == ("A", "B")
    # blue's odometry stops: after the timeout it gets zero commands and leaves
    for k in range(2, 14):
        out = _feed(core, 0.05 * k, {"red": (3.0, 0.0, 0.0)})
    assert out.stale == ("blue",) and out.commands["blue"] == (0.0, 0.0)
    assert out.assignment == {"red": "A"} and core.rebuilds == 3
    assert not out.messages  # said once, at the tick it happened
    assert np.hypot(*out.commands["red"]) > 0
    # blue returns
    out = _feed(core, 1.0, {"red": (3.0, 0.0, 0.0), "blue": (10.0, 0.0, 0.0)})
    assert "robot blue: odometry back" in out.messages and out.stale == ()
    assert out.assignment == {"red": "A", "blue": "B"} and core.rebuilds == 4


def test_stale_message_is_said_once():
    core = _core()
    core.perimeter("A", pc.circle(n=40, radius=2.0), now=0.0)
    said = []
    _feed(core, 0.0, {"red": (3.0, 0.0, 0.0)})
    for k in range(1, 40):
        said += core.tick(0.05 * k).messages
    assert sum("robot red: odometry" in m for m in said) == 1
    assert "no active robot" in said


def test_new_samples_move_the_perimeter_without_reallocation():
    core = _core()
    core.perimeter("A", pc.circle(n=40, radius=2.0), now=0.0)
    _feed(core, 0.0, {"red": (3.0, 0.0, 0.0)})
    new = pc.circle(n=40, radius=2.2)
    core.perimeter("A", new, now=0.05)
    for k in range(1, 12):  # > one update interval (0.25 s)
        out = _feed(core, 0.05 * k, {"red": (3.0, 0.0, 0.0)})
    assert core.rebuilds == 1
    want = pc.Perimeter(new, name="A", degree=5, n_calculated=200).samples
    np.testing.assert_allclose(out.perimeters["A"].samples, want, atol=1e-12)
    # a different sample count is a new perimeter: a new world
    core.perimeter("A", pc.circle(n=30, radius=2.2), now=0.7)
    _feed(core, 0.7, {"red": (3.0, 0.0, 0.0)})
    assert core.rebuilds == 2


def test_close_inputs_are_merged_and_allocated_as_one():
    core = _core()
    core.perimeter("A", pc.circle(n=40, radius=1.0), now=0.0)
    core.perimeter("B", pc.circle(n=40, radius=1.0, center=(2.2, 0.0)), now=0.0)
    out = _feed(core, 0.0, {"red": (4.0, 0.0, 0.0), "blue": (-3.0, 0.0, 0.0)})
    assert list(out.perimeters) == ["A+B"]
    assert out.assignment == {"red": "A+B", "blue": "A+B"}


@pytest.mark.parametrize(
    ("samples", "message"),
    [
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], "samples rejected"),
        ([[0, 0], [2, 2], [2, 0], [0, 2], [1, 3], [3, 1], [-1, 1]], "samples rejected"),
    ],
    ids=["too few", "self-intersecting"],
)
def test_rejected_samples_keep_the_previous_perimeter(samples, message):
    core = _core()
    core.perimeter("A", pc.circle(n=40, radius=2.0), now=0.0)
    _feed(core, 0.0, {"red": (3.0, 0.0, 0.0)})
    core.perimeter("A", samples, now=0.05)
    out = _feed(core, 0.05, {"red": (3.0, 0.0, 0.0)})
    assert any(m.startswith("perimeter A: " + message) for m in out.messages), out.messages
    assert list(out.perimeters) == ["A"] and core.rebuilds == 1
    assert out.assignment == {"red": "A"}


def test_nothing_to_do_yet():
    core = _core()
    out = core.tick(0.0)
    assert out.commands == {} and out.messages == ("waiting for odometry",)
    core.odometry("red", (1.0, 2.0, 0.0), stamp=0.0, now=0.0)
    core.odometry("ghost", (1.0, 2.0, 0.0), stamp=0.0, now=0.0)  # not configured: ignored
    core.odometry("blue", (np.nan, 2.0, 0.0), stamp=0.0, now=0.0)  # not a measurement
    out = core.tick(0.0)
    assert out.commands == {"red": (0.0, 0.0)} and core.world is None


def test_tracking_status_line():
    """Metres with two decimals in configuration order; ``-`` for a robot not tracking."""
    names = ["r0", "r1", "r2", "r3"]
    line = tracking_status({"r1": 0.1249, "r0": 0.031, "r3": float("nan")}, names)
    assert line == "r0 0.03 m r1 0.12 m r2 - r3 -"
    assert tracking_status({}, ["red"]) == "red -"
    assert tracking_status({"red": 12.345}, ["red"]) == "red 12.35 m"
    many = tracking_status({f"r{i}": 0.01 * i for i in range(100)}, [f"r{i}" for i in range(100)])
    assert len(many.split(" m ")) == 100 and "\n" not in many and len(many) < 11 * 100


def test_robot_without_perimeter_has_no_tracking_error():
    """A robot never heard of (or stale) is absent from the errors: ``-`` in the status."""
    core = _core(CFG.replace('[[perimeters]]\nname = "B"\n', ""))
    core.perimeter("A", pc.circle(n=40, radius=2.0), now=0.0)
    veh, pose = pc.Unicycle(), np.array([[2.0, 0.0, np.pi / 2]])  # on the circle
    for k in range(60):
        out = _feed(core, 0.05 * k, {"red": pose[0]})
        pose = veh.step(pose, np.array([out.commands["red"]]), 0.05)
    assert out.assignment == {"red": "A"} and set(out.errors) == {"red"}
    assert out.errors["red"] < 0.05
    assert tracking_status(out.errors, core.config.robot_names).startswith("red 0.0")
    assert tracking_status(out.errors, core.config.robot_names).endswith(" m blue -")
    out = core.tick(3.0 + 1.0)  # red's odometry is 1 s old: stale, no longer tracking
    assert out.stale == ("red",) and out.errors == {}
