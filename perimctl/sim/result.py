"""The log of one simulation: :class:`SimulationResult`, its arrays and records.

Row ``k`` of every per-step array describes time ``time[k] = k * dt``: the
robot poses at that instant and what the navigation computed from them
(commands applied over ``[t_k, t_k + dt)``, the reference, the tracking error
of Eq. 3.10, the assigned perimeter and the phase). There are ``n_steps + 1``
rows: the initial instant and the state after every step.

The result's methods are thin; what they do is in modules of their own, whose public
names this module re-exports:

* :mod:`~perimctl.sim.result_records` -- :class:`EventRecord`, :class:`SwapRecord`,
  :class:`PerimeterSnapshot`;
* :mod:`~perimctl.sim.result_summary` -- :meth:`SimulationResult.summary` and
  :meth:`~SimulationResult.json_summary`, :data:`SUMMARY_KEYS`;
* :mod:`~perimctl.sim.result_io` -- the ``.npz`` file (:meth:`~SimulationResult.save`,
  :meth:`~SimulationResult.load`);
* :mod:`~perimctl.sim.result_plot` -- :meth:`~SimulationResult.plot` and
  :meth:`~SimulationResult.mark_swaps`.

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

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .idleness import IdlenessLog
from .result_io import _ARRAYS, _load, _ro, _save
from .result_plot import _mark_swaps, _plot
from .result_records import EventRecord, PerimeterSnapshot, SwapRecord
from .result_summary import (
    CONVERGENCE_RADIUS,
    SUMMARY_DIGITS,
    SUMMARY_KEYS,
    _json_ready,
    _key_paths,  # noqa: F401  (tests read the summary's key paths from here)
    _keys_table,  # noqa: F401  (the user guide's page prints its table from here)
    _summary,
)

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
        return _summary(self)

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
        >>> res = pc.World.from_scenario(pc.load_scenario("exp7_cars")).run(duration=0.1)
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

    # ------------------------------------------------------------------ tables

    def to_dataframe(self) -> Any:
        """The log as a tidy table: one row per step and robot (pandas).

        Columns ``t, robot, x, y, theta, v, w, e_x, e_y, e_theta, x_d, y_d, theta_d, v_d,
        w_d, phase, perimeter`` (``phase`` by name; ``perimeter`` the assigned id, None if
        none).

        Examples
        --------
        >>> import perimctl as pc
        >>> res = pc.World.from_scenario(pc.load_scenario("dynamic_demo")).run(duration=1.0)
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
        >>> res = pc.World.from_scenario(pc.load_scenario("single_circle")).run(duration=20.0)
        >>> res.summary_dataframe().columns.tolist()[:6]
        ['scenario', 'seed', 'name', 'inputs', 'max_abs_v', 'max_abs_w']
        """
        import pandas as pd

        s = self.summary()
        rows = [{"scenario": s["scenario"], "seed": s["seed"], **r} for r in s["robots"]]
        return pd.DataFrame(rows)

    # ------------------------------------------------------------------ I/O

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
        return _save(self, path)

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
        return _load(cls, path)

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
        _mark_swaps(self, ax, until=until)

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
        return _plot(self, ax, n_instants=n_instants)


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
