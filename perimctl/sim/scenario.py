"""Scenario files: TOML text -> a validated, immutable :class:`Scenario`.

A scenario describes one simulation: the time grid, the robot team, the
tracking controller, the perimeter-representation parameters and the initial
perimeters with their motion models (thesis Ch. 3 pipeline, Ch. 4 set-up).
Files are read with the standard library's :mod:`tomllib`; every key, its unit
and its default is listed in :data:`SCENARIO_KEYS` (and in the README).

Layout of a file (every table and key is optional except ``[[robots]]`` and
``[[perimeters]]``)::

    # One-line description (the first comment line is what `perimctl scenarios` shows).
    [simulation]       # duration, dt, seed, snapshot_interval
    [robot]            # v_max, w_max, radius, fov_radius (shared by the whole team)
    [[robots]]         # name, colour, pose = [x, y, theta]   (one table per robot)
    [controller]       # xi, wn, reference_speed, vd_min, form
    [navigation]       # d_in, d_out, ..., [navigation.avoidance] (tracker settings)
    [allocation]       # strategy, method, team, swap_team, length, exit_swaps
    [perimeter]        # degree, n_calculated, merge_distance, split_delta, fov_area,
                       # update_interval
    [[perimeters]]     # name, samples = [[x, y], ...] | shape = {kind = ..., ...},
                       # motion = {kind = ..., ...} or a list of them (summed);
                       # kinds: static, random_walk, radial, morph, noise, pinch

Validation is complete before anything runs: unknown keys, wrong types or
lengths, non-positive steps and limits, overlapping start poses, perimeters
with duplicate or self-intersecting samples, a perimeter inside another and a
natural frequency ``wn`` not above the largest ``|w_d|`` the initial paths
need all raise :class:`ScenarioError`, whose message is one line
``<file>: <key path>: <problem>``.

Examples
--------
>>> import perimctl as pc
>>> sc = pc.load_scenario("single_circle")
>>> sc.name, len(sc.robots), sc.simulation.dt
('single_circle', 1, 0.05)
>>> "single_circle" in pc.list_scenarios()
True
>>> try:
...     pc.scenario_from_toml("[simulation]\\ndt = 0\\n", source="bad.toml")
... except pc.ScenarioError as err:
...     print(err)
bad.toml: simulation.dt: must be > 0, got 0
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = [
    "MOTION_KINDS",
    "SCENARIO_KEYS",
    "AllocationSettings",
    "ControllerSettings",
    "ModelSpec",
    "PerimeterSettings",
    "PerimeterSource",
    "RobotSettings",
    "RobotStart",
    "Scenario",
    "ScenarioError",
    "SimulationSettings",
    "grid_scenario",
    "list_scenarios",
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_toml",
]


class ScenarioError(InputError):
    """A scenario file is invalid.

    Parameters
    ----------
    source : str
        The file (or built-in name) the scenario came from.
    key : str
        Key path of the offending item, e.g. ``"robots[2].pose"`` (may be empty
        when the whole file is at fault).
    problem : str
        What is wrong, as a short phrase.
    """

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        super().__init__(f"{source}: {key}" if key else source, problem)


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class SimulationSettings:
    """``[simulation]``: the time grid.

    Attributes
    ----------
    duration : float
        Simulated time in s.
    dt : float
        Fixed step in s.
    seed : int
        Seed of every random source of the run (perimeter motion, split ties).
    snapshot_interval : float
        Perimeter samples are stored every this many simulated seconds (s),
        and additionally right after every merge or split.
    """

    duration: float = 60.0
    dt: float = 0.05
    seed: int = 0
    snapshot_interval: float = 5.0

    @property
    def n_steps(self) -> int:
        """Number of steps of ``dt`` that cover ``duration`` (rounded to nearest)."""
        return max(1, round(self.duration / self.dt))


@dataclass(frozen=True)
class RobotSettings:
    """``[robot]``: parameters shared by every robot of the team.

    Attributes
    ----------
    v_max : float
        Linear speed limit in m/s (thesis Ch. 4: 0.5).
    w_max : float
        Angular speed limit in rad/s (thesis Ch. 4: pi/8).
    radius : float
        Radius of the circle circumscribing a robot, m.
    fov_radius : float
        Field-of-view radius, m (its disc area is the default split threshold lambda).
    """

    v_max: float = 0.5
    w_max: float = math.pi / 8
    radius: float = 0.2
    fov_radius: float = 1.0


@dataclass(frozen=True)
class RobotStart:
    """One ``[[robots]]`` entry: identity and start pose of a robot."""

    name: str
    colour: str
    pose: tuple[float, float, float]


@dataclass(frozen=True)
class ControllerSettings:
    """``[controller]``: tracking controller design (thesis Eq. 3.17-3.22).

    Attributes
    ----------
    xi : float
        Damping of the designed closed-loop poles, in (0, 1).
    wn : float
        Natural frequency, rad/s; must exceed the largest |w_d| of the paths.
    reference_speed : float
        Speed of the reference point along the perimeter, m/s (0 < . < v_max).
    vd_min : float
        Floor on |v_d| in the gain schedule so k2 stays bounded, m/s.
    form : str
        Gain-schedule form: ``"corrected"`` (signed v_d) or ``"thesis"`` (|v_d|).
    """

    xi: float = 0.7
    wn: float = 1.0
    reference_speed: float = 0.3
    vd_min: float = 0.05
    form: str = "corrected"


@dataclass(frozen=True)
class PerimeterSettings:
    """``[perimeter]``: B-spline and merge/split parameters (thesis Sec. 3.1).

    Attributes
    ----------
    degree : int
        B-spline degree (thesis: 20; >= 3 for C2 paths).
    n_calculated : int
        Number of calculated samples per perimeter (thesis: 1000).
    merge_distance : float
        Perimeters whose samples come closer than this merge, m.
    split_delta : float
        A gap between neighbouring samples wider than this may split, m.
    fov_area : float
        lambda: both split pieces must enclose more than this area, m^2
        (default: the field-of-view disc, pi * fov_radius^2).
    update_interval : float
        The perimeters (motion, refit, merge, split) are advanced every this
        many seconds, rounded to a whole number of steps ``dt`` (at least one).
        Boundaries move much slower than robots (Eq. 3.2), so a perception
        rate of a few hertz changes the curves by millimetres per update while
        dividing the cost of the perimeter pipeline; set it to ``dt`` to update
        at every step.
    """

    degree: int = 20
    n_calculated: int = 1000
    merge_distance: float = 0.5
    split_delta: float = 0.5
    fov_area: float = math.pi
    update_interval: float = 0.25

    def update_every(self, dt: float) -> int:
        """Steps between perimeter updates for a step ``dt`` (>= 1)."""
        return max(1, round(self.update_interval / dt))


@dataclass(frozen=True)
class AllocationSettings:
    """``[allocation]``: task assignment (thesis Sec. 3.2, 3.3.5; see perimctl.allocation).

    Attributes
    ----------
    strategy : str
        ``"greedy"`` (Algorithm 5) or ``"optimal"`` (assignment baseline).
    method : str
        Greedy rule: ``"rank"`` (the text of Sec. 3.2.4) or ``"list"`` (Algorithm 5 as printed).
    team : str
        N convention of Eq. 3.7 in (re)allocations: ``"printed"`` (C_e grows with N)
        or ``"shared"`` (C_e / N).
    swap_team : str
        N convention of the exit-point swap decision (``"shared"`` reproduces Exp. 3).
    length : str
        Perimeter length used in C_e: ``"polyline"`` (Eq. 3.4) or ``"spline"`` (arc length).
    exit_swaps : bool
        Whether robots consider swapping perimeters at exit points (Sec. 3.3.5).
    """

    strategy: str = "greedy"
    method: str = "rank"
    team: str = "printed"
    swap_team: str = "shared"
    length: str = "polyline"
    exit_swaps: bool = True


@dataclass(frozen=True)
class ModelSpec:
    """A ``{kind = "...", ...}`` table naming a shape generator or a motion model.

    Attributes
    ----------
    kind : str
        The generator / model name.
    params : tuple of (str, value)
        Its keyword arguments, in file order (lists become tuples).
    """

    kind: str
    params: tuple[tuple[str, Any], ...] = ()

    def kwargs(self) -> dict[str, Any]:
        """The parameters as a fresh keyword-argument dict."""
        return {k: _thaw(v) for k, v in self.params}


@dataclass(frozen=True, eq=False)
class PerimeterSource:
    """One ``[[perimeters]]`` entry.

    Attributes
    ----------
    name : str
        Perimeter id (also the id the perimeter set uses).
    samples : numpy.ndarray
        (n, 2) initial knot samples, read-only (given explicitly or generated
        from ``shape``).
    shape : ModelSpec or None
        The shape generator the samples came from, if any.
    motion : tuple of ModelSpec
        Motion models, composed in order (empty: static).
    """

    name: str
    samples: np.ndarray = field(repr=False)
    shape: ModelSpec | None = None
    motion: tuple[ModelSpec, ...] = ()


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring for the file layout).

    Use :func:`load_scenario` (file or built-in name), :func:`scenario_from_toml`
    or :func:`scenario_from_dict` to build one; they validate everything.
    """

    name: str
    source: str
    description: str
    simulation: SimulationSettings
    robot: RobotSettings
    robots: tuple[RobotStart, ...]
    controller: ControllerSettings
    perimeter: PerimeterSettings
    perimeters: tuple[PerimeterSource, ...]
    navigation: tuple[tuple[str, Any], ...] = ()
    allocation: AllocationSettings = field(default_factory=AllocationSettings)

    @property
    def robot_names(self) -> tuple[str, ...]:
        """Robot names in team order."""
        return tuple(r.name for r in self.robots)

    @property
    def start_poses(self) -> np.ndarray:
        """(R, 3) start poses ``[x, y, theta]``."""
        return np.array([r.pose for r in self.robots], dtype=float).reshape(-1, 3)

    def navigation_kwargs(self) -> dict[str, Any]:
        """``[navigation]`` keys as given in the file (``avoidance`` as a dict or False)."""
        return {k: _thaw(v) for k, v in self.navigation}

    def tracker_config(self):
        """The :class:`perimctl.TrackerConfig` of ``[navigation]`` (speed from the controller)."""
        from ..navigation import AvoidanceConfig, TrackerConfig

        kw = self.navigation_kwargs()
        av = kw.pop("avoidance", {})
        avoidance = None if av is False else AvoidanceConfig(**(av or {}))
        return TrackerConfig(speed=self.controller.reference_speed, avoidance=avoidance, **kw)

    @cached_property
    def initial_perimeters(self) -> tuple:
        """The initial perimeters fitted as :class:`perimctl.Perimeter` (cached)."""
        return _fit_perimeters(self)

    def with_overrides(self, *, seed: int | None = None, duration: float | None = None) -> Scenario:
        """A copy with a different seed and/or duration (validated like the file keys).

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.load_scenario("single_circle").with_overrides(duration=2.0).simulation.duration
        2.0
        """
        sim = self.simulation
        if seed is not None:
            sim = replace(sim, seed=_int(self.source, "--seed", seed, minimum=0))
        if duration is not None:
            d = _float(self.source, "--duration", duration, positive=True)
            if d < sim.dt:
                raise ScenarioError(self.source, "--duration", f"{d:g} s is shorter than dt")
            sim = replace(sim, duration=d)
        out = replace(self, simulation=sim)
        if "initial_perimeters" in self.__dict__:  # same perimeters: keep the fitted ones
            out.__dict__["initial_perimeters"] = self.__dict__["initial_perimeters"]
        return out


# --------------------------------------------------------------------------- key table

#: Every key of a scenario file: (key path, unit, default, meaning).
SCENARIO_KEYS: tuple[tuple[str, str, str, str], ...] = (
    ("simulation.duration", "s", "60", "simulated time"),
    ("simulation.dt", "s", "0.05", "fixed integration step"),
    ("simulation.seed", "-", "0", "seed of every random source (motion noise, split ties)"),
    ("simulation.snapshot_interval", "s", "5", "perimeter samples stored this often (+ events)"),
    ("robot.v_max", "m/s", "0.5", "linear speed limit |v| (saturation)"),
    ("robot.w_max", "rad/s", "pi/8", "angular speed limit |w| (saturation)"),
    ("robot.radius", "m", "0.2", "radius of the circle circumscribing a robot"),
    ("robot.fov_radius", "m", "1.0", "field-of-view radius (default lambda = pi r^2)"),
    ("robots[i].name", "-", "robot<i>", "unique robot name"),
    ("robots[i].colour", "-", "C<i>", "matplotlib colour of the robot in plots"),
    ("robots[i].pose", "m, m, rad", "required", "start pose [x, y, theta]"),
    ("controller.xi", "-", "0.7", "damping of the designed poles, 0 < xi < 1 (Eq. 3.17)"),
    ("controller.wn", "rad/s", "1.0", "natural frequency; must exceed max |w_d| of the paths"),
    ("controller.reference_speed", "m/s", "0.3", "reference speed along the perimeter"),
    ("controller.vd_min", "m/s", "0.05", "floor on |v_d| in k2 = (wn^2 - w_d^2)/v_d"),
    ("controller.form", "-", "corrected", "gain form: corrected (signed v_d) or thesis"),
    ("navigation.d_in", "m", "0.3", "transit -> tracking below this distance to the entry point"),
    ("navigation.d_out", "m", "1.0", "tracking -> transit above this position error (> d_in)"),
    ("navigation.transit_speed", "m/s", "v_max", "cruise speed in transit"),
    ("navigation.heading_gain", "1/s", "1.5", "w = heading_gain * heading error in transit"),
    ("navigation.governor_free", "m", "0.2", "along-track lag where the reference slows"),
    ("navigation.governor_stop", "m", "0.6", "along-track lag where the reference waits"),
    ("navigation.nonlinear", "-", "false", "nonlinear (De Luca) control law instead of Eq. 3.15"),
    ("navigation.avoidance", "-", "{}", "AvoidanceConfig keys (distance, margin, ...) or false"),
    ("allocation.strategy", "-", "greedy", "greedy (Alg. 5) or optimal (assignment baseline)"),
    ("allocation.method", "-", "rank", "greedy rule: rank (text) or list (Alg. 5 as printed)"),
    ("allocation.team", "-", "printed", "N in Eq. 3.7 for (re)allocation: printed or shared"),
    ("allocation.swap_team", "-", "shared", "N convention at exit-point swaps"),
    ("allocation.length", "-", "polyline", "C_e length: polyline (Eq. 3.4) or spline"),
    ("allocation.exit_swaps", "-", "true", "consider perimeter swaps at exit points"),
    ("perimeter.degree", "-", "20", "B-spline degree (>= 3 for C2 paths)"),
    ("perimeter.n_calculated", "-", "1000", "calculated samples per perimeter"),
    ("perimeter.merge_distance", "m", "0.5", "perimeters closer than this merge"),
    ("perimeter.split_delta", "m", "0.5", "sample gap wider than this may split (delta)"),
    ("perimeter.fov_area", "m^2", "pi*fov_radius^2", "lambda: minimum area of split pieces"),
    ("perimeter.update_interval", "s", "0.25", "perimeters advanced this often (>= dt)"),
    ("perimeters[j].name", "-", "P<j>", "unique perimeter id"),
    ("perimeters[j].samples", "m", "-", "[[x, y], ...] knot samples (or give shape)"),
    (
        "perimeters[j].shape",
        "-",
        "-",
        "{kind = circle|ellipse|star|rough_circle|dumbbell|"
        "complex_shape, ...keyword arguments of that perimctl generator}",
    ),
    (
        "perimeters[j].motion",
        "-",
        "static",
        "{kind = static|random_walk|radial|morph|noise|pinch, "
        "...model keys} or a list of them (displacements summed); morph target = a shape table",
    ),
)

_SIM_KEYS = {f.name for f in fields(SimulationSettings)}
_ROBOT_KEYS = {f.name for f in fields(RobotSettings)}
_CTRL_KEYS = {f.name for f in fields(ControllerSettings)}
_PER_KEYS = {f.name for f in fields(PerimeterSettings)}
_ALLOC_CHOICES = {
    "strategy": ("greedy", "optimal"),
    "method": ("rank", "list"),
    "team": ("printed", "shared"),
    "swap_team": ("printed", "shared"),
    "length": ("polyline", "spline"),
}
_TOP_KEYS = {
    "allocation",
    "simulation",
    "robot",
    "robots",
    "controller",
    "navigation",
    "perimeter",
    "perimeters",
}
_GAIN_FORMS = ("corrected", "thesis")


# --------------------------------------------------------------------------- readers


def _freeze(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, dict):
        return tuple((k, _freeze(v)) for k, v in value.items())
    return value


def _thaw(value: Any) -> Any:
    if isinstance(value, tuple):
        if value and all(
            isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], str) for v in value
        ):
            return {k: _thaw(v) for k, v in value}
        return [_thaw(v) for v in value]
    return value


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return f"boolean {value!r}".lower()
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return f"{type(value).__name__} {value!r}"


def _float(
    src: str, key: str, value: Any, *, positive: bool = False, nonneg: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(src, key, f"must be a number, got {_kind(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(src, key, f"must be finite, got {value!r}")
    if positive and x <= 0:
        raise ScenarioError(src, key, f"must be > 0, got {value!r}")
    if nonneg and x < 0:
        raise ScenarioError(src, key, f"must be >= 0, got {value!r}")
    return x


def _int(src: str, key: str, value: Any, *, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(src, key, f"must be an integer, got {_kind(value)}")
    if minimum is not None and value < minimum:
        raise ScenarioError(src, key, f"must be >= {minimum}, got {value}")
    return int(value)


def _str(src: str, key: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ScenarioError(src, key, f"must be a non-empty string, got {_kind(value)}")
    return value


def _table(src: str, key: str, value: Any, allowed: set[str] | None) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ScenarioError(src, key, f"must be a table, got {_kind(value)}")
    if allowed is not None:
        for k in value:
            if k not in allowed:
                path = f"{key}.{k}" if key else k
                raise ScenarioError(
                    src, path, f"unknown key (allowed: {', '.join(sorted(allowed))})"
                )
    return value


def _array_of_tables(src: str, key: str, value: Any) -> list[dict[str, Any]]:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ScenarioError(src, key, f"must be an array of tables ([[{key}]]), got {_kind(value)}")
    if not value:
        raise ScenarioError(src, key, "needs at least one entry")
    return value


def _vector(src: str, key: str, value: Any, n: int) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise ScenarioError(src, key, f"must be an array of {n} numbers, got {_kind(value)}")
    if len(value) != n:
        raise ScenarioError(src, key, f"must have {n} numbers, got {len(value)}")
    return tuple(_float(src, f"{key}[{i}]", v) for i, v in enumerate(value))


def _model(src: str, key: str, value: Any) -> ModelSpec:
    tbl = _table(src, key, value, None)
    if "kind" not in tbl:
        raise ScenarioError(src, f"{key}.kind", 'missing (e.g. kind = "circle")')
    kind = _str(src, f"{key}.kind", tbl["kind"])
    return ModelSpec(kind, tuple((k, _freeze(v)) for k, v in tbl.items() if k != "kind"))


# --------------------------------------------------------------------------- builders


def _settings(src: str, data: Mapping[str, Any], name: str, cls: type, allowed: set[str]):
    tbl = _table(src, name, data.get(name, {}), allowed)
    kwargs = {}
    for f in fields(cls):
        if f.name not in tbl:
            continue
        key, v = f"{name}.{f.name}", tbl[f.name]
        if f.type in ("bool", bool):
            if not isinstance(v, bool):
                raise ScenarioError(src, key, f"must be true or false, got {_kind(v)}")
            kwargs[f.name] = v
        elif f.type in ("int", int):
            kwargs[f.name] = _int(src, key, v, minimum=0)
        elif f.type in ("str", str):
            kwargs[f.name] = _str(src, key, v)
        else:
            kwargs[f.name] = _float(src, key, v)
    return cls(**kwargs), tbl


def _check_positive(src: str, obj: Any, prefix: str, names: Sequence[str]) -> None:
    for n in names:
        x = getattr(obj, n)
        if x <= 0:
            raise ScenarioError(src, f"{prefix}.{n}", f"must be > 0, got {x:g}")


def grid_scenario(
    n_robots: int, *, duration: float, seed: int = 0, spacing: float = 10.0
) -> Scenario:
    """A scalable scene: ``n_robots`` robots and ``round(0.75 n_robots)`` dynamic perimeters.

    The perimeters sit on a square grid ``spacing`` m apart and cycle through the three
    dynamic kinds of the built-in ``dynamic_demo`` (a rough circle drifting by a smoothed
    bounded random walk, a circle under smoothed noise, an ellipse growing at 2 cm/s until
    t = 30 s; degree 20, 1000 calculated samples). Robot ``i`` starts 4 m below (or, on
    the second pass over the grid, above) perimeter ``i mod P``, heading towards it. All
    else is the scenario defaults (dt = 0.05 s). The team-size cases of
    ``analysis/bench_simulation.py`` are these scenes.

    Parameters
    ----------
    n_robots : int
        Team size (>= 1).
    duration : float
        Simulated time (s).
    seed : int
        Seed of the perimeters' random motion.
    spacing : float
        Grid spacing (m).

    Returns
    -------
    Scenario

    Examples
    --------
    >>> import perimctl as pc
    >>> sc = pc.grid_scenario(16, duration=1.0)
    >>> len(sc.robots), len(sc.perimeters), sc.simulation.dt
    (16, 12, 0.05)
    """
    if int(n_robots) != n_robots or n_robots < 1:
        raise InputError("n_robots", f"must be an integer >= 1, got {n_robots!r}")
    n_robots = int(n_robots)
    n_per = max(1, round(0.75 * n_robots))
    cols = math.ceil(math.sqrt(n_per))
    perimeters, centres = [], []
    for j in range(n_per):
        c = [spacing * (j % cols), spacing * (j // cols)]
        centres.append(c)
        kind = j % 3
        if kind == 0:
            shape = {"kind": "rough_circle", "radius": 2.5, "roughness": 0.1, "modes": 4,
                     "n": 60, "center": c, "seed": j}  # fmt: skip
            motion = {"kind": "random_walk", "speed": 0.03, "smooth": 3.0}
        elif kind == 1:
            shape = {"kind": "circle", "radius": 2.0, "n": 40, "center": c}
            motion = {"kind": "noise", "sigma": 0.01, "smooth": 4.0}
        else:
            shape = {"kind": "ellipse", "a": 2.5, "b": 1.5, "n": 48, "center": c}
            motion = {"kind": "radial", "rate": 0.02, "stop": 30.0}
        perimeters.append({"name": f"P{j}", "shape": shape, "motion": motion})
    robots = []
    for i in range(n_robots):
        cx, cy = centres[i % n_per]
        side = -1.0 if (i // n_per) % 2 == 0 else 1.0
        robots.append({"name": f"r{i}", "pose": [cx, cy + side * 4.0, side * -math.pi / 2]})
    data = {
        "simulation": {"duration": duration, "dt": 0.05, "seed": seed, "snapshot_interval": 10.0},
        "robots": robots,
        "perimeters": perimeters,
    }
    return scenario_from_dict(data, source=f"grid{n_robots}", name=f"grid{n_robots}")


def scenario_from_dict(
    data: Mapping[str, Any],
    *,
    source: str = "<scenario>",
    name: str | None = None,
    description: str = "",
    check_paths: bool = True,
) -> Scenario:
    """Validate a parsed scenario (the dict :func:`tomllib.loads` returns).

    Parameters
    ----------
    data : mapping
        Parsed TOML document.
    source : str
        File name used in error messages.
    name : str, optional
        Scenario name (default: the stem of ``source``).
    description : str
        One-paragraph description (normally the file's leading comment block).
    check_paths : bool
        Also fit the initial perimeters and check that ``controller.wn`` is
        above the largest |w_d| = |curvature| * reference_speed they need.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With a one-line ``<source>: <key path>: <problem>`` message.
    """
    src = source
    _table(src, "", dict(data), _TOP_KEYS)
    sim, _ = _settings(src, data, "simulation", SimulationSettings, _SIM_KEYS)
    _check_positive(src, sim, "simulation", ("duration", "dt", "snapshot_interval"))
    if sim.dt > sim.duration:
        raise ScenarioError(src, "simulation.dt", f"{sim.dt:g} s exceeds the duration")

    robot, _ = _settings(src, data, "robot", RobotSettings, _ROBOT_KEYS)
    _check_positive(src, robot, "robot", ("v_max", "w_max", "radius", "fov_radius"))

    ctrl, _ = _settings(src, data, "controller", ControllerSettings, _CTRL_KEYS)
    if not 0 < ctrl.xi < 1:
        raise ScenarioError(src, "controller.xi", f"must be in (0, 1), got {ctrl.xi:g}")
    _check_positive(src, ctrl, "controller", ("wn", "reference_speed", "vd_min"))
    if ctrl.reference_speed >= robot.v_max:
        raise ScenarioError(
            src,
            "controller.reference_speed",
            f"{ctrl.reference_speed:g} m/s must be below robot.v_max = {robot.v_max:g} m/s",
        )
    if ctrl.vd_min > ctrl.reference_speed:
        raise ScenarioError(
            src,
            "controller.vd_min",
            f"{ctrl.vd_min:g} m/s exceeds controller.reference_speed = {ctrl.reference_speed:g}",
        )
    if ctrl.form not in _GAIN_FORMS:
        raise ScenarioError(
            src, "controller.form", f"must be one of {', '.join(_GAIN_FORMS)}, got {ctrl.form!r}"
        )

    nav = _navigation(src, data.get("navigation", {}))
    alloc, _ = _settings(
        src, data, "allocation", AllocationSettings, {f.name for f in fields(AllocationSettings)}
    )
    for k, choices in _ALLOC_CHOICES.items():
        if getattr(alloc, k) not in choices:
            raise ScenarioError(
                src,
                f"allocation.{k}",
                f"must be one of {', '.join(choices)}, got {getattr(alloc, k)!r}",
            )

    ptbl = _table(src, "perimeter", data.get("perimeter", {}), _PER_KEYS)
    per, _ = _settings(src, data, "perimeter", PerimeterSettings, _PER_KEYS)
    if "fov_area" not in ptbl:
        per = replace(per, fov_area=math.pi * robot.fov_radius**2)
    if per.degree < 3:
        raise ScenarioError(
            src, "perimeter.degree", f"must be >= 3 (C2 paths need degree 3+), got {per.degree}"
        )
    if per.n_calculated < 16:
        raise ScenarioError(src, "perimeter.n_calculated", f"must be >= 16, got {per.n_calculated}")
    _check_positive(
        src, per, "perimeter", ("merge_distance", "split_delta", "fov_area", "update_interval")
    )
    if per.merge_distance > per.split_delta:
        raise ScenarioError(
            src,
            "perimeter.merge_distance",
            f"{per.merge_distance:g} m exceeds split_delta = {per.split_delta:g} m "
            "(the pieces of a split would merge back at once)",
        )
    if per.update_interval < sim.dt:
        raise ScenarioError(
            src,
            "perimeter.update_interval",
            f"{per.update_interval:g} s is shorter than simulation.dt = {sim.dt:g} s",
        )

    robots = _robots(src, data.get("robots"), robot)
    perims = _perimeters(src, data.get("perimeters"), per)

    sc = Scenario(
        name=name if name is not None else Path(source).stem,
        source=src,
        description=description,
        simulation=sim,
        robot=robot,
        robots=robots,
        controller=ctrl,
        perimeter=per,
        perimeters=perims,
        navigation=tuple((k, _freeze(v)) for k, v in nav.items()),
        allocation=alloc,
    )
    _check_navigation(sc)
    if check_paths:
        _check_paths(sc)
    return sc


def _robots(src: str, value: Any, robot: RobotSettings) -> tuple[RobotStart, ...]:
    if value is None:
        raise ScenarioError(src, "robots", "missing: add at least one [[robots]] table")
    out: list[RobotStart] = []
    for i, tbl in enumerate(_array_of_tables(src, "robots", value)):
        key = f"robots[{i}]"
        _table(src, key, tbl, {"name", "colour", "pose"})
        name = _str(src, f"{key}.name", tbl.get("name", f"robot{i}"))
        colour = _str(src, f"{key}.colour", tbl.get("colour", f"C{i % 10}"))
        from matplotlib.colors import is_color_like

        if not is_color_like(colour):
            raise ScenarioError(src, f"{key}.colour", f"{colour!r} is not a matplotlib colour")
        if "pose" not in tbl:
            raise ScenarioError(src, f"{key}.pose", "missing (pose = [x, y, theta])")
        pose = _vector(src, f"{key}.pose", tbl["pose"], 3)
        if any(r.name == name for r in out):
            raise ScenarioError(src, f"{key}.name", f"duplicate robot name {name!r}")
        out.append(RobotStart(name, colour, pose))
    xy = np.array([r.pose[:2] for r in out])
    if len(out) > 1:
        from scipy.spatial import cKDTree

        pairs = cKDTree(xy).query_pairs(2 * robot.radius, output_type="ndarray")
        if len(pairs):
            i, j = sorted(pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0])
            d = float(np.hypot(*(xy[i] - xy[j])))
            raise ScenarioError(
                src,
                f"robots[{j}].pose",
                f"starts {d:.3g} m from robots[{i}] ({out[i].name!r}), closer than "
                f"2 * robot.radius = {2 * robot.radius:g} m",
            )
    return tuple(out)


def _perimeters(src: str, value: Any, per: PerimeterSettings) -> tuple[PerimeterSource, ...]:
    if value is None:
        raise ScenarioError(src, "perimeters", "missing: add at least one [[perimeters]] table")
    out: list[PerimeterSource] = []
    for j, tbl in enumerate(_array_of_tables(src, "perimeters", value)):
        key = f"perimeters[{j}]"
        _table(src, key, tbl, {"name", "samples", "shape", "motion"})
        name = _str(src, f"{key}.name", tbl.get("name", f"P{j}"))
        if any(p.name == name for p in out):
            raise ScenarioError(src, f"{key}.name", f"duplicate perimeter name {name!r}")
        has_s, has_g = "samples" in tbl, "shape" in tbl
        if has_s == has_g:
            raise ScenarioError(src, key, "give exactly one of samples or shape")
        shape = None
        if has_s:
            raw = tbl["samples"]
            if not isinstance(raw, list):
                raise ScenarioError(
                    src, f"{key}.samples", f"must be an array of [x, y] pairs, got {_kind(raw)}"
                )
            pts = np.array(
                [_vector(src, f"{key}.samples[{i}]", p, 2) for i, p in enumerate(raw)], dtype=float
            ).reshape(-1, 2)
            skey = f"{key}.samples"
        else:
            shape = _model(src, f"{key}.shape", tbl["shape"])
            pts = _generate_shape(src, f"{key}.shape", shape)
            skey = f"{key}.shape"
        _check_samples(src, skey, pts, per.degree)
        pts.setflags(write=False)
        motion_raw = tbl.get("motion", [])
        if isinstance(motion_raw, dict):
            motion_raw = [motion_raw]
        if not isinstance(motion_raw, list):
            raise ScenarioError(
                src,
                f"{key}.motion",
                f"must be a table or an array of tables, got {_kind(motion_raw)}",
            )
        motion = tuple(
            _model(src, f"{key}.motion[{i}]" if len(motion_raw) > 1 else f"{key}.motion", m)
            for i, m in enumerate(motion_raw)
        )
        for i, m in enumerate(motion):
            _build_motion_one(src, f"{key}.motion[{i}]" if len(motion) > 1 else f"{key}.motion", m)
        out.append(PerimeterSource(name, pts, shape, motion))
    _check_nesting(src, out)
    return tuple(out)


def _check_samples(src: str, key: str, pts: np.ndarray, degree: int) -> None:
    from shapely.geometry import LinearRing

    n = len(pts)
    if n < degree + 1:
        raise ScenarioError(
            src, key, f"has {n} samples; degree {degree} needs at least {degree + 1}"
        )
    if not np.all(np.isfinite(pts)):
        raise ScenarioError(src, key, "contains non-finite coordinates")
    uniq = np.unique(pts, axis=0)
    if len(uniq) != n:
        raise ScenarioError(src, key, f"has {n - len(uniq)} duplicate sample(s)")
    ring = LinearRing(pts)
    if not ring.is_simple:
        raise ScenarioError(src, key, "samples form a self-intersecting polygon")


def _check_nesting(src: str, perims: Sequence[PerimeterSource]) -> None:
    if len(perims) < 2:
        return
    from shapely import STRtree
    from shapely.geometry import Polygon

    polys = [Polygon(p.samples) for p in perims]
    tree = STRtree(polys)
    outer, inner = tree.query(polys, predicate="contains")
    mask = outer != inner
    if np.any(mask):
        o, i = int(outer[mask][0]), int(inner[mask][0])
        raise ScenarioError(
            src,
            f"perimeters[{i}]",
            f"{perims[i].name!r} lies inside perimeters[{o}] ({perims[o].name!r}); "
            "no perimeter may be inside another (Sec. 3.1.1)",
        )


# --------------------------------------------------------------------------- bridges


def _generate_shape(src: str, key: str, spec: ModelSpec) -> np.ndarray:
    """Samples from a :mod:`perimctl.perimeter.shapes` generator named ``spec.kind``."""
    from ..perimeter import shapes

    names = tuple(n for n in getattr(shapes, "__all__", ()) if n != "radial_shape")
    fn = getattr(shapes, spec.kind, None) if spec.kind in names else None
    if fn is None:
        raise ScenarioError(
            src, f"{key}.kind", f"unknown shape {spec.kind!r} (known: {', '.join(names)})"
        )
    try:
        pts = fn(**spec.kwargs())
    except InputError as err:
        raise ScenarioError(src, key, str(err)) from None
    except (TypeError, ValueError) as err:
        raise ScenarioError(src, key, str(err).splitlines()[0]) from None
    return np.array(pts, dtype=float).reshape(-1, 2)


#: Motion kinds of ``perimeters[j].motion`` -> (model class name in perimctl.perimeter, keys).
MOTION_KINDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "static": ("StaticMotion", ()),
    "random_walk": ("RandomWalkMotion", ("speed", "smooth")),
    "radial": ("RadialMotion", ("rate", "center", "start", "stop", "stop_radius")),
    "morph": ("MorphMotion", ("target", "center", "start", "end")),
    "noise": ("NoisyMotion", ("sigma", "smooth")),
    "pinch": ("PinchMotion", ("speed", "squeeze", "width", "center", "angle", "start", "stop")),
}


def _build_motion_one(src: str, key: str, spec: ModelSpec):
    from .. import perimeter

    if spec.kind not in MOTION_KINDS:
        raise ScenarioError(
            src,
            f"{key}.kind",
            f"unknown motion {spec.kind!r} (known: {', '.join(sorted(MOTION_KINDS))})",
        )
    cls_name, allowed = MOTION_KINDS[spec.kind]
    kwargs = spec.kwargs()
    for k in kwargs:
        if k not in allowed:
            raise ScenarioError(
                src,
                f"{key}.{k}",
                f"unknown key for motion {spec.kind!r} (allowed: {', '.join(allowed) or 'none'})",
            )
    if "center" in kwargs:
        kwargs["center"] = _vector(src, f"{key}.center", kwargs["center"], 2)
    if spec.kind == "morph":
        if "target" not in kwargs:
            raise ScenarioError(
                src, f"{key}.target", 'missing (a shape table, e.g. { kind = "star", ... })'
            )
        kwargs["target"] = _generate_shape(
            src, f"{key}.target", _model(src, f"{key}.target", kwargs["target"])
        )
    if spec.kind == "noise":
        kwargs["model"] = perimeter.StaticMotion()
    try:
        return getattr(perimeter, cls_name)(**kwargs)
    except InputError as err:
        raise ScenarioError(src, key, str(err)) from None
    except (TypeError, ValueError) as err:
        raise ScenarioError(src, key, str(err).splitlines()[0]) from None


def build_motion(spec: Sequence[ModelSpec], *, source: str = "<scenario>", key: str = "motion"):
    """The motion model of a perimeter: its models summed in order (None if static)."""
    from .. import perimeter

    models = [_build_motion_one(source, key, m) for m in spec]
    if not models:
        return None
    if len(models) == 1:
        return models[0]
    return perimeter.ComposedMotion(tuple(models))


def _typed_fields(cls: type, skip: set[str]) -> dict[str, Any]:
    return {f.name: f for f in fields(cls) if f.name not in skip}


def _check_value(src: str, key: str, value: Any, f) -> Any:
    """Type-check a [navigation] value against the dataclass field's default."""
    import dataclasses

    default = f.default if f.default is not dataclasses.MISSING else None
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ScenarioError(src, key, f"must be true or false, got {_kind(value)}")
        return value
    if isinstance(default, str):
        return _str(src, key, value)
    return _float(src, key, value)


def _navigation(src: str, value: Any) -> dict[str, Any]:
    from ..navigation import AvoidanceConfig, TrackerConfig

    tf = _typed_fields(TrackerConfig, {"speed", "avoidance"})
    tbl = _table(src, "navigation", value, set(tf) | {"avoidance"})
    out: dict[str, Any] = {}
    for k, v in tbl.items():
        if k == "avoidance":
            if v is False:
                out[k] = False
                continue
            af = _typed_fields(AvoidanceConfig, set())
            sub = _table(src, "navigation.avoidance", v, set(af))
            out[k] = {
                kk: _check_value(src, f"navigation.avoidance.{kk}", vv, af[kk])
                for kk, vv in sub.items()
            }
        else:
            out[k] = _check_value(src, f"navigation.{k}", v, tf[k])
    return out


def _check_navigation(sc: Scenario) -> None:
    try:
        sc.tracker_config()
    except InputError as err:
        field_ = err.field.replace("tracker.", "navigation.", 1)
        if field_.startswith("avoidance."):
            field_ = "navigation." + field_
        raise ScenarioError(sc.source, field_, err.problem) from None


def _fit_perimeters(sc: Scenario) -> tuple:
    from ..perimeter import Perimeter

    out = []
    for j, p in enumerate(sc.perimeters):
        try:
            out.append(
                Perimeter.fit(
                    p.samples,
                    name=p.name,
                    degree=sc.perimeter.degree,
                    n_calculated=sc.perimeter.n_calculated,
                )
            )
        except InputError as err:
            key = f"perimeters[{j}].{'samples' if p.shape is None else 'shape'}"
            raise ScenarioError(sc.source, key, err.problem) from None
    return tuple(out)


def _check_paths(sc: Scenario) -> None:
    """``wn`` must exceed the largest |w_d| = |kappa| v_ref of every initial path."""
    perims = sc.initial_perimeters
    worst, where, kmax = 0.0, "", 0.0
    for p in perims:
        k = float(np.max(np.abs(p.curvature(p.calculated_params))))
        if k * sc.controller.reference_speed > worst:
            worst, where, kmax = k * sc.controller.reference_speed, p.name, k
    from ..control import GainSchedule

    c = sc.controller
    try:
        gs = GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form)
    except InputError as err:
        raise ScenarioError(sc.source, "controller", str(err)) from None
    try:
        gs.check_path(worst)
    except InputError:
        raise ScenarioError(
            sc.source,
            "controller.wn",
            f"{c.wn:g} rad/s is not above the largest |w_d| = {worst:.3g} rad/s the paths need "
            f"(perimeter {where!r}: curvature {kmax:.3g} 1/m at reference_speed "
            f"{c.reference_speed:g} m/s)",
        ) from None


# --------------------------------------------------------------------------- files


def _description(text: str) -> str:
    lines = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("#"):
            lines.append(s.lstrip("#").strip())
        elif s:
            break
        elif lines:
            break
    return "\n".join(lines).strip()


def scenario_from_toml(
    text: str, *, source: str = "<scenario>", name: str | None = None, check_paths: bool = True
) -> Scenario:
    """Parse and validate TOML text (see :func:`scenario_from_dict`).

    The leading comment block becomes :attr:`Scenario.description`.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(source, "", f"invalid TOML: {' '.join(str(err).split())}") from None
    return scenario_from_dict(
        data, source=source, name=name, description=_description(text), check_paths=check_paths
    )


def _builtin_dir():
    return resources.files("perimctl.sim") / "scenarios"


def list_scenarios() -> dict[str, str]:
    """Built-in scenarios: name -> first line of its description, sorted by name.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.list_scenarios()["collision_course"]
    'Two robots meet head-on on the same circle; avoidance must keep them apart.'
    """
    out = {}
    for entry in sorted(_builtin_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            desc = _description(entry.read_text(encoding="utf-8"))
            out[entry.name[:-5]] = desc.splitlines()[0] if desc else ""
    return out


def load_scenario(name_or_path: str | Path, *, check_paths: bool = True) -> Scenario:
    """Load and validate a scenario: a built-in name or a path to a ``.toml`` file.

    Parameters
    ----------
    name_or_path : str or Path
        ``"single_circle"`` (see :func:`list_scenarios`) or a file path.
    check_paths : bool
        See :func:`scenario_from_dict`.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        One line naming the file, the key path and the problem.
    """
    arg = str(name_or_path)
    path = Path(arg)
    if path.suffix == ".toml" or path.exists() or "/" in arg:
        if not path.is_file():
            raise ScenarioError(arg, "", "no such scenario file")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise ScenarioError(arg, "", f"cannot read: {err}") from None
        return scenario_from_toml(text, source=arg, name=path.stem, check_paths=check_paths)
    entry = _builtin_dir() / f"{arg}.toml"
    if not entry.is_file():
        known = ", ".join(list_scenarios())
        raise ScenarioError(arg, "", f"no such built-in scenario or file (built-ins: {known})")
    return scenario_from_toml(
        entry.read_text(encoding="utf-8"), source=f"{arg}.toml", name=arg, check_paths=check_paths
    )
