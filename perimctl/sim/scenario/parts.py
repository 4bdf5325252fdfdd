"""The parts a validated scenario describes: perimeter set, team, controller, policy...

:meth:`perimctl.World.from_scenario` is the one path from a scenario to a world; it
asks :func:`scenario_parts` for the parts and settings and hands them to
:class:`perimctl.World` as a user would. Every part a file names is built from the
registry (:data:`perimctl.REGISTRY`): the part of its name, called with the part's keys
from the file and the run values it asks for (:attr:`perimctl.registry.PartKind.context`:
a vehicle's top speed, the controller's gain schedule, the planner's path lengths for the
allocation, ...). Errors that depend on several parts of a file come out as
:class:`~perimctl.sim.scenario.errors.ScenarioError` naming the file and key.

Examples
--------
>>> import perimctl as pc
>>> from perimctl.sim.scenario.parts import scenario_parts
>>> parts = scenario_parts(pc.load_scenario("single_circle"))
>>> type(parts.team).__name__, type(parts.kwargs["controller"]).__name__
('Team', 'TangentLinearController')
>>> parts.kwargs["dt"], parts.kwargs["name"]
(0.05, 'single_circle')
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from ...errors import InputError
from .builders import build_motion
from .errors import ScenarioError

if TYPE_CHECKING:
    from ...navigation import RobotParams
    from ...perimeter import PerimeterSet
    from ..team import Team
    from .schema import RobotSettings, RobotStart, Scenario

__all__ = [
    "ScenarioParts",
    "default_policy",
    "robot_vehicle",
    "scenario_allocation",
    "scenario_avoidance",
    "scenario_controller",
    "scenario_parts",
    "scenario_team",
    "scenario_transit",
]

#: "not given: the scenario's own part" (None means "none", e.g. no avoidance)
FROM_SCENARIO: Any = object()


@dataclasses.dataclass(frozen=True)
class ScenarioParts:
    """The perimeter set, the team and the keyword arguments of :class:`perimctl.World`.

    Attributes
    ----------
    perimeters : PerimeterSet
    team : Team
    kwargs : dict
        ``controller``, ``transit``, ``allocation``, ``avoidance``, ``tracker``,
        ``spacing``, ``dt``, ``duration``, ``update_interval``, ``snapshot_interval``,
        ``name`` (and ``idleness`` when given).
    """

    perimeters: PerimeterSet
    team: Team
    kwargs: dict[str, Any]


def scenario_parts(
    sc: Scenario,
    *,
    controller: Any = None,
    transit: Any = None,
    allocation: Any = None,
    avoidance: Any = FROM_SCENARIO,
    idleness: Any = FROM_SCENARIO,
    spacing: Any = None,
) -> ScenarioParts:
    """The parts of ``sc``; a part given here replaces the scenario's.

    ``transit``: a planner with path lengths (:meth:`perimctl.TransitBase.allocation_distances`)
    also ranks the default allocation by its paths. ``avoidance``/``idleness`` left out: the
    scenario's (None: none).
    """
    from ...control import GainSchedule
    from ...navigation import RobotParams
    from ...perimeter import PerimeterSet

    src = sc.source
    try:
        robot = RobotParams(
            v_max=sc.robot.v_max, w_max=sc.robot.w_max, radius=sc.robot.radius,
            fov_radius=sc.robot.fov_radius,
        )  # fmt: skip
    except InputError as err:
        raise ScenarioError(src, "robot", str(err)) from None
    c = sc.controller
    try:
        schedule = GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form)
    except InputError as err:
        raise ScenarioError(src, "controller", str(err)) from None
    config = sc.tracker_config()
    motions = {}
    for j, p in enumerate(sc.perimeters):
        m = build_motion(p.motion, source=src, key=f"perimeters[{j}].motion")
        if m is not None:
            motions[p.name] = m
    try:
        pset = PerimeterSet(
            sc.initial_perimeters, motions=motions, merge_distance=sc.perimeter.merge_distance,
            split_delta=sc.perimeter.split_delta, fov_area=sc.perimeter.fov_area,
            seed=sc.simulation.seed,
        )  # fmt: skip
    except InputError as err:
        field_ = err.field if err.field.startswith("perimeter") else f"perimeter.{err.field}"
        raise ScenarioError(src, field_, err.problem) from None
    team = scenario_team(sc, robot)
    if controller is None:
        controller = scenario_controller(sc, schedule, config)
    if avoidance is FROM_SCENARIO:
        avoidance = scenario_avoidance(sc)
    planner = scenario_transit(sc) if transit is None else transit  # None: straight
    a = sc.allocation
    if spacing is None and a.spacing:
        from ..spacing import SpacingConfig

        spacing = SpacingConfig(gain=a.spacing_gain)
    kwargs: dict[str, Any] = {
        "controller": controller,
        "transit": planner,
        "allocation": allocation if allocation is not None else scenario_allocation(sc, planner),
        "avoidance": avoidance,
        "tracker": config,
        "spacing": spacing,
        "dt": sc.simulation.dt,
        "duration": sc.simulation.duration,
        "update_interval": sc.perimeter.update_every(sc.simulation.dt) * sc.simulation.dt,
        "snapshot_interval": sc.simulation.snapshot_interval,
        "name": sc.name,
    }
    if idleness is not FROM_SCENARIO:
        kwargs["idleness"] = idleness
    return ScenarioParts(pset, team, kwargs)


def robot_vehicle(r: RobotStart, robot: RobotSettings) -> Any:
    """The :class:`perimctl.VehicleModel` of a ``[[robots]]`` entry: its ``model`` built
    with its keys, its top speed (``v_max``, else ``robot.v_max``), ``robot.w_max`` and its
    footprint (``radius``, else ``robot.radius``)."""
    run = {"v_max": r.v_max or robot.v_max, "w_max": robot.w_max,
           "radius": r.radius or robot.radius}  # fmt: skip
    return r.part.build(r.part_keys(), run)


def scenario_team(sc: Scenario, robot: RobotParams) -> Team:
    """The team of a scenario: one unicycle model, or each robot's own model and body."""
    from ..team import Team

    if all(r.is_default_unicycle() for r in sc.robots):
        return Team.from_robot(
            sc.start_poses, robot, names=sc.robot_names, colours=[r.colour for r in sc.robots]
        )
    models: list[Any] = []
    for j, r in enumerate(sc.robots):
        try:
            v = robot_vehicle(r, sc.robot)
        except InputError as err:
            raise ScenarioError(sc.source, f"robots[{j}]", str(err)) from None
        same = [m for m in models if m == v and type(m) is type(v)]
        models.append(same[0] if same else v)  # equal models share one object (one group)
    try:
        return Team.mixed(
            sc.start_poses, models, radii=[r.radius or robot.radius for r in sc.robots],
            names=sc.robot_names, colours=[r.colour for r in sc.robots],
            fov_radius=robot.fov_radius,
        )  # fmt: skip
    except InputError as err:
        raise ScenarioError(sc.source, "robots", str(err)) from None


def scenario_controller(sc: Scenario, schedule: Any = None, config: Any = None) -> Any:
    """The tracking law ``controller.law`` names, with the scenario's gains.

    ``schedule``, ``config``: the :class:`perimctl.GainSchedule` of ``[controller]`` and
    the :class:`perimctl.TrackerConfig` of ``[navigation]`` (None: built here).
    """
    c = sc.controller
    if schedule is None:
        from ...control import GainSchedule

        schedule = GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form)
    config = sc.tracker_config() if config is None else config
    run = {"schedule": schedule, "nonlinear": config.nonlinear,
           "reference_speed": c.reference_speed, "v_max": sc.robot.v_max,
           "w_max": sc.robot.w_max}  # fmt: skip
    return c.part.build(c.part_keys(), run)


def scenario_transit(sc: Scenario) -> Any:
    """The transit planner ``navigation.transit`` names, with the ``[navigation.planner]``
    keys it takes (None: the world's straight-line default)."""
    from ..._settings import thaw
    from ...registry import REGISTRY

    part = REGISTRY.get("transit", sc.transit)
    given = thaw(dict(sc.navigation).get("planner", ())) or {}
    names = {f.name for f in part.fields()}
    keys = part.keys(**{k: v for k, v in given.items() if k in names})
    cfg = sc.tracker_config()
    thesis = all(r.is_default_unicycle() for r in sc.robots)
    run = {
        "radius": sc.robot.radius,
        "speed": cfg.transit_speed,
        "heading_gain": cfg.heading_gain,
        "footprints": None if thesis else tuple(r.radius or sc.robot.radius for r in sc.robots),
        "avoidance_margin": None if cfg.avoidance is None else cfg.avoidance.margin,
    }
    return part.build(keys, run)


def scenario_avoidance(sc: Scenario) -> Any:
    """The collision avoidance ``[navigation.avoidance]`` names, with its keys (None for
    ``avoidance = false``): an :class:`perimctl.AvoidanceConfig` for the default potential
    field, a :class:`perimctl.CBFConfig`, or a plug-in's part."""
    from ..._settings import freeze
    from ...registry import REGISTRY

    av = sc.navigation_kwargs().get("avoidance", {})
    if av is False:
        return None
    given = dict(av or {})
    part = REGISTRY.get("avoidance", str(given.pop("kind", "potential")))
    keys = part.keys(**{k: freeze(v) for k, v in given.items()})
    run = {"radius": sc.robot.radius, "v_max": sc.robot.v_max, "w_max": sc.robot.w_max}
    return part.build(keys, run)


def scenario_allocation(sc: Scenario, planner: Any = None) -> Any:
    """The allocation policy of a scenario's ``[allocation]`` table (a new one each call).

    ``planner``: the run's transit planner; one with path lengths
    (:meth:`perimctl.TransitBase.allocation_distances`) ranks the robots by them.
    """
    from ...navigation import TransitBase

    a = sc.allocation
    travel = None if planner is None else TransitBase.of(planner).allocation_distances()
    return a.part.build(a.part_keys(), {"travel": travel})


def default_policy(*, strategy: str = "greedy", travel: Any = None, **keys: Any) -> Any:
    """The allocation policy ``strategy`` of the registry, with ``keys`` (the others: its
    defaults; keys of other strategies are ignored, as in a scenario's ``[allocation]``).

    ``travel``: path lengths of a planner (None: straight-line distances).

    Examples
    --------
    >>> from perimctl.sim.scenario.parts import default_policy
    >>> p = default_policy(strategy="optimal", method="list", team="multiply")
    >>> type(p).__name__, p.team
    ('OptimalAllocation', 'multiply')
    """
    from ...registry import REGISTRY

    part = REGISTRY.get("allocation", strategy)
    names = {f.name for f in part.fields()}
    known = {f.name for p in REGISTRY.parts("allocation") for f in p.fields()}
    unknown = sorted(set(keys) - known)
    if unknown:
        mine = ", ".join(sorted(names)) or "none"
        raise InputError(
            f"allocation.{unknown[0]}",
            f"is a key of no allocation policy (those of {strategy!r}: {mine})",
        )
    mine = part.keys(**{k: v for k, v in keys.items() if k in names})
    return part.build(mine, {"travel": travel})
