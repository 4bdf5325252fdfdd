"""The log of one simulation: :class:`SimulationResult`, its ``.npz`` I/O and summary.

Row ``k`` of every per-step array describes time ``time[k] = k * dt``: the
robot poses at that instant and what the navigation computed from them
(commands applied over ``[t_k, t_k + dt)``, the reference, the tracking error
of Eq. 3.10, the assigned perimeter and the phase). There are ``n_steps + 1``
rows: the initial instant and the state after every step.

Examples
--------
>>> import numpy as np
>>> from perimctl.sim.result import _example_result
>>> res = _example_result()
>>> res.poses.shape, res.perimeter_ids
((3, 1, 3), ('P0',))
>>> sorted(res.summary())[:4]
['coverage', 'dt', 'duration', 'events']

Every key of the summary (and of ``summary.json``), with its unit and meaning, is in
:data:`SUMMARY_KEYS`; the user guide's page *summary.json* shows it as a table.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_write_bytes
from .idleness import IdlenessLog

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "CONVERGENCE_RADIUS",
    "SUMMARY_DIGITS",
    "SUMMARY_KEYS",
    "EventRecord",
    "PerimeterSnapshot",
    "SimulationResult",
    "SwapRecord",
]

#: Position error (m) below which a tracking robot counts as converged (summary).
CONVERGENCE_RADIUS = 0.2

#: Significant digits of the floats written to ``summary.json``
#: (:meth:`SimulationResult.json_summary`; the in-memory summary keeps full precision).
SUMMARY_DIGITS = 6

#: Every key path of the run summary: ``path -> (unit, meaning)``.
#:
#: A path joins the keys of nested objects with ``.``; ``[]`` stands for every element of a
#: list of objects. The unit is ``""`` for text, flags, ids and containers; ``"count"`` and
#: ``"fraction"`` (0 to 1) are dimensionless. ``null`` (None) means "does not apply" as the
#: meaning says. The user guide's page *summary.json* is this table (tests/test_summary.py
#: checks that the two agree and that every key a run writes is here).
#:
#: :meta hide-value:
SUMMARY_KEYS: dict[str, tuple[str, str]] = {
    "scenario": ("", "scenario name"),
    "seed": ("", "random seed of the run"),
    "duration": ("s", "simulated time covered"),
    "dt": ("s", "simulation step"),
    "wall_time_s": ("s", "wall-clock time the run took"),
    "steps_per_second": (
        "steps/s", "simulation steps per wall-clock second; null if the wall time is 0"),
    "min_interrobot_distance": (
        "m", "smallest centre distance of two robots over the run; null with one robot"),
    "robot_radius": ("m", "robot radius of the run"),
    "robots": ("", "one object per robot, in team order"),
    "robots[].name": ("", "robot name"),
    "robots[].inputs": (
        "", "names of the two command components, in order: the vehicle model's input "
        "names (unicycle v, w; car v, sigma; drone vx, vy)"),
    "robots[].max_abs_v": (
        "m/s", "largest absolute commanded speed v (unicycle, car)"),
    "robots[].max_abs_w": ("rad/s", "largest absolute commanded turn rate w (unicycle)"),
    "robots[].max_abs_sigma": (
        "rad/s", "largest absolute commanded steering rate sigma (car)"),
    "robots[].max_abs_vx": (
        "m/s", "largest absolute commanded velocity component vx, world frame (drone)"),
    "robots[].max_abs_vy": (
        "m/s", "largest absolute commanded velocity component vy, world frame (drone)"),
    "robots[].time_to_converge": (
        "s", f"first time the robot is tracking with position error below "
        f"{CONVERGENCE_RADIUS:g} m; null if never"),
    "robots[].rms_tracking_error": (
        "m", "RMS position error over the tracking steps from convergence on; null if the "
        "robot never converged"),
    "robots[].final_perimeter": ("", "id of the perimeter assigned at the end; null if none"),
    "robots[].model": ("", "vehicle model: unicycle, drone, car or a custom model's kind"),
    "robots[].limits": ("", "actuator limits of the vehicle model, by name"),
    "robots[].limits.v_max": ("m/s", "speed limit"),
    "robots[].limits.w_max": ("rad/s", "turn-rate limit (unicycle)"),
    "robots[].limits.lag": ("s", "velocity time constant (drone; 0: none)"),
    "robots[].limits.wheelbase": ("m", "wheelbase (car)"),
    "robots[].limits.steer_max": ("rad", "steering-angle limit (car)"),
    "robots[].limits.steer_rate_max": ("rad/s", "steering-rate limit (car)"),
    "robots[].radius": ("m", "footprint radius"),
    "robots[].hazard_exposure_s": (
        "s", "time with the footprint inside a region other than the assigned perimeter's; "
        "null if not recorded"),
    "robots[].hazard_exposure_m": (
        "m", "path driven with the footprint so; null if not recorded"),
    "robots[].hazard_exposure_transit_s": (
        "s", "the part of hazard_exposure_s in transit, in regions the robot entered "
        "(without time_leaving_s); null if not recorded"),
    "robots[].transit_time_s": ("s", "time in transit"),
    "robots[].started_inside": (
        "", "true if the robot starts the run exposed; null if not recorded"),
    "robots[].time_leaving_s": (
        "s", "exposure time getting out of a region at the start of a transit that starts "
        "exposed (at the start, or sent away from the perimeter it tracked); null if not "
        "recorded"),
    "events": ("", "merges and splits, in time order"),
    "events[].t": ("s", "time of the event"),
    "events[].kind": ("", "merge or split"),
    "events[].before": ("", "ids of the perimeters that disappeared"),
    "events[].after": ("", "ids of the perimeters that replaced them"),
    "coverage": ("", "one object per simulated second"),
    "coverage[].t": ("s", "time of the sample (the step nearest the whole second)"),
    "coverage[].n_perimeters": ("count", "perimeters in existence"),
    "coverage[].n_covered": ("count", "perimeters with at least one robot tracking them"),
    "coverage[].n_tracking": ("count", "robots tracking"),
    "perimeters": (
        "", "boundary idleness of every perimeter that existed, in order of appearance "
        "(this key and the next ones up to idleness.series[].fresh_fraction only when "
        "idleness is measured)"),
    "perimeters[].name": ("", "perimeter id"),
    "perimeters[].length": ("m", "arc length at its last observation"),
    "perimeters[].mean_idleness": (
        "s", "time average over its life of the mean idleness of its points (a point never "
        "seen counts from the perimeter's appearance)"),
    "perimeters[].worst_idleness": (
        "s", "largest idleness of any of its points over its life; null if never_seen_points "
        "is not 0"),
    "perimeters[].seen_fraction": (
        "fraction", "share of its boundary points seen at least once"),
    "perimeters[].never_seen_points": (
        "count", "boundary points (of idleness.points) never seen during its life"),
    "mean_idleness": (
        "s", "mean idleness of the run: the perimeters' mean_idleness weighted by length "
        "times lifetime"),
    "worst_idleness": (
        "s", "largest worst_idleness of the perimeters; null if never_seen_points is not 0"),
    "never_seen_points": ("count", "the perimeters' never_seen_points, summed"),
    "idleness": ("", "idleness settings and time series"),
    "idleness.fov_radius": (
        "m", "field-of-view radius: a point is seen when a robot is this close"),
    "idleness.window": ("s", "the window of fresh_fraction"),
    "idleness.points": ("count", "boundary points per perimeter"),
    "idleness.series": (
        "", "one object per simulated second (the first observation at or after it)"),
    "idleness.series[].t": ("s", "observation time"),
    "idleness.series[].mean_idleness": (
        "s", "mean idleness of the boundary points in existence (a point never seen counts "
        "from its perimeter's appearance)"),
    "idleness.series[].worst_idleness": (
        "s", "largest idleness of a boundary point in existence; null while seen_fraction "
        "is below 1"),
    "idleness.series[].seen_fraction": (
        "fraction", "share of the boundary points in existence seen at least once so far"),
    "idleness.series[].fresh_fraction": (
        "fraction", "share of the boundary points in existence with idleness at most "
        "idleness.window (a point never seen counts from its perimeter's appearance)"),
    "hazard_exposure_s": ("s", "the robots' hazard_exposure_s, summed; null if not recorded"),
    "hazard_exposure_m": ("m", "the robots' hazard_exposure_m, summed; null if not recorded"),
    "hazard_exposure_transit_s": (
        "s", "the robots' hazard_exposure_transit_s, summed; null if not recorded"),
    "transit_time_s": ("s", "the robots' transit_time_s, summed"),
}  # fmt: skip

_FORMAT = "perimctl-simulation-log/1"
_ARRAYS = ("time", "poses", "commands", "references", "errors", "assigned", "phase", "n_perimeters")


@dataclass(frozen=True)
class EventRecord:
    """A merge or split that happened during the run.

    Attributes
    ----------
    t : float
        Simulated time of the event, s.
    kind : str
        ``"merge"`` or ``"split"``.
    before, after : tuple of str
        Perimeter ids that disappeared and the ids that replaced them.
    """

    t: float
    kind: str
    before: tuple[str, ...]
    after: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready ``{t, kind, before, after}``."""
        return {
            "t": self.t,
            "kind": self.kind,
            "before": list(self.before),
            "after": list(self.after),
        }


@dataclass(frozen=True)
class SwapRecord:
    """A robot leaving its perimeter for another at an exit point (Sec. 3.3.5).

    Attributes
    ----------
    t : float
        Simulated time, s.
    robot : str
        Robot name.
    before, after : str
        The perimeter it left and the one it heads to.
    """

    t: float
    robot: str
    before: str
    after: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready ``{t, robot, before, after}``."""
        return {"t": self.t, "robot": self.robot, "before": self.before, "after": self.after}


@dataclass(frozen=True, eq=False)
class PerimeterSnapshot:
    """The perimeters at one instant.

    Attributes
    ----------
    t : float
        Simulated time, s.
    samples : mapping of str to (n, 2) array
        Knot samples per perimeter id.
    calculated : mapping of str to (m, 2) array
        Calculated (De Boor) samples per perimeter id.
    """

    t: float
    samples: Mapping[str, np.ndarray] = field(repr=False)
    calculated: Mapping[str, np.ndarray] = field(repr=False)

    @property
    def ids(self) -> tuple[str, ...]:
        """Perimeter ids present at this instant."""
        return tuple(self.samples)

    def plot(self, ax: Axes, *, label: str | None = None, **style: Any) -> None:
        """Draw every perimeter of the snapshot as a closed curve on ``ax``.

        ``style`` goes to ``ax.plot`` (colour, lw, alpha, ...); ``label`` is given
        to the first curve only, so a legend shows one entry per snapshot.

        Examples
        --------
        >>> import matplotlib.pyplot as plt
        >>> from perimctl.sim.result import _example_result
        >>> snap = _example_result().snapshots[0]
        >>> fig, ax = plt.subplots()
        >>> snap.plot(ax, color="0.3", label="t = 0")
        >>> len(ax.lines), ax.lines[0].get_label()
        (1, 't = 0')
        >>> plt.close(fig)
        """
        for j, pid in enumerate(self.calculated):
            c = np.asarray(self.calculated[pid])
            closed = np.vstack([c, c[:1]])
            ax.plot(closed[:, 0], closed[:, 1], label=label if j == 0 else None, **style)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Everything a run produced (arrays are read-only).

    Attributes
    ----------
    scenario : str
        Scenario name.
    seed : int
        Seed used.
    dt : float
        Step, s.
    robot_names, robot_colours : tuple of str
        Team, in robot index order.
    robot_radius, v_max, w_max : float
        Robot radius (m) and actuator limits (m/s, rad/s) of the run.
    time : (T,) array
        ``k * dt``.
    poses : (T, R, 3) array
        ``[x, y, theta]`` per robot.
    commands : (T, R, 2) array
        Saturated commands applied from that instant: the robot's two vehicle inputs
        (:meth:`input_names`; ``[v, w]`` for a unicycle).
    references : (T, R, 5) array
        ``[x_d, y_d, theta_d, v_d, w_d]``.
    errors : (T, R, 3) array
        ``[e_x, e_y, e_theta]`` in the robot frame (Eq. 3.10).
    assigned : (T, R) int array
        Index into :attr:`perimeter_ids` of the assigned perimeter, -1 if none.
    perimeter_ids : tuple of str
        Every perimeter id that existed during the run.
    phase : (T, R) int array
        Index into :attr:`phase_names`.
    phase_names : tuple of str
        Navigation phase names (contains ``"tracking"``).
    n_perimeters : (T,) int array
        Number of perimeters in existence.
    events : tuple of EventRecord
    swaps : tuple of SwapRecord
        Exit-point swaps (robots changing perimeter outside merge/split events).
    snapshots : tuple of PerimeterSnapshot
    wall_time : float
        Wall-clock seconds the run took.
    robot_models : tuple of dict
        Per robot: vehicle ``model`` name, actuator ``limits`` and footprint ``radius``
        (empty for a result built without them).
    idleness : IdlenessLog or None
        Boundary idleness of every perimeter (:mod:`perimctl.sim.idleness`), if measured.
    hazard : (T, R) bool array or None
        Whether the robot's footprint (disc of ``robot_radius``) overlaps a region other
        than its assigned perimeter's (:mod:`perimctl.sim.exposure`); None if not recorded.
    """

    scenario: str
    seed: int
    dt: float
    robot_names: tuple[str, ...]
    robot_colours: tuple[str, ...]
    robot_radius: float
    v_max: float
    w_max: float
    time: np.ndarray = field(repr=False)
    poses: np.ndarray = field(repr=False)
    commands: np.ndarray = field(repr=False)
    references: np.ndarray = field(repr=False)
    errors: np.ndarray = field(repr=False)
    assigned: np.ndarray = field(repr=False)
    perimeter_ids: tuple[str, ...]
    phase: np.ndarray = field(repr=False)
    phase_names: tuple[str, ...]
    n_perimeters: np.ndarray = field(repr=False)
    events: tuple[EventRecord, ...] = ()
    swaps: tuple[SwapRecord, ...] = ()
    snapshots: tuple[PerimeterSnapshot, ...] = field(default=(), repr=False)
    wall_time: float = 0.0
    robot_models: tuple[dict[str, Any], ...] = field(default=(), repr=False)
    idleness: IdlenessLog | None = field(default=None, repr=False)
    hazard: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            object.__setattr__(self, name, _ro(getattr(self, name)))
        T, R = self.assigned.shape
        shapes = {
            "time": (T,),
            "poses": (T, R, 3),
            "commands": (T, R, 2),
            "references": (T, R, 5),
            "errors": (T, R, 3),
            "phase": (T, R),
            "n_perimeters": (T,),
        }
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}, expected {shape}")
        if self.hazard is not None:
            object.__setattr__(self, "hazard", _ro(np.asarray(self.hazard, dtype=bool)))
            if self.hazard.shape != (T, R):
                raise ValueError(f"hazard has shape {self.hazard.shape}, expected {(T, R)}")
        if len(self.robot_names) != R or len(self.robot_colours) != R:
            raise ValueError("robot_names/robot_colours must have one entry per robot")

    # ------------------------------------------------------------------ basics

    @property
    def n_robots(self) -> int:
        """Number of robots R."""
        return self.poses.shape[1]

    @property
    def duration(self) -> float:
        """Simulated time covered, s."""
        return float(self.time[-1] - self.time[0]) if len(self.time) else 0.0

    def phase_code(self, name: str) -> int:
        """Integer code of a phase name (e.g. ``"tracking"``)."""
        return self.phase_names.index(name)

    def assigned_id(self, k: int, robot: int) -> str | None:
        """Perimeter id assigned to ``robot`` at row ``k`` (None if unassigned)."""
        i = int(self.assigned[k, robot])
        return None if i < 0 else self.perimeter_ids[i]

    def interrobot_distance(self) -> np.ndarray:
        """(T,) minimum distance between any two robots at each row (inf if R < 2)."""
        T, R = self.assigned.shape
        out = np.full(T, np.inf)
        if R < 2:
            return out
        iu = np.triu_indices(R, 1)
        chunk = max(1, int(2_000_000 // (R * R)))
        xy = self.poses[..., :2]
        for s in range(0, T, chunk):
            p = xy[s : s + chunk]
            d = np.hypot(p[:, :, None, 0] - p[:, None, :, 0], p[:, :, None, 1] - p[:, None, :, 1])
            out[s : s + chunk] = d[:, iu[0], iu[1]].min(axis=1)
        return out

    # ------------------------------------------------------------------ summary

    def summary(self) -> dict[str, Any]:
        """The run summary written to ``summary.json``, at full precision.

        Every key, with its unit, is in :data:`SUMMARY_KEYS`; :meth:`json_summary` is the
        rounded form written to the file.

        Returns
        -------
        dict
            ``scenario, seed, duration, dt, wall_time_s, steps_per_second,
            min_interrobot_distance, robot_radius, robots, events, coverage`` and the
            run totals of the per-robot ``hazard_exposure_s``, ``hazard_exposure_m``,
            ``hazard_exposure_transit_s``, ``transit_time_s``; with boundary idleness
            measured also ``perimeters, mean_idleness, worst_idleness,
            never_seen_points, idleness`` (:meth:`perimctl.sim.idleness.IdlenessLog.summary`).
            Per robot: ``inputs`` the names of its two command components (its vehicle
            model's :attr:`~perimctl.VehicleModel.input_names`; ``v, w`` for a result
            without models) and ``max_abs_<input>`` the largest absolute command of each
            (a unicycle: ``max_abs_v``, ``max_abs_w``; a car: ``max_abs_v``,
            ``max_abs_sigma``; a drone: ``max_abs_vx``, ``max_abs_vy``).
            ``time_to_converge`` is the first time the robot is
            tracking with position error ``hypot(e_x, e_y) < 0.2 m`` (None if
            never); ``rms_tracking_error`` is the RMS position error over the
            tracking rows from then on (None if never converged);
            ``final_perimeter`` the id assigned at the end (None if none);
            ``model``, ``limits`` and ``radius``: the robot's vehicle model, its actuator
            limits and footprint (when the result has them).
            ``hazard_exposure_s`` / ``hazard_exposure_m``: time (s) and path (m) with
            the footprint inside a region other than the assigned one
            (:attr:`hazard`; None if not recorded); ``hazard_exposure_transit_s`` the
            part in transit spent in regions the robot *entered* (a transit that starts
            exposed -- at the start, or when a reallocation sends a robot away from the
            perimeter it tracked -- first spends ``time_leaving_s`` getting out:
            :func:`perimctl.sim.exposure.leaving_rows`); ``transit_time_s`` the time in
            transit; ``started_inside`` whether the robot starts the run exposed.
            ``coverage`` is sampled once per simulated second: perimeters in
            existence, perimeters with at least one robot tracking them, robots
            tracking.
        """
        T, R = self.assigned.shape
        steps = T - 1
        tracking = (
            self.phase == self.phase_code("tracking")
            if "tracking" in self.phase_names
            else np.zeros_like(self.phase, dtype=bool)
        )
        pos_err = np.hypot(self.errors[..., 0], self.errors[..., 1])
        hazard = self._hazard_summary()
        robots = []
        for r in range(R):
            inputs = self.input_names(r)
            peaks = {
                f"max_abs_{name}": float(np.max(np.abs(self.commands[:, r, i]))) if T else 0.0
                for i, name in enumerate(inputs)
            }
            ok = tracking[:, r] & (pos_err[:, r] < CONVERGENCE_RADIUS)
            if ok.any():
                k0 = int(np.argmax(ok))
                sel = tracking[k0:, r]
                e = pos_err[k0:, r][sel]
                t_conv: float | None = float(self.time[k0])
                rms: float | None = float(np.sqrt(np.mean(e**2)))
            else:
                t_conv = rms = None
            robots.append(
                {
                    "name": self.robot_names[r],
                    "inputs": list(inputs),
                    **peaks,
                    "time_to_converge": t_conv,
                    "rms_tracking_error": rms,
                    "final_perimeter": self.assigned_id(T - 1, r) if T else None,
                    **(self.robot_models[r] if r < len(self.robot_models) else {}),
                    **hazard[r],
                }
            )
        dmin = float(self.interrobot_distance().min()) if R > 1 and T else None
        totals = {
            k: (None if any(h[k] is None for h in hazard) else float(sum(h[k] for h in hazard)))
            for k in ("hazard_exposure_s", "hazard_exposure_m", "hazard_exposure_transit_s",
                      "transit_time_s")
        }  # fmt: skip
        coverage = []
        if T:
            seconds = np.arange(0.0, self.duration + 0.5 * self.dt, 1.0)
            idx = np.clip(
                np.searchsorted(self.time, self.time[0] + seconds - 0.5 * self.dt), 0, T - 1
            )
            for k in idx:
                on = self.assigned[k][tracking[k] & (self.assigned[k] >= 0)]
                coverage.append(
                    {
                        "t": float(self.time[k]),
                        "n_perimeters": int(self.n_perimeters[k]),
                        "n_covered": int(np.unique(on).size),
                        "n_tracking": int(tracking[k].sum()),
                    }
                )
        return {
            "scenario": self.scenario,
            "seed": int(self.seed),
            "duration": self.duration,
            "dt": float(self.dt),
            "wall_time_s": float(self.wall_time),
            "steps_per_second": float(steps / self.wall_time) if self.wall_time > 0 else None,
            "min_interrobot_distance": dmin,
            "robot_radius": float(self.robot_radius),
            "robots": robots,
            "events": [e.as_dict() for e in self.events],
            "coverage": coverage,
            **({} if self.idleness is None else self.idleness.summary()),
            **totals,
        }

    def input_names(self, robot: int) -> tuple[str, str]:
        """Names of the two command components of ``robot`` (:attr:`commands` columns).

        The vehicle model's :attr:`~perimctl.VehicleModel.input_names`, found from
        :attr:`robot_models`: its ``"inputs"`` (the team records them), else, for a log
        recorded before they were, those of the built-in model of that name
        (:class:`~perimctl.Unicycle`, :class:`~perimctl.Drone`,
        :class:`~perimctl.Car`); ``("u1", "u2")`` for another model and ``("v", "w")`` for a
        result without models (the unicycle's, as :attr:`v_max` and :attr:`w_max`).

        Examples
        --------
        >>> import perimctl as pc
        >>> from perimctl.sim.result import _example_result
        >>> _example_result().input_names(0)
        ('v', 'w')
        >>> res = pc.World(pc.load_scenario("exp7_cars")).run(duration=0.1)
        >>> res.input_names(0), sorted(k for k in res.summary()["robots"][0] if "max_abs" in k)
        (('v', 'sigma'), ['max_abs_sigma', 'max_abs_v'])
        """
        if robot >= len(self.robot_models):
            return ("v", "w")
        model = self.robot_models[robot]
        if "inputs" in model:
            a, b = model["inputs"]
            return (str(a), str(b))
        from ..navigation.vehicle import Car, Drone, Unicycle

        known = {c.kind: c.input_names for c in (Unicycle, Drone, Car)}
        return known.get(str(model.get("model")), ("u1", "u2"))

    def json_summary(
        self, summary: Mapping[str, Any] | None = None, *, digits: int | None = SUMMARY_DIGITS
    ) -> dict[str, Any]:
        """The summary as written to ``summary.json``: rounded, JSON-ready.

        Every float is rounded to ``digits`` significant digits (:data:`SUMMARY_DIGITS`, 6:
        ``11.700000000000001`` is written ``11.7``), a float that is not finite becomes None
        (``null``: the file holds no ``NaN`` or ``Infinity``), numpy scalars become Python
        numbers and tuples lists. Integers, flags and text are kept. The result's arrays
        and :meth:`summary` keep full precision.

        Parameters
        ----------
        summary : mapping, optional
            A summary already computed by :meth:`summary` (not recomputed); default: this
            result's.
        digits : int or None
            Significant digits (1 to 17); None: full precision (still JSON-ready).

        Returns
        -------
        dict
            For ``json.dumps(..., allow_nan=False)``.

        Examples
        --------
        >>> import json
        >>> from perimctl.sim.result import _example_result
        >>> res = _example_result()
        >>> s = res.summary()
        >>> s["robots"][0]["rms_tracking_error"] = 11.700000000000001
        >>> out = res.json_summary(s)
        >>> out["robots"][0]["rms_tracking_error"], json.dumps(out, allow_nan=False)[:26]
        (11.7, '{"scenario": "example", "s')
        """
        if digits is not None and (isinstance(digits, bool) or not 1 <= int(digits) <= 17):
            raise ValueError(f"digits must be an integer from 1 to 17 or None, got {digits!r}")
        return _json_ready(self.summary() if summary is None else summary,
                           None if digits is None else int(digits))  # fmt: skip

    def _hazard_summary(self) -> list[dict[str, Any]]:
        """Per robot: exposure (s, m; all rows and entered in transit), transit time, leaving."""
        from .exposure import exposure_totals, leaving_rows

        T, R = self.assigned.shape
        transit = (
            self.phase == self.phase_code("transit")
            if "transit" in self.phase_names
            else np.zeros((T, R), dtype=bool)
        )
        n_transit = transit[:-1].sum(axis=0) if T else np.zeros(R, dtype=int)
        out = []
        if self.hazard is None or T == 0:
            for r in range(R):
                out.append({
                    "hazard_exposure_s": None, "hazard_exposure_m": None,
                    "hazard_exposure_transit_s": None,
                    "transit_time_s": float(n_transit[r] * self.dt),
                    "started_inside": None, "time_leaving_s": None,
                })  # fmt: skip
            return out
        h = self.hazard
        leaving = leaving_rows(h, transit)
        sec, met = exposure_totals(h, self.poses, self.dt)
        sec_t, _ = exposure_totals(h, self.poses, self.dt, mask=transit & ~leaving)
        sec_l, _ = exposure_totals(h, self.poses, self.dt, mask=leaving)
        for r in range(R):
            out.append(
                {
                    "hazard_exposure_s": float(sec[r]),
                    "hazard_exposure_m": float(met[r]),
                    "hazard_exposure_transit_s": float(sec_t[r]),
                    "transit_time_s": float(n_transit[r] * self.dt),
                    "started_inside": bool(h[0, r]),
                    "time_leaving_s": float(sec_l[r]),
                }
            )
        return out

    # ------------------------------------------------------------------ tables

    def to_dataframe(self) -> Any:
        """The log as a tidy table: one row per step and robot (pandas).

        Columns ``t, robot, x, y, theta, v, w, e_x, e_y, e_theta, x_d, y_d, theta_d, v_d,
        w_d, phase, perimeter`` (``phase`` by name; ``perimeter`` the assigned id, None if
        none).

        Examples
        --------
        >>> import perimctl as pc
        >>> res = pc.World(pc.load_scenario("dynamic_demo")).run(duration=1.0)
        >>> df = res.to_dataframe()
        >>> df.shape, df.loc[0, ["robot", "phase"]].tolist(), float(df["t"].max())
        ((84, 17), ['red', 'transit'], 1.0)
        """
        import pandas as pd

        T, R = self.assigned.shape
        ids = np.array([*self.perimeter_ids, None], dtype=object)
        cols: dict[str, Any] = {
            "t": np.repeat(self.time, R),
            "robot": np.tile(np.array(self.robot_names, dtype=object), T),
        }
        for j, name in enumerate(("x", "y", "theta")):
            cols[name] = self.poses[..., j].reshape(-1)
        for j, name in enumerate(("v", "w")):
            cols[name] = self.commands[..., j].reshape(-1)
        for j, name in enumerate(("e_x", "e_y", "e_theta")):
            cols[name] = self.errors[..., j].reshape(-1)
        for j, name in enumerate(("x_d", "y_d", "theta_d", "v_d", "w_d")):
            cols[name] = self.references[..., j].reshape(-1)
        cols["phase"] = np.array(self.phase_names, dtype=object)[self.phase.reshape(-1)]
        cols["perimeter"] = ids[self.assigned.reshape(-1)]  # (-1 indexes the None)
        return pd.DataFrame(cols)

    def summary_dataframe(self) -> Any:
        """The per-robot part of :meth:`summary` as a table, one row per robot (pandas).

        Examples
        --------
        >>> import perimctl as pc
        >>> res = pc.World(pc.load_scenario("single_circle")).run(duration=20.0)
        >>> res.summary_dataframe().columns.tolist()[:6]
        ['scenario', 'seed', 'name', 'inputs', 'max_abs_v', 'max_abs_w']
        """
        import pandas as pd

        s = self.summary()
        rows = [{"scenario": s["scenario"], "seed": s["seed"], **r} for r in s["robots"]]
        return pd.DataFrame(rows)

    # ------------------------------------------------------------------ I/O

    def _meta(self) -> dict[str, Any]:
        return {
            "format": _FORMAT,
            "scenario": self.scenario,
            "seed": int(self.seed),
            "dt": float(self.dt),
            "robot_names": list(self.robot_names),
            "robot_colours": list(self.robot_colours),
            "robot_radius": float(self.robot_radius),
            "v_max": float(self.v_max),
            "w_max": float(self.w_max),
            "perimeter_ids": list(self.perimeter_ids),
            "phase_names": list(self.phase_names),
            "events": [e.as_dict() for e in self.events],
            "swaps": [w.as_dict() for w in self.swaps],
            "wall_time": float(self.wall_time),
            "robot_models": [dict(m) for m in self.robot_models],
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write the log to ``path`` (``.npz``, atomically, no pickled objects).

        Strings, events and the snapshot index are stored as JSON text in a
        0-d unicode array ``meta``; snapshot coordinates are concatenated into
        ``snap_samples`` / ``snap_calculated`` with an offset table.

        Returns
        -------
        Path
            The path written.
        """
        import io

        meta = self._meta()
        index: list[dict[str, Any]] = []
        s_parts: list[np.ndarray] = []
        c_parts: list[np.ndarray] = []
        s_off = c_off = 0
        for snap in self.snapshots:
            # one [id, samples start, samples end, calculated start, calculated end] each
            table: list[list[str | int]] = []
            for pid in snap.samples:
                s, c = np.asarray(snap.samples[pid], float), np.asarray(snap.calculated[pid], float)
                table.append([pid, s_off, s_off + len(s), c_off, c_off + len(c)])
                s_parts.append(s.reshape(-1, 2))
                c_parts.append(c.reshape(-1, 2))
                s_off += len(s)
                c_off += len(c)
            index.append({"t": float(snap.t), "perimeters": table})
        meta["snapshots"] = index
        arrays = {name: np.asarray(getattr(self, name)) for name in _ARRAYS}
        if self.hazard is not None:
            arrays["hazard"] = np.asarray(self.hazard)
        arrays["snap_samples"] = np.concatenate(s_parts) if s_parts else np.zeros((0, 2))
        arrays["snap_calculated"] = np.concatenate(c_parts) if c_parts else np.zeros((0, 2))
        if self.idleness is not None:
            meta["idleness"], idle_arrays = self.idleness.to_npz()
            arrays.update(idle_arrays)
        arrays["meta"] = np.array(json.dumps(meta))
        buf = io.BytesIO()
        np.savez_compressed(buf, allow_pickle=False, **arrays)
        path = Path(path)
        atomic_write_bytes(path, buf.getvalue())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a log written by :meth:`save` (identical round trip).

        Raises
        ------
        perimctl.CorruptFileError
            The file is truncated, corrupt or not a simulation log (one line naming it).
        perimctl.InputError
            The file cannot be read (missing, a directory, no permission).

        Examples
        --------
        >>> import tempfile
        >>> from pathlib import Path
        >>> import perimctl as pc
        >>> with tempfile.TemporaryDirectory() as d:
        ...     _ = (Path(d) / "log.npz").write_bytes(b"PK\\x03\\x04 cut short")
        ...     try:
        ...         pc.SimulationResult.load(Path(d) / "log.npz")
        ...     except pc.CorruptFileError as err:
        ...         print(err.problem)
        truncated or corrupt (BadZipFile: File is not a zip file)
        """
        import zipfile
        import zlib

        from ..errors import CorruptFileError, InputError

        try:
            return cls._read(path)
        except InputError:
            raise
        except (zipfile.BadZipFile, zlib.error, EOFError, KeyError, TypeError, ValueError) as err:
            raise CorruptFileError(
                f"log {str(path)!r}", f"truncated or corrupt ({type(err).__name__}: {err})"
            ) from None

    @classmethod
    def _read(cls, path: str | os.PathLike) -> SimulationResult:
        from ..errors import CorruptFileError, InputError

        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except OSError as err:
            raise InputError(f"log {str(path)!r}", f"cannot read: {err}") from None
        except ValueError:
            raise CorruptFileError(
                f"log {str(path)!r}", "is not a .npz archive (corrupt, or another kind of file)"
            ) from None
        try:
            meta = json.loads(str(data["meta"]))
        except (KeyError, ValueError):
            raise InputError(f"log {str(path)!r}", "is not a perimctl simulation log") from None
        if meta.get("format") != _FORMAT:
            raise InputError(f"log {str(path)!r}", f"unsupported format {meta.get('format')!r}")
        _check_log(f"log {str(path)!r}", meta, data)
        snaps = []
        for entry in meta["snapshots"]:
            s = {pid: _ro(data["snap_samples"][a:b]) for pid, a, b, _, _ in entry["perimeters"]}
            c = {pid: _ro(data["snap_calculated"][a:b]) for pid, _, _, a, b in entry["perimeters"]}
            snaps.append(PerimeterSnapshot(entry["t"], s, c))
        events = tuple(
            EventRecord(e["t"], e["kind"], tuple(e["before"]), tuple(e["after"]))
            for e in meta["events"]
        )
        swaps = tuple(
            SwapRecord(w["t"], w["robot"], w["before"], w["after"]) for w in meta.get("swaps", [])
        )
        return cls(
            swaps=swaps,
            scenario=meta["scenario"],
            seed=meta["seed"],
            dt=meta["dt"],
            robot_names=tuple(meta["robot_names"]),
            robot_colours=tuple(meta["robot_colours"]),
            robot_radius=meta["robot_radius"],
            v_max=meta["v_max"],
            w_max=meta["w_max"],
            perimeter_ids=tuple(meta["perimeter_ids"]),
            phase_names=tuple(meta["phase_names"]),
            events=events,
            snapshots=tuple(snaps),
            wall_time=meta["wall_time"],
            robot_models=tuple(meta.get("robot_models", ())),
            idleness=IdlenessLog.from_npz(meta["idleness"], data) if "idleness" in meta else None,
            hazard=data.get("hazard"),
            **{name: data[name] for name in _ARRAYS},
        )

    # ------------------------------------------------------------------ plot

    def mark_swaps(self, ax: Axes, *, until: float | None = None) -> None:
        """Mark the exit-point swaps up to time ``until`` (all by default) on ``ax``.

        Each swap is an open diamond, in the robot's colour, where the robot left
        its perimeter, labelled with the time. Used by :meth:`plot` and by the
        Chapter 4 trajectory figures.

        Examples
        --------
        >>> import matplotlib.pyplot as plt
        >>> from perimctl.sim.result import _example_result
        >>> fig, ax = plt.subplots()
        >>> _example_result().mark_swaps(ax)
        >>> plt.close(fig)
        """
        for sw in self.swaps:
            if (until is not None and sw.t > until + 1e-9) or sw.robot not in self.robot_names:
                continue
            k = int(np.clip(np.searchsorted(self.time, sw.t - 1e-9), 0, len(self.time) - 1))
            r = self.robot_names.index(sw.robot)
            x, y = self.poses[k, r, :2]
            col = self.robot_colours[r]
            ax.plot(x, y, "D", ms=6, mfc="none", mec=col, mew=1.5)
            ax.annotate(
                f"swap {sw.t:.1f} s",
                (x, y),
                textcoords="offset points",
                xytext=(4, -10),
                fontsize=7,
                color=col,
            )

    def plot(self, ax: Axes | None = None, *, n_instants: int = 3) -> Axes:
        """Trajectory overview: perimeters at a few instants, dashed robot paths,
        robots as triangles at their final pose, merges/splits (stars) and
        exit-point swaps (diamonds) marked.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw into (a new figure otherwise).
        n_instants : int
            Number of snapshot instants drawn (first, ..., last), older ones fainter.

        Returns
        -------
        matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 7))
        snaps = [s for s in self.snapshots]
        if snaps:
            pick = np.unique(np.linspace(0, len(snaps) - 1, max(1, n_instants)).round().astype(int))
            for n, i in enumerate(pick):
                snap = snaps[i]
                alpha = 0.25 + 0.75 * (n + 1) / len(pick)
                snap.plot(
                    ax, color="0.3", lw=1.0, alpha=alpha, label=f"perimeters at t = {snap.t:.0f} s"
                )
        for r in range(self.n_robots):
            col = self.robot_colours[r]
            p = self.poses[:, r]
            ax.plot(p[:, 0], p[:, 1], ls="--", lw=1.0, color=col, label=self.robot_names[r])
            x, y, th = p[-1]
            ax.plot(x, y, marker=(3, 0, math.degrees(th) - 90), ms=11, color=col, ls="none")
            ax.plot(p[0, 0], p[0, 1], marker="o", ms=4, color=col, ls="none")
        for ev in self.events:
            snap = next((s for s in snaps if s.t >= ev.t - 1e-9), None)
            if snap is None:
                continue
            for pid in ev.after:
                if pid in snap.samples:
                    cx, cy = np.asarray(snap.samples[pid]).mean(axis=0)
                    ax.plot(cx, cy, marker="*", ms=12, color="k", ls="none")
                    ax.annotate(
                        f"{ev.kind} {ev.t:.1f} s",
                        (cx, cy),
                        textcoords="offset points",
                        xytext=(6, 6),
                        fontsize=8,
                    )
        self.mark_swaps(ax)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{self.scenario} (seed {self.seed}, {self.duration:.0f} s)")
        ax.legend(loc="best", fontsize=8)
        return ax


def _check_log(what: str, meta: Mapping[str, Any], data: Mapping[str, np.ndarray]) -> None:
    """Refuse a log whose step, clock or array shapes no run writes (an edited or damaged
    file): every reader of a log (``SimulationResult.load``, ``perimctl mcap``, the
    figures) then meets only what a run records.

    Raises
    ------
    perimctl.CorruptFileError
        ``"<what>: time: nan at step 3 (a run's clock is finite and never goes back)"``,
        ``"<what>: meta.dt: ..."``, ``"<what>: poses: shape ..."``.
    """
    from ..errors import CorruptFileError

    dt = meta.get("dt")
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not dt > 0 or dt == math.inf:
        raise CorruptFileError(what, f"meta.dt: {dt!r} is not a step (a finite number > 0)")
    t = np.asarray(data["time"])
    if t.ndim != 1 or not np.issubdtype(t.dtype, np.number):
        raise CorruptFileError(what, f"time: shape {t.shape} of {t.dtype}, not a 1-D clock")
    bad = ~np.isfinite(t)
    back = np.flatnonzero(np.diff(t) < 0) + 1 if not bad.any() else np.zeros(0, dtype=int)
    if bad.any() or back.size:
        k = int(np.flatnonzero(bad)[0]) if bad.any() else int(back[0])
        raise CorruptFileError(
            what, f"time: {float(t[k])!r} at step {k} (a run's clock is finite and never goes back)"
        )
    T, R = t.size, len(meta.get("robot_names", ()))
    for key, width in (("poses", 3), ("commands", 2), ("references", None), ("errors", None)):
        a = np.asarray(data[key])
        if a.ndim < 2 or a.shape[:2] != (T, R) or (width is not None and a.shape[2:] != (width,)):
            want = f"({T}, {R}{', ' + str(width) if width else ', ...'})"
            raise CorruptFileError(what, f"{key}: shape {a.shape}, not {want} (steps, robots)")


def _json_ready(obj: Any, digits: int | None) -> Any:
    """``obj`` with floats rounded to ``digits`` significant digits (non-finite: None)."""
    if obj is None or isinstance(obj, str | bool):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        x = float(obj)
        if not math.isfinite(x):
            return None
        return x if digits is None else float(f"{x:.{digits}g}")
    if isinstance(obj, Mapping):
        return {str(k): _json_ready(v, digits) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [_json_ready(v, digits) for v in obj]
    raise TypeError(f"{type(obj).__name__} in a summary is not JSON data")


def _key_paths(obj: Any, prefix: str = "") -> set[str]:
    """Every key path of a summary in the notation of :data:`SUMMARY_KEYS`."""
    out: set[str] = set()
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            path = f"{prefix}.{k}" if prefix else str(k)
            out |= {path} | _key_paths(v, path)
    elif isinstance(obj, list | tuple):
        for v in obj:
            if isinstance(v, Mapping):
                out |= _key_paths(v, f"{prefix}[]")
    return out


def _keys_table() -> str:
    """:data:`SUMMARY_KEYS` as the Markdown table of the user guide's page."""
    lines = ["| key | unit | meaning |", "|---|---|---|"]
    for path, (unit, meaning) in SUMMARY_KEYS.items():
        lines.append(f"| `{path}` | {unit or '-'} | {meaning} |")
    return "\n".join(lines) + "\n"


def _example_result() -> SimulationResult:
    """A tiny hand-made result (one robot, three rows, one circle) for doctests and tests.

    A test double, not part of the API: the robot sits still at the origin with every
    tracking-error component equal to 1, so plots, summaries and claims have data to show.

    Examples
    --------
    >>> from perimctl.sim.result import _example_result
    >>> res = _example_result()
    >>> res.n_robots, len(res.time), res.snapshots[0].ids
    (1, 3, ('P0',))
    """
    T, R = 3, 1
    theta = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    circle = np.c_[np.cos(theta), np.sin(theta)]
    return SimulationResult(
        scenario="example",
        seed=0,
        dt=0.5,
        robot_names=("r",),
        robot_colours=("red",),
        robot_radius=0.2,
        v_max=0.5,
        w_max=np.pi / 8,
        time=np.arange(T) * 0.5,
        poses=np.zeros((T, R, 3)),
        commands=np.zeros((T, R, 2)),
        references=np.zeros((T, R, 5)),
        errors=np.full((T, R, 3), 1.0),
        assigned=np.zeros((T, R), dtype=np.int16),
        perimeter_ids=("P0",),
        phase=np.zeros((T, R), dtype=np.int8),
        phase_names=("transit", "tracking"),
        n_perimeters=np.ones(T, dtype=np.int16),
        snapshots=(PerimeterSnapshot(0.0, {"P0": circle}, {"P0": circle}),),
    )
