"""Scenario files: TOML text -> a validated, immutable :class:`Scenario`.

A scenario describes one simulation: the time grid, the robot team, the
tracking controller, the perimeter-representation parameters and the initial
perimeters with their motion models (thesis Ch. 3 pipeline, Ch. 4 set-up).

Layout of a file (every table and key is optional except ``[[robots]]`` and
``[[perimeters]]``)::

    # One-line description (the first comment line is what `perimctl scenarios` shows).
    format = "perimctl-scenario/1"   # file format version (absent: version 1)
    [simulation]       # duration, dt, seed, snapshot_interval
    [robot]            # v_max, w_max, radius, fov_radius (shared by the whole team)
    [[robots]]         # name, colour, pose = [x, y, theta], model (+ its keys)  (one per robot)
    [controller]       # xi, wn, reference_speed, vd_min, form, law (+ its keys)
    [navigation]       # d_in, d_out, ..., [navigation.avoidance] (kind + its keys),
                       # transit = "straight" | "hazard_aware", [navigation.planner] (its keys)
    [allocation]       # strategy (+ its keys: method, team, ...), spacing, spacing_gain
    [perimeter]        # degree, n_calculated, merge_distance, split_delta, fov_area,
                       # update_interval
    [[perimeters]]     # name, samples = [[x, y], ...] | shape = {kind = ..., ...},
                       # motion = {kind = ..., ...} or a list of them (summed);
                       # kinds: static, random_walk, radial, morph, noise, pinch

The names of the parts (``model``, ``law``, ``transit``, the avoidance ``kind``,
``strategy``, the shape and motion ``kind``) are those of the registry
(:data:`perimctl.REGISTRY`: the package's parts and the plug-ins'), and a part's keys are
those of its keys class, in the table that names it (see :mod:`perimctl.registry`).

Versions: the top-level key ``format = "perimctl-scenario/1"`` names the file
format (the built-in files carry it, after their description). A file without it
is read as version 1, so files written before the key existed keep loading; any
other value is an error naming ``format``. :attr:`Scenario.format` records it.

Validation is complete before anything runs: unknown keys, wrong types or
lengths, non-positive steps and limits, overlapping start poses, perimeters
with too few, repeated or self-intersecting samples, a perimeter inside another
and a natural frequency ``wn`` not above the largest ``|w_d|`` the initial paths
need all raise :class:`ScenarioError`, whose message is one line
``<file>: <key path>: <problem>``.

One job per module:

* :mod:`~perimctl.sim.scenario.schema` -- the typed records, each default
  written once, with the unit, meaning and bounds of every key;
* :mod:`~perimctl.sim.scenario.values` -- one value against its schema type;
* :mod:`~perimctl.sim.scenario.validate` -- a parsed document -> :class:`Scenario`;
* :mod:`~perimctl.sim.scenario.files` -- TOML text, files, the built-in scenarios;
* :mod:`~perimctl.sim.scenario.builders` -- shapes and motion models from specs,
  the fitted initial perimeters;
* :mod:`~perimctl.sim.scenario.parts` -- the parts of a validated scenario (team,
  controller, planner, policy, avoidance), built from the registry;
* :mod:`~perimctl.sim.scenario.keys` -- :data:`SCENARIO_KEYS` and the key table of
  the scenario guide, rendered from the schema;
* :mod:`~perimctl.sim.scenario.grid` -- :func:`grid_scenario`, the benchmark scene.

The scenario guide's key table (``docs/guide/scenarios.md``) is generated: after changing
the schema, run ``python -m perimctl.sim.scenario --readme-table`` and paste its output
between the ``<!-- scenario-keys:start -->`` and ``<!-- scenario-keys:end -->`` markers
(``tests/test_scenario_keys.py`` fails while they differ).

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

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import (  # noqa: F401
        builders,
        errors,
        files,
        grid,
        keys,
        limits,
        parts,
        schema,
        validate,
        values,
    )
    from .builders import build_motion as build_motion
    from .errors import ScenarioError
    from .files import list_scenarios, load_scenario, scenario_from_dict, scenario_from_toml
    from .grid import grid_scenario
    from .keys import SCENARIO_KEYS
    from .keys import readme_table as readme_table
    from .schema import FORMAT as FORMAT
    from .schema import (
        MOTION_KINDS,
        AllocationSettings,
        ControllerSettings,
        ModelSpec,
        PerimeterSettings,
        PerimeterSource,
        PlannerSettings,
        RobotSettings,
        RobotStart,
        Scenario,
        SimulationSettings,
        TransitSettings,
    )
else:
    from ..._lazy import attach as _attach

    # submodules load on first use (perimctl._lazy): listing the built-in scenarios imports
    # neither the schema nor the validation
    __getattr__, __dir__ = _attach(
        __name__,
        ("builders", "errors", "files", "grid", "keys", "limits", "parts", "schema", "validate",
         "values"),
        names={
            "build_motion": "builders",
            "ScenarioError": "errors",
            "list_scenarios": "files", "load_scenario": "files", "scenario_from_dict": "files",
            "scenario_from_toml": "files",
            "grid_scenario": "grid",
            "SCENARIO_KEYS": "keys", "readme_table": "keys",
            "FORMAT": "schema", "MOTION_KINDS": "schema", "AllocationSettings": "schema",
            "ControllerSettings": "schema", "ModelSpec": "schema", "PerimeterSettings": "schema",
            "PerimeterSource": "schema", "PlannerSettings": "schema", "RobotSettings": "schema",
            "RobotStart": "schema", "Scenario": "schema", "SimulationSettings": "schema",
            "TransitSettings": "schema",
        },
    )  # fmt: skip

__all__ = [
    "MOTION_KINDS",
    "SCENARIO_KEYS",
    "AllocationSettings",
    "ControllerSettings",
    "ModelSpec",
    "PerimeterSettings",
    "PerimeterSource",
    "PlannerSettings",
    "RobotSettings",
    "RobotStart",
    "Scenario",
    "ScenarioError",
    "SimulationSettings",
    "TransitSettings",
    "grid_scenario",
    "list_scenarios",
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_toml",
]
