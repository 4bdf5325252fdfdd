"""The step plan: which part runs compiled and which in Python, decided once per world."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

import perimctl as pc


def _circle_world(**kw):
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=3.14)
    return pc.World(pset, pc.Team([[5.0, 0.0, np.pi], [-5.0, 0.0, 0.0]]), dt=0.05, **kw)


class PlainLaw:
    """The Controller protocol alone: no base class, no hooks."""

    def __init__(self):
        self.rows = 0

    def command(self, poses, references, dt):
        self.rows += len(poses)
        return pc.TangentLinearController().command(poses, references, dt)


class PlainTransit:
    def command(self, poses, goals, *, dt, perimeters):
        return pc.StraightLineTransit().command(poses, goals, dt=dt, v_max=0.5)


def test_the_thesis_parts_are_one_compiled_call():
    plan = pc.World.from_scenario(pc.load_scenario("single_circle")).plan
    assert plan.fused and not plan.compiled_without_transit
    assert [p.kind for p in plan.parts] == [
        "vehicle", "controller", "transit", "avoidance", "allocation"
    ]
    assert [p.compiled for p in plan.parts] == [True, True, True, True, False]
    assert plan.robot is not None and plan.avoid_config is not None and plan.swaps


def test_a_plain_part_gets_the_declared_hooks_and_runs_in_python():
    law = PlainLaw()
    world = _circle_world(controller=law)
    plan = world.plan
    assert not plan.fused and not plan.controller.compiled
    assert plan.controller.part is law and isinstance(plan.controller.hooks, pc.ControllerBase)
    assert plan.controller.hooks is not law  # (the default hooks around it)
    mine = world.run(duration=20.0)
    ref = _circle_world().run(duration=20.0)
    tracked = int((ref.phase == 2).sum())
    assert tracked > 0 and law.rows == tracked  # asked for exactly the tracking rows
    # the thesis's law through numpy, behind the default hooks: the kernel's run to rounding
    np.testing.assert_allclose(mine.poses, ref.poses, rtol=0, atol=1e-9)


def test_a_part_that_derives_from_its_base_is_its_own_hooks():
    plan = _circle_world(transit=pc.HazardAwareTransit()).plan
    assert plan.transit.hooks is plan.transit.part
    assert plan.compiled_without_transit and not plan.transit.compiled


@pytest.mark.parametrize(
    ("kw", "fused", "without_transit"),
    [
        ({}, True, False),
        ({"transit": PlainTransit()}, False, True),
        ({"controller": PlainLaw()}, False, False),
        ({"avoidance": None}, True, False),
        ({"avoidance": pc.CBFConfig()}, False, False),
    ],
)
def test_the_plan_follows_the_parts(kw, fused, without_transit):
    plan = _circle_world(**kw).plan
    assert (plan.fused, plan.compiled_without_transit) == (fused, without_transit)
    if "avoidance" in kw and kw["avoidance"] is None:
        assert plan.avoidance is None and plan.avoid_config is None
    if isinstance(kw.get("avoidance"), pc.CBFConfig):
        assert isinstance(plan.avoidance.hooks, pc.CBFSafetyFilter)
        assert not plan.avoidance.compiled


def test_a_mixed_team_runs_its_parts_in_python():
    plan = pc.World.from_scenario(pc.load_scenario("exp7_mixed")).plan
    assert not plan.fused and plan.vehicle.name == "Fleet"
    assert plan.controller.name == "FleetController" and not plan.controller.compiled
    df = plan.to_dataframe()
    assert df.loc["vehicle", "robots"] == 4 and not df["compiled"].any()


def test_the_plan_prints_one_row_per_part():
    text = str(_circle_world(transit=PlainTransit()).plan)
    lines = text.splitlines()
    assert lines[0].split() == ["part", "type", "runs", "robots"]
    assert lines[3].split() == ["transit", "PlainTransit", "python", "2"]
    assert lines[-1] == "step: compiled navigation; compiled commands while nobody is in transit"


class CountingTransit(PlainTransit):
    def __init__(self):
        self.calls = 0

    def command(self, poses, goals, *, dt, perimeters):
        self.calls += 1
        return super().command(poses, goals, dt=dt, perimeters=perimeters)


def test_steps_without_transit_are_the_fused_kernels_steps():
    """A world whose only own part is its planner takes the kernel's steps while nobody is
    in transit, decided before any command: robots that start on their curve never ask
    the planner, and the run is the fused kernel's to the last bit."""
    on_curve = pc.Team([[3.0, 0.0, np.pi / 2], [-3.0, 0.0, -np.pi / 2]])
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)

    def world(**kw):
        pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=3.14)
        return pc.World(pset, on_curve, dt=0.05, **kw)

    planner = CountingTransit()
    ref, mine = world().run(duration=6.0), world(transit=planner).run(duration=6.0)
    assert (ref.phase[1:] == 2).all() and planner.calls == 0
    np.testing.assert_array_equal(mine.poses, ref.poses)
    np.testing.assert_array_equal(mine.commands, ref.commands)
    # and a robot that needs transit is driven by the planner in that very step
    off = pc.Team([[6.0, 0.0, np.pi], [-3.0, 0.0, -np.pi / 2]])
    pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=3.14)
    pc.World(pset, off, dt=0.05, transit=planner).run(duration=0.05)
    assert planner.calls == 2  # the first step and the final row


def test_the_simulator_never_probes_a_part():
    """Parts declare their interface: perimctl.sim neither inspects signatures nor looks
    attributes of parts up with getattr/hasattr (the bases' declared hooks are called)."""
    import ast
    from pathlib import Path

    root = Path(pc.__file__).parent / "sim"
    parts = ("controller", "transit", "planner", "allocation", "policy", "avoidance",
             "vehicle", "model", "law", "layer")  # fmt: skip
    found = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = [a.name for a in node.names]
                if "inspect" in names or getattr(node, "module", None) == "inspect":
                    found.append(f"{path.name}:{node.lineno}: imports inspect")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in ("getattr", "hasattr") and node.args):  # fmt: skip
                target = ast.unparse(node.args[0])
                if any(p in target for p in parts):
                    found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    assert found == []


@pytest.mark.parametrize(
    ("vehicle", "law"),
    [(pc.Unicycle(), "TangentLinearController"), (pc.Drone(), "FleetController"),
     (pc.Car(), "FleetController")],
)  # fmt: skip
def test_a_model_declares_whether_its_default_parts_are_designed(vehicle, law):
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=3.14)
    team = pc.Team([[5.0, 0.0, np.pi]], vehicle=vehicle)
    plan = pc.World(pset, team, dt=0.05).plan
    assert pc.VehicleBase.of(vehicle).designed_parts == (law == "FleetController")
    assert plan.controller.name == law


def test_a_mixed_teams_unicycles_take_the_kernels_thesis_law():
    """The fleet's law declares its unicycles' rows the thesis's: the compiled navigation
    computes them and the law is asked for the drone only; the run equals the one in which
    the law computes every row (to rounding: numpy against the kernel)."""
    from perimctl.navigation.fleet import FleetController

    class AllInPython(FleetController):
        asked: ClassVar[set[int]] = set()

        def thesis_rows(self, schedule, *, nonlinear):
            return np.zeros(0, dtype=np.int64)

        def command(self, poses, references, dt, *, robots=None, context=None):
            type(self).asked.update(int(r) for r in robots)
            return super().command(poses, references, dt, robots=robots, context=context)

    class Counting(FleetController):
        asked: ClassVar[set[int]] = set()

        def command(self, poses, references, dt, *, robots=None, context=None):
            type(self).asked.update(int(r) for r in robots)
            return super().command(poses, references, dt, robots=robots, context=context)

    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    fleet = pc.Fleet([pc.Unicycle(), pc.Drone()])
    team = pc.Team([[5.0, 0.0, np.pi], [-5.0, 0.0, 0.0]], vehicle=fleet)

    def run(law):
        pset = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=3.14)
        world = pc.World(pset, team, controller=law, dt=0.05)
        return world.plan, world.run(duration=25.0)

    plan, mine = run(Counting(fleet))
    assert plan.controller.kernel_robots.tolist() == [0] and plan.controller.runs == (
        "compiled 1, python 1")
    _, ref = run(AllInPython(fleet))
    assert (mine.phase[-1] == 2).all()
    assert Counting.asked == {1} and AllInPython.asked == {0, 1}
    np.testing.assert_allclose(mine.poses, ref.poses, rtol=0, atol=1e-9)
