"""Tracking laws for moving boundaries in the world (perimctl.navigation.moving)."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.navigation.gvf import GVFConfig

SCENE = textwrap.dedent(
    """\
    [simulation]
    duration = 8.0
    dt = 0.05

    [controller]
    {controller}

    [[robots]]
    name = "a"
    pose = [2.0, 0.0, 1.5707963267948966]

    [[perimeters]]
    name = "P"
    shape = {{ kind = "circle", radius = 2.0, n = 60 }}
    {motion}
    """
)


def _scenario(tmp_path, controller: str = "", motion: str = "") -> pc.Scenario:
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(controller=controller, motion=motion))
    return pc.load_scenario(path)


@pytest.mark.parametrize(
    "law, cls",
    [("thesis", pc.TangentLinearController), ("tangent_ff", pc.BoundaryFeedforwardController),
     ("gvf", pc.GuidingFieldController)],
)  # fmt: skip
def test_the_scenario_law_picks_the_controller(tmp_path, law, cls):
    sc = _scenario(tmp_path, f'law = "{law}"\nboundary_smoothing = 0.25\ngvf_gain = 2.0')
    w = pc.World.from_scenario(sc)
    assert type(w.controller) is cls
    if law == "tangent_ff":
        assert w.controller.estimator.smoothing == 0.25
    if law == "gvf":
        assert w.controller.config == GVFConfig(gain=2.0, heading_gain=2.0)


def test_tangent_ff_on_a_static_perimeter_is_the_thesis_law(tmp_path):
    """b = 0 on a static curve: the feed-forward law's run is the compiled thesis run."""
    base = pc.World.from_scenario(_scenario(tmp_path)).run()
    ff = pc.World.from_scenario(_scenario(tmp_path, 'law = "tangent_ff"')).run()
    assert_allclose(ff.poses, base.poses, atol=1e-9)
    assert_allclose(ff.commands, base.commands, atol=1e-9)


def test_tangent_ff_follows_a_growing_circle_better(tmp_path):
    motion = 'motion = { kind = "radial", rate = 0.1 }'
    err = {}
    for law in ("thesis", "tangent_ff"):
        res = pc.World.from_scenario(_scenario(tmp_path, f'law = "{law}"', motion)).run()
        t = res.time
        last = t > 5.0
        r = np.linalg.norm(res.poses[last, 0, :2], axis=1)
        radius = 2.0 + 0.1 * t[last]  # the circle's radius at those times
        err[law] = float(np.sqrt(np.mean((r - radius) ** 2)))
    assert err["thesis"] > 0.05  # the thesis law lags a growing boundary...
    assert err["tangent_ff"] < 0.3 * err["thesis"]  # ...the feed-forward removes most of it


def test_gvf_tracks_a_static_circle_within_the_limits(tmp_path):
    sc = _scenario(tmp_path, 'law = "gvf"').with_overrides(duration=20.0)
    w = pc.World.from_scenario(sc)
    res = w.run()
    r = np.linalg.norm(res.poses[res.time > 10.0, 0, :2], axis=1)
    assert_allclose(r, 2.0, atol=0.02)
    assert np.all(np.abs(res.commands[:, 0, 0]) <= 0.5 + 1e-12)
    assert np.all(np.abs(res.commands[:, 0, 1]) <= math.pi / 8 + 1e-12)
    # it moves along the curve at about the reference speed
    speed = np.abs(res.commands[res.time > 10.0, 0, 0])
    assert_allclose(np.median(speed), 0.3, atol=0.02)


class _Probe(pc.PerimeterAwareController):
    """A user's perimeter-aware law: records its hooks and contexts, drives the thesis law."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.contexts: list[pc.TrackingContext] = []
        self.inner = pc.TangentLinearController()

    def reset(self) -> None:
        self.calls.append("reset")

    def observe(self, t, perimeters, events):
        self.calls.append(f"observe {t:.2f} {sorted(perimeters)} {len(events)}")

    def command(self, poses, references, dt, *, robots, context):
        self.contexts.append(context)
        return self.inner.command(poses, references, dt)


def test_a_user_law_gets_its_declared_hooks_and_context(tmp_path):
    probe = _Probe()
    w = pc.World.from_scenario(_scenario(tmp_path).with_overrides(duration=1.0), controller=probe)
    state = w.reset()
    assert probe.calls[-2:] == ["reset", "observe 0.00 ['P'] 0"]
    state = w.step()
    ctx = probe.contexts[-1]
    assert ctx.names == ("P",) and ctx.perimeter(0).name == "P"
    assert_allclose(ctx.params, state.params, atol=0)  # the reference of the next step
    for _ in range(5):
        w.step()
    assert "observe 0.25 ['P'] 0" in probe.calls  # after each perimeter update


def test_gvf_restarts_its_coordinate_after_leaving_tracking():
    per = pc.Perimeter(pc.circle(n=60, radius=2.0), name="A", degree=3)
    ctrl = pc.GuidingFieldController()
    ref = np.array([[2.0, 0.0, np.pi / 2, 0.3, 0.15]])
    ctx = pc.TrackingContext(0.0, {"A": per}, ("A",), np.array([0.0]))
    ctrl.command(np.array([[2.0, 0.0, np.pi / 2]]), ref, 0.05, robots=np.array([3]), context=ctx)
    u0 = ctrl.coordinates()[3][1]
    # two steps later (it did not track at t = 0.05): from the closest point again
    ctx2 = pc.TrackingContext(0.1, {"A": per}, ("A",), np.array([0.25]))
    ctrl.command(np.array([[0.0, 2.0, np.pi]]), ref, 0.05, robots=np.array([3]), context=ctx2)
    u2 = ctrl.coordinates()[3][1]

    def wrapped(u: float) -> float:
        return float(np.mod(u + 0.5, 1.0) - 0.5)

    assert abs(wrapped(u0)) < 0.01 and abs(wrapped(u2 - 0.25)) < 0.01


@pytest.mark.parametrize(
    "make, match",
    [(lambda: pc.GuidingFieldController(sync_gain=-1), "gvf_sync_gain"),
     (lambda: pc.GuidingFieldController(config=1.0), "controller.gvf"),
     (lambda: pc.GuidingFieldController(v_max=0.0), "controller.v_max"),
     (lambda: pc.BoundaryFeedforwardController(schedule=1.0), "controller.schedule"),
     (lambda: pc.BoundaryFeedforwardController(smoothing=-2), "boundary_smoothing")],
)  # fmt: skip
def test_bad_parameters(make, match):
    with pytest.raises(pc.InputError, match=match):
        make()


def test_cbf_scenario_key_builds_the_filter(tmp_path):
    path = tmp_path / "cbf.toml"
    path.write_text(
        SCENE.format(controller="", motion="")
        + '\n[navigation.avoidance]\nkind = "cbf"\ngamma = 3.0\nweights = [1.0, 0.2]\n'
    )
    sc = pc.load_scenario(path)
    assert sc.avoidance_kind == "cbf"
    assert sc.tracker_config().avoidance is None  # (the potential field is off)
    w = pc.World.from_scenario(sc)
    assert isinstance(w.avoidance, pc.CBFSafetyFilter)
    assert w.avoidance.config == pc.CBFConfig(gamma=3.0, weights=(1.0, 0.2))
    w.run()
    assert w.avoidance.stats.steps > 0


@pytest.mark.parametrize("law", [pc.BoundaryFeedforwardController, pc.GuidingFieldController])
def test_the_unicycle_laws_refuse_another_vehicle(law):
    w = pc.World.from_scenario(
        pc.grid_scenario(1, duration=1.0)
    )  # its perimeters, with a drone team
    team = pc.Team(w.team.poses, vehicle=pc.Drone(v_max=0.5))
    with pytest.raises(pc.InputError, match=r"^controller: the built-in controller commands"):
        pc.World(w.perimeters, team, controller=law())
