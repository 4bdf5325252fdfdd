"""Validation of a parsed scenario document: every key, every rule, before anything runs.

:func:`validate_scenario` turns the dict :func:`tomllib.loads` returns into a
:class:`~perimctl.sim.scenario.schema.Scenario`, checking in file order:

1. ``format`` (absent: ``"perimctl-scenario/1"``; any other value is an error);
2. every key of every table against its schema field (type, bounds, choices;
   unknown keys are errors everywhere), the names of the parts the file names against
   the registry (:data:`perimctl.REGISTRY`) and their keys against the parts' keys
   classes;
3. the rules between keys: ``dt <= duration``, ``vd_min <= reference_speed <
   v_max``, ``merge_distance <= split_delta``, ``update_interval >= dt``;
4. the robots: unique names, matplotlib colours, start discs that do not overlap;
5. the perimeters: exactly one of ``samples`` and ``shape``, the shape and motion
   keys (type and range from their records), the samples
   (:func:`perimctl.perimeter.samples.validate_samples`: enough for the degree,
   finite, not repeated, not self-intersecting), the motion tables (built once);
6. the memory the run needs (:func:`~perimctl.sim.scenario.limits.check_run`),
   against what this machine has available;
7. the ``[navigation]`` table (:class:`perimctl.TrackerConfig` checks its values) and
   the parts the file names, each built once (their own checks, at the file's keys);
8. the initial perimeters against the split and merge rules (Sec. 3.1.3): no two
   neighbouring samples farther apart than ``split_delta`` (a static perimeter would
   split at the first update), fitted as a :class:`perimctl.PerimeterSet` (no
   perimeter inside another, Sec. 3.1.1, by :func:`perimctl.nested_pairs`; no
   self-intersecting curve), and no two perimeters within ``merge_distance`` of each
   other, overlapping or not (they would merge at the first update);
9. optionally, ``controller.wn`` above the largest ``|w_d|`` the initial paths
   need (Eq. 3.17-3.22: ``k2 = (wn^2 - w_d^2) / v_d`` must stay positive).

The first failing check raises a :class:`~perimctl.sim.scenario.errors.ScenarioError`
``<file>: <key path>: <problem>``.

Examples
--------
>>> import perimctl as pc
>>> from perimctl.sim.scenario.validate import validate_scenario
>>> doc = {"robots": [{"pose": [0.0, -4.0, 0.0]}],
...        "perimeters": [{"shape": {"kind": "circle", "radius": 2.0, "n": 40}}]}
>>> validate_scenario(doc, source="mini.toml").robots[0].name
'robot0'
>>> doc["controller"] = {"reference_speed": 0.6}
>>> try:
...     validate_scenario(doc, source="mini.toml")
... except pc.ScenarioError as err:
...     print(err)
mini.toml: controller.reference_speed: 0.6 m/s must be below robot.v_max = 0.5 m/s
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import Field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError
from .builders import build_motion_one, shape_samples
from .errors import ScenarioError
from .limits import check_run
from .schema import (
    FILE_TABLES,
    FORMAT,
    AllocationSettings,
    ControllerSettings,
    PerimeterSettings,
    PerimeterSource,
    RobotSettings,
    RobotStart,
    Scenario,
    SimulationSettings,
    TransitSettings,
    freeze,
)
from .values import (
    array_of_tables,
    check_setting,
    check_value,
    describe,
    model_spec,
    part_name,
    part_params,
    rekeyed,
    schema_of,
    table,
    text,
    vector,
)

__all__ = ["check_setting", "validate_scenario"]


def validate_scenario(
    data: Mapping[str, Any],
    *,
    source: str = "<scenario>",
    name: str | None = None,
    description: str = "",
    check_paths: bool = True,
) -> Scenario:
    """Validate a parsed scenario document (see the module docstring for the checks).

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
        Also check that ``controller.wn`` is above the largest
        ``|w_d| = |curvature| * reference_speed`` the initial paths need.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With a one-line ``<source>: <key path>: <problem>`` message (``<source>:
        <problem>`` when ``data`` is not a mapping).

    Examples
    --------
    >>> import perimctl as pc
    >>> doc = {"format": "v2", "robots": [], "perimeters": []}
    >>> try:
    ...     pc.scenario_from_dict(doc, source="new.toml")
    ... except pc.ScenarioError as err:
    ...     print(err)
    new.toml: format: must be 'perimctl-scenario/1' (or absent), got string 'v2'
    """
    src = source
    if not isinstance(data, Mapping):
        raise ScenarioError(
            src, "", f"must be a table of keys (a mapping), got {type(data).__name__}"
        )
    fmt = _format(src, data)
    table(src, "", dict(data), {"format", *FILE_TABLES})
    sim = _settings(src, data, "simulation", SimulationSettings)
    if sim.dt > sim.duration:
        raise ScenarioError(src, "simulation.dt", f"{sim.dt:g} s exceeds the duration")

    robot = _settings(src, data, "robot", RobotSettings)

    ctrl = _named(src, data.get("controller", {}), "controller", ControllerSettings)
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

    nav = _navigation(src, data.get("navigation", {}))
    alloc = _named(src, data.get("allocation", {}), "allocation", AllocationSettings)

    per = _settings(src, data, "perimeter", PerimeterSettings)
    if "fov_area" not in data.get("perimeter", {}):
        per = replace(per, fov_area=math.pi * robot.fov_radius**2)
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
        navigation=tuple((k, freeze(v)) for k, v in nav.items()),
        allocation=alloc,
        format=fmt,
    )
    check_run(sc)  # the memory of the run, before anything is fitted or allocated
    _check_robot_models(sc)
    _check_navigation(sc)
    _check_parts(sc)
    _check_split_gaps(sc)
    _check_perimeter_set(sc)
    _check_merge_distance(sc)
    if check_paths:
        _check_paths(sc)
    return sc


def _format(src: str, data: Mapping[str, Any]) -> str:
    fmt = data.get("format", FORMAT)
    if fmt != FORMAT:
        raise ScenarioError(src, "format", f"must be {FORMAT!r} (or absent), got {describe(fmt)}")
    return FORMAT


def _settings(src: str, data: Mapping[str, Any], name: str, cls: type) -> Any:
    """The table ``name`` of ``data`` as the schema record ``cls`` (defaults for absent keys)."""
    schema = schema_of(cls)
    tbl = table(src, name, data.get(name, {}), set(schema))
    return cls(
        **{
            k: check_value(src, f"{name}.{k}", tbl[k], hint, info)
            for k, (hint, info) in schema.items()
            if k in tbl
        }
    )


def _named(src: str, value: Any, key: str, cls: Any) -> Any:
    """A table naming a part (``cls``: its record) with the part's keys in ``params``."""
    own = schema_of(cls)
    tbl = table(src, key, value, None)
    kw = {k: check_value(src, f"{key}.{k}", tbl[k], hint, info) for k, (hint, info) in own.items()
          if k in tbl}  # fmt: skip
    name = kw.get(cls.BY, next(f.default for f in fields(cls) if f.name == cls.BY))
    return cls(**kw, params=part_params(src, key, tbl, cls.KIND, name, own=own))


def _robots(src: str, value: Any, robot: RobotSettings) -> tuple[RobotStart, ...]:
    if value is None:
        raise ScenarioError(src, "robots", "missing: add at least one [[robots]] table")
    from matplotlib.colors import is_color_like

    out: list[RobotStart] = []
    for i, tbl in enumerate(array_of_tables(src, "robots", value)):
        key = f"robots[{i}]"
        own = {k: check_setting(src, f"{key}.{k}", tbl[k], RobotStart, k)
               for k in ("model", "v_max", "radius") if k in tbl}  # fmt: skip
        params = part_params(src, key, tbl, "vehicle", own.get("model", "unicycle"),
                             own=schema_of(RobotStart))  # fmt: skip
        name = check_setting(src, f"{key}.name", tbl.get("name", f"robot{i}"), RobotStart, "name")
        colour = check_setting(
            src, f"{key}.colour", tbl.get("colour", f"C{i % 10}"), RobotStart, "colour"
        )
        if not is_color_like(colour):
            raise ScenarioError(src, f"{key}.colour", f"{colour!r} is not a matplotlib colour")
        if "pose" not in tbl:
            raise ScenarioError(src, f"{key}.pose", "missing (pose = [x, y, theta])")
        pose = check_setting(src, f"{key}.pose", tbl["pose"], RobotStart, "pose")
        if any(r.name == name for r in out):
            raise ScenarioError(src, f"{key}.name", f"duplicate robot name {name!r}")
        out.append(RobotStart(name, colour, pose, **own, params=params))
    _check_start_discs(src, out, robot)
    return tuple(out)


def _check_start_discs(src: str, robots: list[RobotStart], robot: RobotSettings) -> None:
    """No two start discs overlap: robots ``i``, ``j`` start at least ``r_i + r_j`` apart,
    each with its own ``robots[i].radius`` or ``robot.radius`` (the first such pair is
    named, with the keys of the two radii)."""
    if len(robots) < 2:
        return
    from scipy.spatial import cKDTree

    xy = np.array([r.pose[:2] for r in robots])
    rad = np.array([r.radius or robot.radius for r in robots], dtype=float)
    pairs = cKDTree(xy).query_pairs(2 * float(rad.max()), output_type="ndarray")
    if len(pairs):  # (query_pairs keeps d <= r: a pair exactly r_i + r_j apart does not overlap)
        gap = np.hypot(*(xy[pairs[:, 0]] - xy[pairs[:, 1]]).T)
        pairs = pairs[gap < rad[pairs[:, 0]] + rad[pairs[:, 1]]]
    if len(pairs):
        i, j = sorted(pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0])
        d = float(np.hypot(*(xy[i] - xy[j])))

        def key(k: int) -> str:
            return f"robots[{k}].radius" if robots[k].radius else "robot.radius"

        need = float(rad[i] + rad[j])
        what = (
            f"2 * robot.radius = {need:g} m" if key(i) == key(j) == "robot.radius"
            else f"{key(i)} + {key(j)} = {need:g} m"
        )  # fmt: skip
        raise ScenarioError(
            src,
            f"robots[{j}].pose",
            f"starts {d:.3g} m from robots[{i}] ({robots[i].name!r}), closer than {what}",
        )


def _perimeters(src: str, value: Any, per: PerimeterSettings) -> tuple[PerimeterSource, ...]:
    if value is None:
        raise ScenarioError(src, "perimeters", "missing: add at least one [[perimeters]] table")
    allowed = {f.name for f in fields(PerimeterSource)}
    out: list[PerimeterSource] = []
    for j, tbl in enumerate(array_of_tables(src, "perimeters", value)):
        key = f"perimeters[{j}]"
        table(src, key, tbl, allowed)
        name = text(src, f"{key}.name", tbl.get("name", f"P{j}"))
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
                    src, f"{key}.samples", f"must be an array of [x, y] pairs, got {describe(raw)}"
                )
            pts = np.array(
                [vector(src, f"{key}.samples[{i}]", p, 2) for i, p in enumerate(raw)], dtype=float
            ).reshape(-1, 2)
            skey = f"{key}.samples"
        else:
            shape = model_spec(src, f"{key}.shape", tbl["shape"])
            pts = shape_samples(src, f"{key}.shape", shape)
            skey = f"{key}.shape"
        _check_samples(src, skey, pts, name, per.degree)
        pts.setflags(write=False)
        out.append(PerimeterSource(name, pts, shape, _motion(src, key, tbl.get("motion", []))))
    return tuple(out)


def _check_samples(src: str, key: str, pts: np.ndarray, name: str, degree: int) -> None:
    """The perimeter package's sample checks, reported at ``key``."""
    from ...perimeter.samples import validate_samples

    try:
        validate_samples(pts, name=name, degree=degree)
    except InputError as err:
        raise ScenarioError(src, key, err.problem) from None


def _motion(src: str, key: str, raw: Any) -> tuple:
    """The motion table(s) of a perimeter, each built once to check its keys and values."""
    if isinstance(raw, dict):
        raw = [raw]
    if not isinstance(raw, list):
        raise ScenarioError(
            src, f"{key}.motion", f"must be a table or an array of tables, got {describe(raw)}"
        )
    keys = [f"{key}.motion[{i}]" if len(raw) > 1 else f"{key}.motion" for i in range(len(raw))]
    motion = tuple(model_spec(src, k, m) for k, m in zip(keys, raw, strict=True))
    for k, m in zip(keys, motion, strict=True):
        build_motion_one(src, k, m)
    return motion


def _navigation(src: str, value: Any) -> dict[str, Any]:
    """``[navigation]``: the keys of :class:`perimctl.TrackerConfig` typed by their defaults,
    the transit planner and its ``planner`` table, the avoidance table."""
    from ...navigation import TrackerConfig

    tf = {f.name: f for f in fields(TrackerConfig) if f.name not in {"speed", "avoidance"}}
    tbl = table(src, "navigation", value, set(tf) | {"avoidance", "transit", "planner"})
    transit = TransitSettings().transit
    if "transit" in tbl:
        transit = check_setting(src, "navigation.transit", tbl["transit"], TransitSettings,
                                "transit")  # fmt: skip
    out: dict[str, Any] = {}
    for k, v in tbl.items():
        if k == "transit":
            out[k] = transit
        elif k == "planner":  # (the keys of the transit planners, as given)
            params = part_params(src, "navigation.planner", table(src, "navigation.planner",
                                 v, None), "transit", transit)  # fmt: skip
            out[k] = dict(params)
        elif k == "avoidance":
            if v is False:
                out[k] = False
                continue
            out[k] = _avoidance(src, v)
        else:
            out[k] = _typed_like_default(src, f"navigation.{k}", v, tf[k])
    return out


def _avoidance(src: str, value: Any) -> dict[str, Any]:
    """``[navigation.avoidance]``: ``kind`` (a registered avoidance) and its keys, typed."""
    raw = table(src, "navigation.avoidance", value, None)
    kind = part_name(src, "navigation.avoidance.kind", raw.get("kind", "potential"), "avoidance")
    out: dict[str, Any] = {"kind": kind} if "kind" in raw else {}
    out.update(part_params(src, "navigation.avoidance", raw, "avoidance", kind,
                           own={"kind": None}, shared=False))  # fmt: skip
    return out


def _typed_like_default(src: str, key: str, value: Any, f: Field) -> Any:
    """A ``[navigation]`` value of the type of the config field's default (None: a number)."""
    default = f.default
    if isinstance(default, bool):
        return check_value(src, key, value, bool)
    if isinstance(default, str):
        return check_value(src, key, value, str)
    return check_value(src, key, value, float)


def _check_robot_models(sc: Scenario) -> None:
    """Each robot's own model parameters against the tracker's speed and the designer's ranges.

    A robot's top speed (``robots[i].v_max``, else ``robot.v_max``) must exceed
    ``controller.reference_speed`` (by the spacing controller's largest change with
    ``allocation.spacing``); a robot not commanded like a unicycle ``(v, w)`` (a drone, a
    car) refuses the package's laws but the thesis's (which the world adapts to the
    package's models) and its CBF filter; and the parameters of the package's drone and car
    must lie in the ranges of :data:`perimctl.control.design.MODEL_BOUNDS` (and
    ``controller.wn`` in [0.01, 100] rad/s), where their tracking law can be designed; the
    message names the file's own key.
    """
    from .parts import robot_vehicle

    src, ref = sc.source, sc.controller.reference_speed
    change = 0.0
    if sc.allocation.spacing:
        from ..spacing import SpacingConfig

        change = SpacingConfig().max_change
    bounds: dict[str, tuple[float, float]] | None = None
    law = sc.controller.part
    if sc.navigation_kwargs().get("nonlinear", False) and "nonlinear" not in law.context:
        raise ScenarioError(
            src, "navigation.nonlinear", "chooses the thesis law's variant; controller.law "
            f"= {law.name!r} has none (set one of the two)",
        )  # fmt: skip
    cbf = sc.avoidance_kind == "cbf"
    for i, r in enumerate(sc.robots):
        key = f"robots[{i}]"
        v, vkey = (r.v_max, f"{key}.v_max") if r.v_max else (sc.robot.v_max, "robot.v_max")
        if r.v_max and not r.v_max > ref:
            raise ScenarioError(
                src, vkey, f"must be > controller.reference_speed ({ref:g} m/s), got {v:g}"
            )
        if change and not ref * (1 + change) < v:
            raise ScenarioError(
                src,
                vkey,
                f"must be > controller.reference_speed x (1 + {change:g}) = "
                f"{ref * (1 + change):g} m/s (the fastest reference with allocation.spacing), "
                f"got {v:g}",
            )
        if r.model == "unicycle":
            continue
        try:
            vehicle = robot_vehicle(r, sc.robot)
        except InputError as err:
            if err.field.rsplit(".", 1)[-1] == "v_max":
                raise ScenarioError(src, vkey, err.problem) from None
            raise rekeyed(src, key, err, {f.name for f in r.part.fields()}) from None
        if tuple(vehicle.input_names) != ("v", "w") and (
            (law.origin == "perimctl" and law.name != "thesis") or cbf
        ):
            what = f"controller.law = {law.name!r}" if law.name != "thesis" else (
                "navigation.avoidance.kind = 'cbf'")  # fmt: skip
            raise ScenarioError(
                src, f"{key}.model", f"is {r.model!r}, but {what} is for unicycle teams"
            )
        if r.part.origin != "perimctl":
            continue
        if bounds is None:
            from ...control.design import models

            bounds = models.MODEL_BOUNDS
            wn = sc.controller.wn
            if not 1e-2 <= wn <= 1e2:  # (the range of design_tracking's wn)
                raise ScenarioError(
                    src,
                    "controller.wn",
                    f"must be in [0.01, 100] rad/s with a {r.model} robot ({key}), got {wn:g}",
                )
        keys = r.part_keys()
        for name in ("v_max", *(f.name for f in fields(keys) if f.name in bounds)):
            value = v if name == "v_max" else float(vars(keys)[name])
            lo, hi = bounds[name]
            if lo <= value <= hi or (name == "lag" and value == 0.0):
                continue
            where = f"0 or in [{lo:g}, {hi:g}]" if name == "lag" else f"in [{lo:g}, {hi:g}]"
            k = vkey if name == "v_max" else f"{key}.{name}"
            raise ScenarioError(
                src, k, f"must be {where} for a {r.model} robot's controller, got {value:g}"
            )


def _check_parts(sc: Scenario) -> None:
    """The controller, transit planner, allocation policy and avoidance the file names,
    built once with its keys (their own checks; an error names the key of the file)."""
    from ...registry import REGISTRY
    from . import parts

    src = sc.source
    checks = (
        ("controller", sc.controller.part, lambda: parts.scenario_controller(sc)),
        ("navigation.planner", REGISTRY.get("transit", sc.transit),
         lambda: parts.scenario_transit(sc)),
        ("allocation", sc.allocation.part, lambda: parts.scenario_allocation(sc)),
    )  # fmt: skip
    for key, part, build in checks:
        try:
            build()
        except ScenarioError:
            raise
        except InputError as err:
            raise rekeyed(src, key, err, {f.name for f in part.fields()}) from None


def _check_navigation(sc: Scenario) -> None:
    """The avoidance part the file names (built once; the CBF filter's reach for the shared
    robot), the :class:`perimctl.TrackerConfig` and the planner's tolerance."""
    from ...navigation import CBFConfig, RobotParams
    from ...registry import REGISTRY
    from .parts import scenario_avoidance

    kind = sc.avoidance_kind
    try:
        av = scenario_avoidance(sc)
        if isinstance(av, CBFConfig):
            av.check_reach(RobotParams(v_max=sc.robot.v_max, w_max=sc.robot.w_max,
                                       radius=sc.robot.radius))  # fmt: skip
    except InputError as err:
        names = {f.name for f in REGISTRY.get("avoidance", kind).fields()}
        raise rekeyed(sc.source, "navigation.avoidance", err, names) from None
    try:
        sc.tracker_config()
    except InputError as err:
        field_ = err.field.replace("tracker.", "navigation.", 1)
        raise ScenarioError(sc.source, field_, err.problem) from None
    pl = sc.planner_settings()
    if pl.tolerance >= sc.robot.radius + pl.margin:
        raise ScenarioError(
            sc.source,
            "navigation.planner.tolerance",
            f"{pl.tolerance:g} m must be below robot.radius + margin = "
            f"{sc.robot.radius + pl.margin:g} m",
        )


def _check_perimeter_set(sc: Scenario) -> None:
    """The fitted initial perimeters form a :class:`perimctl.PerimeterSet` (its checks).

    Containment is the perimeter package's own test (:func:`perimctl.nested_pairs`,
    the one the set runs), reported here with the key paths of both perimeters.
    """
    from ...perimeter import PerimeterError, PerimeterSet, nested_pairs

    perims = sc.initial_perimeters
    pairs = nested_pairs(perims)
    if pairs:
        i, j = min(pairs)
        raise ScenarioError(
            sc.source,
            f"perimeters[{i}]",
            f"lies totally inside perimeter {perims[j].name!r} (perimeters[{j}]); "
            "no perimeter may lie inside another (Sec. 3.1.1)",
        )
    try:
        PerimeterSet(
            perims,
            merge_distance=sc.perimeter.merge_distance,
            split_delta=sc.perimeter.split_delta,
            fov_area=sc.perimeter.fov_area,
        )
    except PerimeterError as err:
        names = [p.name for p in sc.perimeters]
        key = f"perimeters[{names.index(err.name)}]" if err.name in names else "perimeters"
        raise ScenarioError(sc.source, key, err.problem) from None
    except InputError as err:
        raise ScenarioError(sc.source, f"perimeter.{err.field}", err.problem) from None


def _check_split_gaps(sc: Scenario) -> None:
    """No initial perimeter has neighbouring samples farther apart than ``split_delta``.

    Such a gap is where a split opens (Sec. 3.1.3.4): the initial perimeters would
    start splitting (a circle of radius 10 m with 100 samples, 0.63 m apart, splits into
    pieces at the first update although nothing moved). The first offending sample
    pair is named with the sample count a shape would need.
    """
    delta = sc.perimeter.split_delta
    for j, p in enumerate(sc.perimeters):
        pts = p.samples
        gaps = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
        k = int(np.argmax(gaps))
        if gaps[k] <= delta:
            continue
        if p.shape is None:
            fix = "add samples between them"
            key = f"perimeters[{j}].samples"
        else:
            need = math.ceil(len(pts) * float(gaps.max()) / delta * 1.01)
            fix = f"use n >= {need}"
            key = f"perimeters[{j}].shape"
        raise ScenarioError(
            sc.source,
            key,
            f"samples {k} and {(k + 1) % len(pts)} are {gaps[k]:.3g} m apart, more than "
            f"perimeter.split_delta = {delta:g} m: the perimeter would split where nothing "
            f"moved; {fix} or raise perimeter.split_delta",
        )


def _check_merge_distance(sc: Scenario) -> None:
    """No two initial perimeters within ``merge_distance`` (overlapping or close).

    They would be merged at the first update (:func:`perimctl.merge_groups`, the
    predicate the perimeter set applies), so the file would not describe the scene
    that is simulated.
    """
    from ...perimeter import merge_groups

    perims = sc.initial_perimeters
    groups = merge_groups(perims, merge_distance=sc.perimeter.merge_distance)
    if not groups:
        return
    i, j = sorted(groups[0])[:2]
    gap = perims[i].polygon.distance(perims[j].polygon)
    how = "overlaps" if gap == 0.0 else f"lies {gap:.3g} m from"
    raise ScenarioError(
        sc.source,
        f"perimeters[{j}]",
        f"{how} perimeter {perims[i].name!r} (perimeters[{i}]), within "
        f"perimeter.merge_distance = {sc.perimeter.merge_distance:g} m: the two would merge at "
        "the first update; move them apart or give them as one perimeter",
    )


def _check_paths(sc: Scenario) -> None:
    """``wn`` must exceed the largest |w_d| = |kappa| v_ref of every initial path."""
    perims = sc.initial_perimeters
    worst, where, kmax = 0.0, "", 0.0
    for p in perims:
        k = float(np.max(np.abs(p.curvature(p.calculated_params))))
        if k * sc.controller.reference_speed > worst:
            worst, where, kmax = k * sc.controller.reference_speed, p.name, k
    from ...control import GainSchedule

    c = sc.controller
    try:
        gs = GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form)
    except InputError as err:
        raise ScenarioError(sc.source, "controller", str(err)) from None
    try:
        gs.check_path(worst)
    except InputError:
        raise ScenarioError(
            sc.source, "controller.wn", _path_problem(sc, worst, where, kmax)
        ) from None


def _path_problem(sc: Scenario, wd: float, where: str, kmax: float) -> str:
    """Why ``wn`` cannot follow the sharpest bend, naming both causes and the fixes.

    The turn rate the tracker must hold is ``|w_d| = curvature x reference_speed``
    (Eq. 3.22 needs ``wn > |w_d|``): either the controller is too slow for the shape
    or the shape bends too sharply for the controller.
    """
    c = sc.controller
    j = [p.name for p in sc.perimeters].index(where)
    src = "samples" if sc.perimeters[j].shape is None else "shape"
    return (
        f"{c.wn:g} rad/s is not above the largest |w_d| = {wd:.3g} rad/s the paths need: "
        f"perimeter {where!r} (perimeters[{j}].{src}) bends with curvature {kmax:.3g} 1/m "
        f"(radius {1 / kmax:.3g} m) and the reference runs at controller.reference_speed = "
        f"{c.reference_speed:g} m/s; raise controller.wn above {wd:.3g} rad/s, or lower "
        f"controller.reference_speed below {c.wn / kmax:.3g} m/s, or give the shape no bend "
        f"sharper than radius {c.reference_speed / c.wn:.3g} m (larger or smoother)"
    )
