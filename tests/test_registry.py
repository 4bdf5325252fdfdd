"""The registry of parts: lookup, the built-ins under their scenario names, their keys, and a
plug-in distribution whose parts a scenario file names."""

from __future__ import annotations

import dataclasses
import inspect
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import perimctl as pc
from perimctl.registry import KINDS, REGISTRY, Registry, setting

ROOT = Path(__file__).resolve().parents[1]

#: The names a scenario file gives the package's parts, by kind.
BUILTIN = {
    "vehicle": ("unicycle", "drone", "car"),
    "controller": ("thesis", "tangent_ff", "gvf"),
    "transit": ("straight", "hazard_aware"),
    "allocation": ("greedy", "optimal", "patrol_sequence", "patrol_tour", "patrol"),
    "avoidance": ("potential", "cbf"),
    "motion": ("static", "noise", "random_walk", "radial", "morph", "pinch"),
    "shape": ("circle", "ellipse", "star", "rough_circle", "dumbbell", "complex_shape"),
}


# --------------------------------------------------------------------------- lookup


def test_lookup_gives_the_part_where_it_is_defined():
    drone = REGISTRY.get("vehicle", "drone")
    assert drone.factory is pc.Drone and drone.origin == "perimctl"
    assert [f.name for f in drone.fields()] == ["lag"] and drone.context == ("v_max",)
    assert drone.build(drone.keys(lag=0.3), {"v_max": 0.8, "w_max": 1.0}) == pc.Drone(
        v_max=0.8, lag=0.3
    )
    greedy = REGISTRY.get("allocation", "greedy")
    assert greedy.factory is pc.GreedyAllocation and greedy.context == ("travel",)
    assert REGISTRY.get("shape", "star").factory is pc.star
    assert REGISTRY.get("motion", "radial").factory is pc.RadialMotion
    assert REGISTRY.get("avoidance", "potential").factory is pc.AvoidanceConfig
    assert REGISTRY.get("avoidance", "cbf").factory is pc.CBFConfig
    assert ("vehicle", "car") in REGISTRY and ("vehicle", "boat") not in REGISTRY
    assert all("\n" not in p.summary and p.summary for p in REGISTRY.parts())


def test_unknown_names_and_kinds_are_one_line_listing_the_registered_names():
    msg = r"^vehicle: no part named 'hovercraft' \(registered: 'unicycle', 'drone', 'car'\)$"
    with pytest.raises(pc.InputError, match=msg):
        REGISTRY.get("vehicle", "hovercraft")
    with pytest.raises(pc.InputError, match=r"^avoidance: no part named 'magic' \(registered: "
                       r"'potential', 'cbf'\)$"):  # fmt: skip
        REGISTRY.get("avoidance", "magic")
    msg = (r"^kind: must be one of 'vehicle', 'controller', 'transit', 'allocation', "
           r"'avoidance', 'motion', 'shape', got 'robot'$")  # fmt: skip
    with pytest.raises(pc.InputError, match=msg):
        REGISTRY.names("robot")


def test_every_builtin_is_registered_under_its_scenario_name():
    for kind, names in BUILTIN.items():
        assert REGISTRY.names(kind) == names, kind
        assert KINDS[kind].default in (*names, "")
        assert {p.origin for p in REGISTRY.parts(kind)} == {"perimctl"}
    # every shape generator but the callable one is a shape kind, itself the factory
    assert set(REGISTRY.names("shape")) == set(pc.perimeter.shapes.__all__) - {"radial_shape"}
    for name in REGISTRY.names("shape"):
        assert REGISTRY.get("shape", name).factory is getattr(pc.perimeter.shapes, name)


def test_a_kind_s_default_is_the_scenario_default():
    def default(cls, name):
        return next(f.default for f in dataclasses.fields(cls) if f.name == name)

    assert KINDS["vehicle"].default == default(pc.RobotStart, "model")
    assert KINDS["controller"].default == default(pc.ControllerSettings, "law")
    assert KINDS["transit"].default == default(pc.TransitSettings, "transit")
    assert KINDS["allocation"].default == default(pc.AllocationSettings, "strategy")
    sc = pc.load_scenario("single_circle")
    assert KINDS["avoidance"].default == sc.avoidance_kind
    assert sc.perimeters[0].motion == () and KINDS["motion"].default == "static"


@pytest.mark.parametrize("name", sorted(pc.list_scenarios()))
def test_the_builtin_scenarios_name_registered_parts_and_get_them(name):
    sc = pc.load_scenario(name)
    for r in sc.robots:
        assert r.model in REGISTRY.names("vehicle")
    assert sc.controller.law in REGISTRY.names("controller")
    assert sc.allocation.strategy in REGISTRY.names("allocation")
    assert sc.transit in REGISTRY.names("transit")
    for p in sc.perimeters:
        assert p.shape is None or p.shape.kind in REGISTRY.names("shape")
        assert all(m.kind in REGISTRY.names("motion") for m in p.motion)
    world = pc.World.from_scenario(sc)
    policy = REGISTRY.get("allocation", sc.allocation.strategy)
    if policy.factory is not pc.allocation.keys.patrol:  # (patrol: a function of the class)
        assert isinstance(world.allocation, policy.factory)


def _signature_default(factory, name):
    params = inspect.signature(factory).parameters
    assert name in params, (factory, name)
    return params[name].default


def _parts():
    return [pytest.param(p, id=f"{p.kind}.{p.name}") for p in REGISTRY.parts()]


@pytest.mark.parametrize("part", _parts())
def test_keys_class_defaults_are_the_factory_signature_defaults(part):
    """A key's default is the factory's keyword default (or, for a choice with aliases, an
    alias of it: the allocation's ``team = "shared"`` is the class's ``"divide"``)."""
    for f in part.fields():
        want = _signature_default(part.factory, f.name)
        if f.default is dataclasses.MISSING:
            assert want is inspect.Parameter.empty, (part.name, f.name)
            continue
        got = f.default
        alias = dict(f.metadata["key"].aliases).get(got)
        assert got == want or alias == want or (isinstance(want, tuple) and tuple(got) == want), (
            part.name, f.name,
        )  # fmt: skip
    for name in (*part.context, *part.preset):  # the run values and presets are its keywords
        _signature_default(part.factory, name)
    assert dataclasses.is_dataclass(part.keys) and part.keys.__dataclass_params__.frozen


def test_a_vehicle_is_built_with_its_keys_and_the_robot_s_speed():
    text = textwrap.dedent(
        """\
        [robot]
        v_max = 0.6
        [[robots]]
        pose = [0.0, -4.0, 0.0]
        model = "car"
        wheelbase = 0.35
        [[robots]]
        pose = [0.0, 5.0, 0.0]
        model = "drone"
        v_max = 0.45
        lag = 0.2
        [[perimeters]]
        shape = { kind = "circle", radius = 2.0, n = 40 }
        """
    )
    sc = pc.scenario_from_toml(text, source="v.toml")
    car, drone = (r.vehicle(sc.robot) for r in sc.robots)
    assert car == pc.Car(wheelbase=0.35, v_max=0.6)
    assert drone == pc.Drone(v_max=0.45, lag=0.2)
    assert sc.robots[0].wheelbase == 0.35 and sc.robots[0].steer_max == 0.6  # (its default)
    assert sc.robots[1].params == (("lag", 0.2),)
    # a part's keys are keywords of the record's constructor (and of dataclasses.replace)
    fast = dataclasses.replace(sc.robots[1], lag=0.1, v_max=0.4)
    assert fast.params == (("lag", 0.1),) and fast.vehicle(sc.robot) == pc.Drone(0.4, 0.1)
    alloc = dataclasses.replace(pc.AllocationSettings(), team="multiply")
    assert (alloc.team, alloc.method, alloc.params) == ("multiply", "rank", (("team", "multiply"),))
    with pytest.raises(TypeError, match="unexpected keyword argument 'wheels'"):
        pc.RobotStart("a", "red", (0.0, 0.0, 0.0), wheels=4)


# --------------------------------------------------------------------------- registering


@dataclasses.dataclass(frozen=True)
class _SpinKeys:
    rate: float = setting(0.1, "turn rate", unit="rad/s", gt=0)


def _spin(rate=0.1):
    """Rotation about the origin."""
    return ("spin", rate)


def test_registering_checks_the_part_in_one_line():
    reg = Registry()
    reg.add("motion", "spin", _spin, keys=_SpinKeys)
    assert reg.get("motion", "spin").summary == "Rotation about the origin"
    reg.add("motion", "spin", _spin, keys=_SpinKeys)  # the same factory again: a no-op
    cases = [
        (("boat", "spin", _spin), {}, r"^registry\.kind: must be one of 'vehicle'"),
        (("motion", "Spin", _spin), {}, r"^motion name: must be lower-case snake_case"),
        (("motion", "spin", lambda: 0), {"summary": "x"},
         r"^motion 'spin': is registered already \(by test_registry\); choose another name$"),
        (("motion", "odd", _spin), {"keys": dict}, r"keys must be a frozen dataclass"),
        (("motion", "odd", _spin), {"keys": _SpinKeys, "context": ("v_max",)},
         r"^motion 'odd': no run value 'v_max' for a motion \(known: none\)$"),
        (("vehicle", "odd", _spin), {"keys": _SpinKeys, "context": ("rate",)},
         r"no run value 'rate' for a vehicle \(known: 'v_max', 'w_max', 'radius'\)"),
        (("motion", "odd", lambda: 0), {}, r"^motion 'odd': needs a summary"),
    ]  # fmt: skip

    @dataclasses.dataclass(frozen=True)
    class Loose:
        rate: float = 0.1  # no KeyInfo

    cases.append((("motion", "odd", _spin), {"keys": Loose}, r"key Loose\.rate has no KeyInfo"))
    for args, kw, msg in cases:
        with pytest.raises(pc.InputError, match=msg):
            reg.add(*args, **kw)
    assert reg.names("motion") == ("spin",)


def test_temporary_forgets_and_fork_is_independent():
    with REGISTRY.temporary() as reg:
        reg.add("motion", "spin", _spin, keys=_SpinKeys)
        assert "spin" in REGISTRY.names("motion")
    assert "spin" not in REGISTRY.names("motion")
    mine = REGISTRY.fork()
    mine.add("motion", "spin", _spin, keys=_SpinKeys)
    assert ("motion", "spin") in mine and ("motion", "spin") not in REGISTRY
    assert mine.get("vehicle", "car") is REGISTRY.get("vehicle", "car")


def test_importing_perimctl_and_the_registry_imports_no_part_module():
    code = (
        "import json, sys\nimport perimctl as pc\npc.register, pc.REGISTRY\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('perimctl'))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    loaded = set(json.loads(out.stdout.splitlines()[-1]))
    assert "perimctl.registry" in loaded
    assert loaded.isdisjoint(pc.registry.BUILTINS), sorted(loaded & set(pc.registry.BUILTINS))


# --------------------------------------------------------------------------- a plug-in

PLUGIN = '''
"""A distribution's parts: a quadrotor, its tracking law and transit, and a policy."""
import dataclasses

import numpy as np

import perimctl as pc
from perimctl.registry import setting


@dataclasses.dataclass(frozen=True)
class QuadrotorKeys:
    drag: float = setting(0.0, "linear drag: the velocity is the command / (1 + drag)",
                          ge=0, le=10)


class Quadrotor:
    """x' = v_x / (1 + drag), y' = v_y / (1 + drag); |command| <= v_max."""

    input_names = ("vx", "vy")

    def __init__(self, v_max=0.5, drag=0.0):
        if not 0 <= drag <= 10:
            raise pc.InputError("Quadrotor.drag", f"must be in [0, 10], got {drag}")
        self.v_max, self.drag = float(v_max), float(drag)

    def saturate(self, commands):
        speed = np.hypot(commands[:, 0], commands[:, 1])
        return commands * np.minimum(1.0, self.v_max / np.maximum(speed, 1e-300))[:, None]

    def step(self, poses, commands, dt):
        new = np.array(poses, dtype=float)
        vel = np.asarray(commands, dtype=float) / (1.0 + self.drag)
        new[:, :2] += dt * vel
        moving = np.hypot(vel[:, 0], vel[:, 1]) > 1e-9
        new[moving, 2] = np.arctan2(vel[moving, 1], vel[moving, 0])
        return new


@dataclasses.dataclass(frozen=True)
class PullKeys:
    pull: float = setting(1.5, "gain of the pull towards the reference", unit="1/s", gt=0)


class QuadTrack:
    """The reference's velocity along the tangent plus a pull towards it."""

    def __init__(self, pull=1.5):
        self.pull = pull

    def command(self, poses, references, dt):
        th = references[:, 2]
        along = references[:, 3:4] * np.column_stack([np.cos(th), np.sin(th)])
        return along + self.pull * (references[:, :2] - poses[:, :2])


class QuadDirect:
    """Straight at the entry point."""

    def command(self, poses, goals, *, dt, perimeters):
        return 2.0 * (goals[:, :2] - poses[:, :2])


@dataclasses.dataclass(frozen=True)
class RankKeys:
    rank: int = setting(0, "every robot covers its rank-th nearest perimeter (0: nearest)",
                        ge=0)


class MyPolicy:
    """Each robot to its rank-th nearest perimeter; the thesis's rule at merges and splits."""

    def __init__(self, rank=0):
        self.rank = rank

    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        base = pc.allocate_robots(positions, list(perimeters), v_max=v_max,
                                  robot_ids=robot_ids)
        d = np.column_stack([p.closest_point(positions).distance for p in perimeters])
        k = min(self.rank, len(perimeters) - 1)
        order = np.argsort(d, axis=1)[:, k]
        return dataclasses.replace(base, assignment=tuple(perimeters[j].name for j in order))

    def reallocate(self, previous, positions, perimeters, events, *, v_max):
        return pc.reallocate(previous, positions, list(perimeters), events, v_max=v_max)


def register(registry):
    registry.add("vehicle", "quadrotor", Quadrotor, keys=QuadrotorKeys, context=("v_max",))
    registry.add("controller", "quad_track", QuadTrack, keys=PullKeys)
    registry.add("transit", "quad_direct", QuadDirect)
    registry.add("allocation", "my_policy", MyPolicy, keys=RankKeys)
'''

SCENE = """\
# Two quadrotors of a plug-in, tracking with its law, sent to the perimeter its policy picks.
[simulation]
duration = 25.0
[controller]
law = "quad_track"
pull = 2.5
[navigation]
transit = "quad_direct"
avoidance = false
[allocation]
strategy = "my_policy"
{rank}
[[robots]]
name = "q0"
model = "quadrotor"
drag = 0.25
pose = [-0.5, -3.0, 0.0]
[[robots]]
name = "q1"
model = "quadrotor"
drag = 0.25
pose = [0.5, -3.0, 0.0]
[[perimeters]]
name = "near"
shape = {{ kind = "circle", radius = 1.5, n = 40 }}
[[perimeters]]
name = "far"
shape = {{ kind = "circle", radius = 1.5, n = 40, center = [6.0, 0.0] }}
"""


def _distribution(root: Path, name: str) -> None:
    """A distribution ``name`` in ``root``: its module and its .dist-info with the entry
    point of group ``perimctl.parts``."""
    (root / f"{name}.py").write_text(PLUGIN, encoding="utf-8")
    info = root / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[perimctl.parts]\nparts = {name}:register\n")


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The registry, in a temporary scope, with a plug-in distribution on ``sys.path``."""
    name = "perimctl_test_quadparts"
    _distribution(tmp_path, name)
    with REGISTRY.temporary() as reg:
        monkeypatch.syspath_prepend(str(tmp_path))
        try:
            yield reg
        finally:
            sys.modules.pop(name, None)


def test_a_plugin_s_parts_are_named_by_a_scenario_and_used_with_its_keys(plugin):
    sc = pc.scenario_from_toml(SCENE.format(rank="rank = 1"), source="quad.toml")
    quad = plugin.get("vehicle", "quadrotor")
    assert quad.origin == "perimctl_test_quadparts" and plugin.names("vehicle")[-1] == "quadrotor"
    assert [r.params for r in sc.robots] == [(("drag", 0.25),)] * 2
    world = pc.World.from_scenario(sc)
    res = world.run()
    # the plug-in's parts, with the file's keys
    models = world.team.vehicle.vehicles
    assert [type(m).__name__ for m in models] == ["Quadrotor"] * 2
    assert [(m.drag, m.v_max) for m in models] == [(0.25, 0.5)] * 2
    assert type(world.controller).__name__ == "QuadTrack" and world.controller.pull == 2.5
    assert type(world.allocation).__name__ == "MyPolicy" and world.allocation.rank == 1
    # rank 1: both robots sent to their second-nearest perimeter
    assert [res.assigned_id(0, r) for r in range(2)] == ["far", "far"]
    # the run moved the robots with the drag: displacement = dt * command / (1 + drag)
    step = np.diff(res.poses[:, :, :2], axis=0)
    np.testing.assert_allclose(step, res.dt * res.commands[:-1] / 1.25, atol=1e-12)
    assert bool((res.phase[-1] == res.phase_code("tracking")).all())
    # the key left out: the policy's default (rank 0, the nearest perimeter)
    near = pc.World.from_scenario(pc.scenario_from_toml(SCENE.format(rank=""), source="q.toml"))
    assert near.allocation.rank == 0
    assert [near.run(duration=1.0).assigned_id(0, r) for r in range(2)] == ["near", "near"]


def test_a_plugin_s_keys_are_checked_and_listed(plugin):
    bad = SCENE.format(rank="rank = -1")
    msg = r"^q\.toml: allocation\.rank: must be >= 0, got -1$"
    with pytest.raises(pc.ScenarioError, match=msg):
        pc.scenario_from_toml(bad, source="q.toml")
    bad = SCENE.format(rank="").replace("drag = 0.25", "drag = 20.0", 1)
    with pytest.raises(pc.ScenarioError, match=r"^q\.toml: robots\[0\]\.drag: must be in "
                       r"\[0, 10\], got 20$"):  # fmt: skip
        pc.scenario_from_toml(bad, source="q.toml")
    bad = SCENE.format(rank="").replace("drag = 0.25", "drg = 0.25", 1)
    with pytest.raises(pc.ScenarioError, match=r"^q\.toml: robots\[0\]\.drg: unknown key"):
        pc.scenario_from_toml(bad, source="q.toml")
    keys = {k: m for k, _, _, m in pc.sim.scenario.keys.scenario_keys()}
    assert keys["robots[i].drag"].startswith("quadrotor: linear drag")
    assert keys["allocation.rank"].startswith("my_policy: every robot")
    assert "my_policy: Each robot to its rank-th nearest perimeter" in keys["allocation.strategy"]


def test_the_plugin_is_forgotten_with_its_scope(tmp_path, monkeypatch):
    name = "perimctl_test_quadparts"
    _distribution(tmp_path, name)
    try:
        with REGISTRY.temporary():
            monkeypatch.syspath_prepend(str(tmp_path))  # (found at the next lookup)
            assert REGISTRY.names("allocation")[-1] == "my_policy"
            with REGISTRY.temporary():  # (a nested scope keeps what its outer one found)
                assert "quadrotor" in REGISTRY.names("vehicle")
            assert "quadrotor" in REGISTRY.names("vehicle")
        assert "my_policy" not in REGISTRY.names("allocation")  # (still on sys.path)
    finally:
        sys.modules.pop(name, None)


def test_a_broken_plugin_is_one_line_naming_its_entry_point(tmp_path, monkeypatch):
    info = tmp_path / "perimctl_test_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: perimctl_test_broken\n"
                                   "Version: 0.1\n")  # fmt: skip
    (info / "entry_points.txt").write_text("[perimctl.parts]\nbroken = no_such_module:register\n")
    with REGISTRY.temporary():
        monkeypatch.syspath_prepend(str(tmp_path))
        with pytest.raises(pc.InputError) as err:
            REGISTRY.names("vehicle")
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("entry point 'broken' = 'no_such_module:register' "
                                              "of perimctl_test_broken (perimctl.parts): cannot "
                                              "be loaded: ModuleNotFoundError")  # fmt: skip


# --------------------------------------------------------------------------- scenario names


GOOD = textwrap.dedent(
    """\
    [controller]
    law = "thesis"
    [navigation]
    transit = "straight"
    [navigation.avoidance]
    kind = "potential"
    [allocation]
    strategy = "greedy"
    [[robots]]
    model = "unicycle"
    pose = [0.0, -4.0, 0.0]
    [[perimeters]]
    shape = { kind = "circle", radius = 2.0, n = 40 }
    motion = { kind = "static" }
    """
)


@pytest.mark.parametrize(
    ("kind", "old", "new", "key"),
    [
        ("vehicle", 'model = "unicycle"', 'model = "hovercraft"', "robots[0].model"),
        ("controller", 'law = "thesis"', 'law = "pid"', "controller.law"),
        ("transit", 'transit = "straight"', 'transit = "teleport"', "navigation.transit"),
        ("avoidance", 'kind = "potential"', 'kind = "magic"', "navigation.avoidance.kind"),
        ("allocation", 'strategy = "greedy"', 'strategy = "random"', "allocation.strategy"),
        ("motion", 'kind = "static"', 'kind = "spin"', "perimeters[0].motion.kind"),
        ("shape", 'kind = "circle"', 'kind = "blob"', "perimeters[0].shape.kind"),
    ],
)
def test_an_unknown_part_in_a_file_is_one_line_listing_the_registered_names(kind, old, new,
                                                                            key):  # fmt: skip
    pc.scenario_from_toml(GOOD, source="g.toml")
    assert GOOD.count(old) == 1
    names = ", ".join(map(repr, BUILTIN[kind]))
    got = new.split('"')[1]
    with pytest.raises(pc.ScenarioError) as err:
        pc.scenario_from_toml(GOOD.replace(old, new), source="g.toml")
    assert str(err.value) == f"g.toml: {key}: must be one of {names}, got {got!r}"


def test_keys_of_other_parts_of_a_shared_table_are_checked_and_left_to_them():
    # [controller] holds the keys of every law (a study may sweep the law): checked, unused
    text = GOOD.replace('law = "thesis"', 'law = "thesis"\ngvf_gain = 2.0')
    sc = pc.scenario_from_toml(text, source="g.toml")
    assert sc.controller.params == (("gvf_gain", 2.0),)
    assert type(pc.World.from_scenario(sc).controller) is pc.TangentLinearController
    with pytest.raises(pc.ScenarioError, match=r"^g\.toml: controller\.gvf_gain: must be in "):
        pc.scenario_from_toml(text.replace("2.0", "-2.0"), source="g.toml")
    # a {kind = ...} table holds its kind's keys only
    with pytest.raises(pc.ScenarioError, match=r"navigation\.avoidance\.gamma: unknown key"):
        pc.scenario_from_toml(GOOD.replace('"potential"', '"potential"\ngamma = 2.0'),
                              source="g.toml")  # fmt: skip
