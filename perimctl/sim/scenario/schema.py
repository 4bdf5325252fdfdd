"""The scenario schema: typed, immutable records of every table, each default written once.

Every key of a scenario file is a field of one of the frozen dataclasses below, or of the
keys class of a part the file names (:mod:`perimctl.registry`: the vehicle of a robot, the
tracking law, the transit planner, the avoidance, the allocation strategy, the shape and
motion kinds). A field's default is the file's default; its metadata (a :class:`KeyInfo`,
attached with :func:`setting`, both from :mod:`perimctl._settings`) holds the unit, the
meaning and the bounds of the value. The validator (:mod:`~perimctl.sim.scenario.validate`)
checks a file against these fields and the key table (:mod:`~perimctl.sim.scenario.keys`,
the scenario guide's table) is rendered from them, so neither repeats a default, a unit or
a bound. The value type of a key is its annotation: ``float``, ``int``, ``bool``, ``str``,
a ``Literal`` of choices, or ``tuple[float, ...]`` of a fixed length; a ``str`` key whose
:attr:`KeyInfo.part` names a kind takes the registered names of that kind.

A table that names a part holds that part's keys too: ``lag`` beside ``model = "drone"``
in a ``[[robots]]`` entry, ``gvf_gain`` beside ``law = "gvf"`` in ``[controller]``. The
records of these tables (:class:`RobotStart`, :class:`ControllerSettings`,
:class:`AllocationSettings`) keep them in ``params``, as the file gave them (checked); a
part's key is also an attribute of the record (``sc.allocation.method``: the file's value,
else the named part's default).

The ``[navigation]`` keys are the fields of :class:`perimctl.TrackerConfig`:
their defaults and checks live there; :data:`NAVIGATION_DOCS` only adds a unit and a
meaning to each for the key table.

A new key is one field here (or in a part's keys class), ``name: float = setting(default,
"meaning", unit="s", gt=0)``; the validator, :data:`~perimctl.sim.scenario.keys.SCENARIO_KEYS`
and the scenario guide's table follow from it.

Examples
--------
>>> import perimctl as pc
>>> from perimctl.sim.scenario.schema import key_info
>>> pc.SimulationSettings().dt, key_info(pc.SimulationSettings, "dt").unit
(0.05, 's')
>>> key_info(pc.ControllerSettings, "xi").bounds()
'in (0, 1)'
>>> pc.AllocationSettings().method  # the greedy policy's default
'rank'
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from ..._settings import KeyInfo, ModelSpec, freeze, key_doc, key_info, setting, thaw
from ..._validate import MAX_GAIN, MAX_LENGTH, MAX_RATE, MAX_SAMPLES, MAX_SPEED, MAX_TIME

if TYPE_CHECKING:
    from ...navigation import TrackerConfig
    from ...navigation.keys import HazardAwareKeys

__all__ = [
    "AVOIDANCE_KIND_DOC",
    "FILE_TABLES",
    "FORMAT",
    "MOTION_KINDS",
    "MOTION_PARAMS",
    "NAVIGATION_DOCS",
    "SHAPE_PARAMS",
    "AllocationSettings",
    "ControllerSettings",
    "KeyInfo",
    "ModelSpec",
    "NamesPart",
    "PerimeterSettings",
    "PerimeterSource",
    "PlannerSettings",
    "RobotSettings",
    "RobotStart",
    "Scenario",
    "SimulationSettings",
    "TransitSettings",
    "freeze",
    "key_doc",
    "key_info",
    "setting",
    "thaw",
]

#: The value of the top-level ``format`` key this version reads (a file without the
#: key is read as this version).
FORMAT = "perimctl-scenario/1"

# --------------------------------------------------------------------------- tables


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

    duration: float = setting(60.0, "simulated time", unit="s", gt=0, le=MAX_TIME)
    dt: float = setting(0.05, "fixed integration step", unit="s", gt=0, also="<= duration")
    seed: int = setting(0, "seed of every random source (motion noise, split ties)", ge=0)
    snapshot_interval: float = setting(
        5.0,
        "perimeter snapshots are stored this often (and at every event)",
        unit="s",
        gt=0,
        le=MAX_TIME,
    )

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

    v_max: float = setting(
        0.5, "linear speed limit abs(v) (saturation)", unit="m/s", gt=0, le=MAX_SPEED
    )
    w_max: float = setting(
        math.pi / 8,
        "angular speed limit abs(w) (saturation)",
        unit="rad/s",
        gt=0,
        le=MAX_RATE,
        shown="pi/8",
    )
    radius: float = setting(
        0.2,
        "radius of the circle circumscribing a robot; starts must be >= 2 radii apart",
        unit="m",
        gt=0,
        le=MAX_LENGTH,
    )
    fov_radius: float = setting(
        1.0,
        "field-of-view radius (the default lambda is its disc area)",
        unit="m",
        gt=0,
        le=MAX_LENGTH,
    )


class NamesPart:
    """A table that names a part and holds its keys (:class:`RobotStart`, ...).

    ``params`` are the table's keys of the parts of :attr:`KIND` as the file gave them
    (checked; a table may hold the keys of other parts of the kind too, which only those
    parts take, so that a study can sweep the part). The named part's keys are also
    attributes of the record (the file's value, else the part's default) and keywords of
    its constructor and of :func:`dataclasses.replace` (``replace(sc.allocation,
    team="multiply")``; not checked there: the validator checks a file's values).
    """

    KIND: ClassVar[str]  #: the kind of part the table names
    BY: ClassVar[str]  #: the field naming it
    params: tuple[tuple[str, Any], ...]

    @property
    def part(self) -> Any:
        """The named :class:`perimctl.registry.Part`."""
        from ...registry import REGISTRY

        return REGISTRY.get(self.KIND, getattr(self, self.BY))

    def part_keys(self) -> Any:
        """The named part's keys (an instance of its keys class): the file's values, the
        defaults for the others."""
        part = self.part
        names = {f.name for f in part.fields()}
        return part.keys(**{k: v for k, v in self.params if k in names})

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name in ("params", "KIND", "BY"):
            raise AttributeError(name)
        given = dict(self.__dict__.get("params", ()))
        if name in given:
            return given[name]
        try:
            keys = self.part_keys()
        except Exception:  # (an unknown part: no such attribute either)
            keys = None
        if keys is not None and name in {f.name for f in fields(keys)}:
            return vars(keys)[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


#: ``params`` of a table naming a part (no key of its own: the part's keys, as given).
def _params() -> Any:
    return field(default=())


def _part_keys_too(cls: Any) -> Any:
    """Let the record's constructor (and :func:`dataclasses.replace`) take the keys of the
    parts of its kind as keywords too: ``AllocationSettings(team="multiply")`` holds
    ``params = (("team", "multiply"),)`` (a keyword given again replaces its value)."""
    init = cls.__init__
    own = {f.name for f in fields(cls)}

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kw: Any) -> None:
        extra = {k: kw.pop(k) for k in list(kw) if k not in own}
        init(self, *args, **kw)
        if extra:
            from ...registry import REGISTRY

            known = {f.name for p in REGISTRY.parts(cls.KIND) for f in p.fields()}
            for k in extra:
                if k not in known:
                    raise TypeError(f"{cls.__name__}() got an unexpected keyword argument {k!r}")
            held = dict(self.params)
            held.update(extra)
            object.__setattr__(self, "params", tuple(held.items()))

    cls.__init__ = __init__
    return cls


@_part_keys_too
@dataclass(frozen=True)
class RobotStart(NamesPart):
    """One ``[[robots]]`` entry: identity, start pose and vehicle model of a robot.

    ``params``: the keys of its vehicle model (``lag`` of a drone, ``wheelbase`` of a car,
    ...; see :class:`NamesPart`).
    """

    KIND: ClassVar[str] = "vehicle"
    BY: ClassVar[str] = "model"

    name: str = field(metadata=key_doc("unique robot name", shown="robot<i>"))
    colour: str = field(metadata=key_doc("matplotlib colour of the robot in plots", shown="C<i>"))
    pose: tuple[float, float, float] = field(
        metadata={
            "key": KeyInfo(
                "start pose [x, y, theta]",
                "m, m, rad",
                ge=-MAX_LENGTH,
                le=MAX_LENGTH,
                shown="required",
            )
        }
    )
    model: str = setting("unicycle", "vehicle model", part="vehicle")
    v_max: float = setting(
        0.0, "the robot's own top speed (0: robot.v_max)", unit="m/s", ge=0, le=MAX_SPEED,
        shown="robot.v_max",
    )  # fmt: skip
    radius: float = setting(
        0.0, "the robot's own footprint radius (0: robot.radius)", unit="m", ge=0,
        le=MAX_LENGTH, shown="robot.radius",
    )  # fmt: skip
    params: tuple[tuple[str, Any], ...] = _params()

    def vehicle(self, robot: RobotSettings) -> Any:
        """The :class:`perimctl.VehicleModel` of this robot (``robot``: the shared limits)."""
        from .parts import robot_vehicle

        return robot_vehicle(self, robot)

    def is_default_unicycle(self) -> bool:
        """A thesis robot: unicycle with the shared speed and footprint."""
        return self.model == "unicycle" and self.v_max == 0.0 and self.radius == 0.0


@_part_keys_too
@dataclass(frozen=True)
class ControllerSettings(NamesPart):
    """``[controller]``: tracking controller design (thesis Eq. 3.17-3.22).

    Attributes
    ----------
    xi : float
        Damping of the designed closed-loop poles, in (0, 1).
    wn : float
        Natural frequency, rad/s; must exceed the largest ``|w_d|`` of the paths.
    reference_speed : float
        Speed of the reference point along the perimeter, m/s (0 < . < v_max).
    vd_min : float
        Floor on ``|v_d|`` in the gain schedule so k2 stays bounded, m/s.
    form : str
        Gain-schedule form: ``"corrected"`` (signed v_d) or ``"thesis"`` (``|v_d|``).
    law : str
        Tracking law, a registered controller: ``"thesis"`` (Eq. 3.13-3.15;
        ``navigation.nonlinear`` picks De Luca's variant), ``"tangent_ff"`` (the same law
        with the boundary's own motion fed forward,
        :class:`perimctl.BoundaryFeedforwardController`) or ``"gvf"`` (a singularity-free
        guiding vector field, :class:`perimctl.GuidingFieldController`); the last two are
        for unicycle teams. Its keys (``boundary_smoothing``, ``gvf_gain``, ...) are in
        ``params`` (:class:`NamesPart`).
    """

    xi: float = setting(0.7, "damping of the designed poles (Eq. 3.17)", gt=0, lt=1)
    wn: float = setting(
        1.0,
        "natural frequency; must exceed max(curvature x reference_speed) of the initial paths",
        unit="rad/s",
        gt=0,
        le=MAX_RATE,
    )
    reference_speed: float = setting(
        0.3, "speed of the reference along the perimeter", unit="m/s", gt=0, also="< robot.v_max"
    )
    vd_min: float = setting(
        0.05,
        "floor on abs(v_d) in k2 = (wn^2 - w_d^2) / v_d",
        unit="m/s",
        gt=0,
        also="<= reference_speed",
    )
    form: Literal["corrected", "thesis"] = setting(
        "corrected", "gain form: corrected (signed v_d in Eq. 3.22) or thesis (abs(v_d) as printed)"
    )
    law: str = setting("thesis", "tracking law", part="controller")
    params: tuple[tuple[str, Any], ...] = _params()

    KIND: ClassVar[str] = "controller"
    BY: ClassVar[str] = "law"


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
        lambda: both split pieces must enclose more than this area, m^2. A file
        without the key gets the field-of-view disc, pi * fov_radius^2 (the default
        here is that of the default ``fov_radius``).
    update_interval : float
        The perimeters (motion, refit, merge, split) are advanced every this
        many seconds, rounded to a whole number of steps ``dt`` (at least one).
        Boundaries move much slower than robots (Eq. 3.2), so a perception
        rate of a few hertz changes the curves by millimetres per update while
        dividing the cost of the perimeter pipeline; set it to ``dt`` to update
        at every step.
    """

    degree: int = setting(20, "B-spline degree", ge=3, why="C2 paths need degree 3+")
    n_calculated: int = setting(1000, "calculated samples per perimeter", ge=16, le=MAX_SAMPLES)
    merge_distance: float = setting(
        0.5,
        "perimeters closer than this merge",
        unit="m",
        gt=0,
        le=MAX_LENGTH,
        also="<= split_delta",
    )
    split_delta: float = setting(
        0.5,
        "neighbouring samples farther apart than this open a split gap (delta)",
        unit="m",
        gt=0,
        le=MAX_LENGTH,
    )
    fov_area: float = setting(
        math.pi * RobotSettings.fov_radius**2,
        "lambda: both split pieces must enclose more than this",
        unit="m^2",
        gt=0,
        le=MAX_LENGTH**2,
        shown="pi*fov_radius^2",
    )
    update_interval: float = setting(
        0.25,
        "perimeters move and are refitted this often",
        unit="s",
        gt=0,
        le=MAX_TIME,
        also=">= simulation.dt",
    )

    def update_every(self, dt: float) -> int:
        """Steps between perimeter updates for a step ``dt`` (>= 1)."""
        return max(1, round(self.update_interval / dt))


@_part_keys_too
@dataclass(frozen=True)
class AllocationSettings(NamesPart):
    """``[allocation]``: task assignment (thesis Sec. 3.2, 3.3.5; see perimctl.allocation).

    Attributes
    ----------
    strategy : str
        The allocation policy, a registered allocation: ``"greedy"`` (Algorithm 5),
        ``"optimal"`` (assignment baseline) or a patrol policy (``"patrol_sequence"``,
        ``"patrol_tour"``; ``"patrol"`` = ``"patrol_sequence"``). Its keys (``method``,
        ``team``, ``lap_fraction``, ...) are in ``params`` (:class:`NamesPart`): e.g.
        ``team``, the N convention of Eq. 3.7, passed to the policy as written (it
        canonicalises the aliases).
    spacing, spacing_gain : bool, float
        Even spacing of robots on a shared perimeter (:class:`perimctl.SpacingConfig`).
    """

    KIND: ClassVar[str] = "allocation"
    BY: ClassVar[str] = "strategy"

    strategy: str = setting("greedy", "allocation policy", part="allocation")
    spacing: bool = setting(
        False, "robots sharing a perimeter keep even gaps (a spacing controller on their "
        "reference speeds, perimctl.sim.spacing)",
    )  # fmt: skip
    spacing_gain: float = setting(0.5, "gain k of the spacing controller", gt=0, le=MAX_GAIN)
    params: tuple[tuple[str, Any], ...] = _params()


# --------------------------------------------------------------------------- perimeters

if TYPE_CHECKING:  # (module __getattr__ below)
    SHAPE_PARAMS: Mapping[str, type]
    MOTION_PARAMS: Mapping[str, type]
    MOTION_KINDS: Mapping[str, tuple[str, tuple[str, ...]]]
    PlannerSettings = HazardAwareKeys


def __getattr__(name: str) -> Any:
    """The kinds of ``shape`` and ``motion`` tables and their key records, read from the
    registry (:data:`perimctl.REGISTRY`) at the first access (PEP 562; then kept in the
    module's globals: the registry's :meth:`~perimctl.registry.Registry.names` and
    :meth:`~perimctl.registry.Registry.get` see parts registered later):

    * ``SHAPE_PARAMS``: shape kind -> its keys class;
    * ``MOTION_PARAMS``: motion kind -> its keys class;
    * ``MOTION_KINDS``: motion kind -> (the model's class name in :mod:`perimctl.perimeter`,
      its keys);
    * ``PlannerSettings``: the keys class of ``navigation.transit = "hazard_aware"``
      (:class:`perimctl.navigation.keys.HazardAwareKeys`).
    """
    if name in ("SHAPE_PARAMS", "MOTION_PARAMS", "MOTION_KINDS"):
        from ...registry import REGISTRY

        kind = "shape" if name == "SHAPE_PARAMS" else "motion"
        parts = REGISTRY.parts(kind)
        value: Mapping[str, Any]
        if name == "MOTION_KINDS":
            value = MappingProxyType({
                p.name: (p.factory.__name__, tuple(f.name for f in p.fields())) for p in parts
            })  # fmt: skip
        else:
            value = MappingProxyType({p.name: p.keys for p in parts})
        globals()[name] = value
        return value
    if name == "PlannerSettings":
        from ...navigation.keys import HazardAwareKeys

        return HazardAwareKeys
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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

    name: str = field(metadata=key_doc("unique perimeter id", shown="P<j>"))
    samples: np.ndarray = field(
        repr=False,
        metadata={
            "key": KeyInfo(
                "[[x, y], ...]: ordered, unique, not self-intersecting, not inside another "
                "perimeter (or give shape)",
                unit="m",
                shown="-",
            )
        },
    )
    shape: ModelSpec | None = setting(  # noqa: RUF009
        None,
        "instead of samples: {kind = <shape>, ...keyword arguments of that generator}",
        shown="-",
    )
    motion: tuple[ModelSpec, ...] = setting(
        (),
        "{kind = <motion>, ...model keys} or a list of them (displacements add); "
        "morph target = a shape table",
        shown="static",
    )


# --------------------------------------------------------------------------- navigation

#: ``[navigation]`` keys (fields of :class:`perimctl.TrackerConfig` but ``speed``, which is
#: ``controller.reference_speed``): unit and meaning for the key table.
NAVIGATION_DOCS: Mapping[str, KeyInfo] = MappingProxyType(
    {
        "d_in": KeyInfo("transit -> tracking below this distance to the entry point", "m"),
        "d_out": KeyInfo("tracking -> transit above this position error (> d_in)", "m"),
        "transit_speed": KeyInfo("cruise speed in transit", "m/s", shown="v_max"),
        "heading_gain": KeyInfo("w = heading_gain x heading error in transit", "1/s"),
        "governor_free": KeyInfo("along-track lag where the reference starts slowing", "m"),
        "governor_stop": KeyInfo("along-track lag where the reference waits", "m"),
        "nonlinear": KeyInfo("nonlinear (De Luca) control law instead of Eq. 3.15"),
        "avoidance": KeyInfo(
            "[navigation.avoidance] table (keys below), or false: no avoidance", shown="{}"
        ),
    }
)

#: ``[navigation.avoidance] kind`` (the avoidance's keys are those of its keys class): its
#: row of the key table.
AVOIDANCE_KIND_DOC = KeyInfo("collision avoidance", part="avoidance")


@dataclass(frozen=True)
class TransitSettings:
    """``[navigation]`` ``transit``: how robots drive to their entry points.

    Attributes
    ----------
    transit : str
        A registered transit planner: ``"straight"`` (the thesis: straight at the entry
        point, :class:`perimctl.StraightLineTransit`) or ``"hazard_aware"`` (shortest
        paths that keep out of every other region, :class:`perimctl.HazardAwareTransit`,
        with the allocation ranking robots by the planned path length). Its keys are the
        ``[navigation.planner]`` table.
    """

    transit: str = setting(
        "straight", "transit planner (its keys: the [navigation.planner] table)", part="transit"
    )


# --------------------------------------------------------------------------- scenario

#: The tables of a file, in the order of the key table: name -> schema record
#: (``[navigation]`` is :class:`perimctl.TrackerConfig`, documented by NAVIGATION_DOCS).
FILE_TABLES: Mapping[str, type | None] = MappingProxyType(
    {
        "simulation": SimulationSettings,
        "robot": RobotSettings,
        "robots": RobotStart,
        "controller": ControllerSettings,
        "navigation": None,
        "allocation": AllocationSettings,
        "perimeter": PerimeterSettings,
        "perimeters": PerimeterSource,
    }
)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see :mod:`perimctl.sim.scenario` for the file layout).

    Use :func:`~perimctl.load_scenario` (file or built-in name),
    :func:`~perimctl.scenario_from_toml` or :func:`~perimctl.scenario_from_dict`
    to build one; they validate everything.

    Attributes
    ----------
    format : str
        The file format version (``"perimctl-scenario/1"``; also for files without
        a ``format`` key).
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
    format: str = FORMAT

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
        return {k: thaw(v) for k, v in self.navigation}

    def tracker_config(self) -> TrackerConfig:
        """The :class:`perimctl.TrackerConfig` of ``[navigation]`` (speed from the controller;
        its avoidance: the potential field's :class:`perimctl.AvoidanceConfig`, None for
        another kind or none)."""
        from ...navigation import AvoidanceConfig, TrackerConfig
        from .parts import scenario_avoidance

        kw = self.navigation_kwargs()
        for key in ("transit", "planner", "avoidance"):  # (the parts' own tables)
            kw.pop(key, None)
        av = scenario_avoidance(self)
        avoidance = av if isinstance(av, AvoidanceConfig) else None
        return TrackerConfig(speed=self.controller.reference_speed, avoidance=avoidance, **kw)

    @property
    def avoidance_kind(self) -> str:
        """``navigation.avoidance.kind``: ``"potential"`` (default), ``"cbf"``, another
        registered avoidance, or ``"none"`` (``avoidance = false``).

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.load_scenario("single_circle").avoidance_kind
        'potential'
        """
        av = self.navigation_kwargs().get("avoidance", {})
        if av is False:
            return "none"
        return str((av or {}).get("kind", "potential"))

    def cbf_config(self) -> Any:
        """The :class:`perimctl.CBFConfig` of ``kind = "cbf"`` (None for another kind)."""
        from ...navigation import CBFConfig
        from .parts import scenario_avoidance

        av = scenario_avoidance(self)
        return av if isinstance(av, CBFConfig) else None

    @property
    def transit(self) -> str:
        """``navigation.transit``: ``"straight"`` (default), ``"hazard_aware"`` or another
        registered transit planner."""
        return str(dict(self.navigation).get("transit", TransitSettings().transit))

    def planner_settings(self) -> HazardAwareKeys:
        """The ``[navigation.planner]`` keys of ``"hazard_aware"`` (defaults for absent keys;
        :class:`perimctl.navigation.keys.HazardAwareKeys`)."""
        from ...navigation.keys import HazardAwareKeys

        given = thaw(dict(self.navigation).get("planner", ())) or {}
        names = {f.name for f in fields(HazardAwareKeys)}
        return HazardAwareKeys(**{k: v for k, v in given.items() if k in names})

    def transit_planner(self) -> Any:
        """The transit planner ``navigation.transit`` names, built with its keys (the
        ``[navigation.planner]`` table); None: the world's straight-line default.

        ``"hazard_aware"``: a :class:`perimctl.HazardAwareTransit` keeping
        ``robot.radius + planner.margin`` from the other regions, cruising at
        ``navigation.transit_speed`` (None: the vehicle's ``v_max``) with the
        ``navigation.heading_gain``. A team of drones, cars or robots of their own
        footprints (its collision avoidance, :class:`perimctl.FootprintAvoidance`, only
        slows robots) keeps at least room to pass a robot tracking a region:
        twice its largest footprint plus ``navigation.avoidance.margin`` and the planner's
        tolerance (:meth:`perimctl.HazardAwareTransit.passing_clearance`).

        Examples
        --------
        >>> import perimctl as pc
        >>> sc = pc.load_scenario("single_circle").with_overrides(transit="hazard_aware")
        >>> sc.transit, round(sc.transit_planner().clearance, 3)
        ('hazard_aware', 0.35)
        """
        from .parts import scenario_transit

        return scenario_transit(self)

    @cached_property
    def initial_perimeters(self) -> tuple:
        """The initial perimeters fitted as :class:`perimctl.Perimeter` (cached)."""
        from .builders import fit_perimeters

        return fit_perimeters(self)

    def with_overrides(
        self, *, seed: int | None = None, duration: float | None = None, transit: str | None = None
    ) -> Scenario:
        """A copy with a different seed, duration and/or ``navigation.transit`` (validated).

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.load_scenario("single_circle").with_overrides(duration=2.0).simulation.duration
        2.0
        """
        from .errors import ScenarioError
        from .validate import check_setting

        sim = self.simulation
        if seed is not None:
            sim = replace(sim, seed=check_setting(self.source, "--seed", seed, sim, "seed"))
        if duration is not None:
            d = check_setting(self.source, "--duration", duration, sim, "duration")
            if d < sim.dt:
                raise ScenarioError(self.source, "--duration", f"{d:g} s is shorter than dt")
            sim = replace(sim, duration=d)
        out = replace(self, simulation=sim)
        if transit is not None:
            t = check_setting(self.source, "--transit", transit, TransitSettings(), "transit")
            nav = tuple((k, v) for k, v in self.navigation if k != "transit")
            out = replace(out, navigation=(*nav, ("transit", t)))
        if duration is not None:
            from .limits import check_run

            check_run(out)
        if "initial_perimeters" in self.__dict__:  # same perimeters: keep the fitted ones
            out.__dict__["initial_perimeters"] = self.__dict__["initial_perimeters"]
        return out
