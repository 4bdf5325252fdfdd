"""The integrated simulator: perimeters, allocation and navigation at a fixed step.

:class:`World` joins the pipeline of the thesis (Fig. 1.2, Ch. 3). At every
step ``k`` (time ``t_k = k dt``) it

1. runs the navigation of :func:`perimctl.navigation_step` for the whole team
   (phase switching, feed-forward tracking of the assigned splines, collision
   avoidance, Sec. 3.3.2-3.3.4) and records the row ``k`` of the log;
2. moves the robots with the exact unicycle step (Eq. 3.8-3.9);
3. advances the :class:`perimctl.PerimeterSet` (motion models, refit, merge,
   split; Sec. 3.1.3-3.1.4) every ``perimeter.update_interval`` seconds
   (a whole number of steps; set it to ``dt`` to update at every step);
4. carries every tracking robot's reference onto its refitted curve by
   projection (:func:`perimctl.carry_reference_params`, local search), so the
   reference stays continuous;
5. on merge/split events maps each robot to its successor perimeter, reruns the
   allocation (:func:`perimctl.reallocate`, Sec. 3.2.4) and recomputes the exit
   points; a robot that keeps its (successor) task keeps its reference,
   projected onto the new curve (global search); a robot given a different
   task starts a new transit;
6. updates the visited knot samples of tracking robots and, when a robot
   reaches an exit point of its perimeter, applies the swap decision
   (:func:`perimctl.decide_swap`, Sec. 3.3.5, Eq. 3.27).

Steps 1-2 are one call of a compiled kernel (:func:`_team_step`, numba) per step
for the whole team: it runs the same compiled cores as the public functions
(:func:`perimctl.navigation_step`, :func:`perimctl.avoid_collisions`,
:func:`perimctl.unicycle_step`; one implementation of each equation), writes the
log row in place and reports whether a reference left its knot interval. The
curves of all assigned perimeters are stacked once per perimeter update in a
:class:`~perimctl.perimeter.fasteval.PerimeterBatch` (their local polynomial
form, :class:`~perimctl.perimeter.fasteval.SplineTables`), whose arrays the
kernels read (:mod:`perimctl.perimeter._frames`). Python work per robot happens
only at events and when a robot passes a knot sample (visited-set bookkeeping
and the swap decision). ``analysis/bench_simulation.py`` measures the speed.

Examples
--------
>>> import perimctl as pc
>>> res = pc.World(pc.load_scenario("single_circle")).run(duration=1.0)
>>> res.poses.shape, res.phase_names
((21, 1, 3), ('idle', 'transit', 'tracking'))
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from functools import cached_property

import numpy as np

from .._jit import njit
from ..allocation import AllocationCache
from ..errors import InputError, PerimctlError
from ..navigation.avoidance import (
    AvoidanceConfig,
    _avoid_core,
    _core_params,
    _neighbour_pairs,
    _pair_radius,
    _pairs_brute,
)
from ..navigation.reference import carry_reference_params
from ..navigation.robot import _unicycle_core
from ..navigation.tracker import (
    _IDLE,
    _TRACKING,
    _TRANSIT,
    NavigationPhase,
    _kernel_params,
    _navigation_core,
)
from ..perimeter._frames import _carry_many
from .result import EventRecord, PerimeterSnapshot, SimulationResult, SwapRecord
from .scenario import Scenario, ScenarioError, build_motion

__all__ = ["SimulationError", "World"]

ProgressCallback = Callable[[int, int], None]


class SimulationError(PerimctlError):
    """The simulation produced a non-finite state (names the robot/perimeter and the step)."""


class World:
    """A scenario made runnable.

    Construction validates everything that depends on the other parts of the
    pipeline (fits the perimeters, builds motion models, the gain schedule and
    the tracker configuration) and raises :class:`ScenarioError` for bad input,
    so a command line can reject a scenario before writing anything.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (:func:`perimctl.load_scenario`).

    Attributes
    ----------
    scenario : Scenario
    robot : perimctl.RobotParams
    schedule : perimctl.GainSchedule
    config : perimctl.TrackerConfig
    """

    def __init__(self, scenario: Scenario) -> None:
        from ..control import GainSchedule
        from ..navigation import RobotParams

        self.scenario = sc = scenario
        src = sc.source
        try:
            self.robot = RobotParams(
                v_max=sc.robot.v_max,
                w_max=sc.robot.w_max,
                radius=sc.robot.radius,
                fov_radius=sc.robot.fov_radius,
            )
        except InputError as err:
            raise ScenarioError(src, "robot", str(err)) from None
        c = sc.controller
        try:
            self.schedule = GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form)
        except InputError as err:
            raise ScenarioError(src, "controller", str(err)) from None
        self.config = sc.tracker_config()
        self._motions = {}
        for j, p in enumerate(sc.perimeters):
            m = build_motion(p.motion, source=src, key=f"perimeters[{j}].motion")
            if m is not None:
                self._motions[p.name] = m
        self._initial = sc.initial_perimeters
        self._set0 = self._new_set()  # validated once; every run starts from a copy
        # deterministic start-up work, done once per world (not per run)
        self._initial_allocation  # noqa: B018
        self._initial_exits  # noqa: B018
        self._initial_tables  # noqa: B018

    # ------------------------------------------------------------------ helpers

    def _new_set(self):
        from ..perimeter import PerimeterSet

        sc = self.scenario
        try:
            return PerimeterSet(
                self._initial,
                motions=self._motions,
                merge_distance=sc.perimeter.merge_distance,
                split_delta=sc.perimeter.split_delta,
                fov_area=sc.perimeter.fov_area,
                seed=sc.simulation.seed,
            )
        except InputError as err:
            field_ = err.field if err.field.startswith("perimeter") else f"perimeter.{err.field}"
            raise ScenarioError(sc.source, field_, err.problem) from None

    @cached_property
    def _initial_allocation(self):
        """Allocation at the start poses (deterministic, so computed once per world)."""
        from ..allocation import allocate_robots

        sc = self.scenario
        a = sc.allocation
        return allocate_robots(
            sc.start_poses[:, :2],
            list(self._initial),
            v_max=sc.robot.v_max,
            robot_ids=sc.robot_names,
            strategy=a.strategy,
            method=a.method,
            length=a.length,
            team=a.team,
        )

    @cached_property
    def _initial_exits(self):
        """Exit points of the initial perimeters (computed once per world)."""
        return _exit_table(list(self._initial))

    @cached_property
    def _initial_tables(self):
        """Polynomial forms of the initial perimeters (each run starts from a copy)."""
        from ..perimeter.fasteval import SplineTables

        tables = SplineTables()
        tables.batch(list(self._initial))
        return tables

    # ------------------------------------------------------------------ run

    def run(
        self, *, duration: float | None = None, progress: ProgressCallback | None = None
    ) -> SimulationResult:
        """Simulate the scenario (fresh state every call; same seed, same result).

        Parameters
        ----------
        duration : float, optional
            Simulated time in s (default: the scenario's ``simulation.duration``).
        progress : callable(done, total), optional
            Called every few steps with the number of steps done.

        Returns
        -------
        SimulationResult

        Raises
        ------
        SimulationError
            If a pose, a command or a perimeter sample becomes NaN or infinite.
        """
        return _Run(self, duration, progress).execute()


def project_locally(
    perimeter, points: np.ndarray, params: np.ndarray, *, iterations: int = 3, window: float = 0.05
) -> np.ndarray:
    """Parameters of the closest points of ``perimeter`` to ``points`` near ``params``.

    Newton's method on ``f(u) = |p(u) - q|^2 / 2`` started at ``params``, each
    step limited to ``window`` in ``u``: after a refit that keeps the
    parametrisation the start is within the curve's displacement of the
    optimum and the default three steps reach it to better than a micrometre
    for displacements up to a centimetre (quadratic convergence). It is
    the cheap local form of :func:`perimctl.carry_reference_params` (one
    point-and-derivatives evaluation per step instead of a windowed search); the
    simulator runs the same iteration batched over all perimeters at once.

    Parameters
    ----------
    perimeter : Perimeter
        The refitted curve.
    points : (k, 2) array
        The reference points on the previous curve.
    params : (k,) array
        Their parameters (start of the search).

    Returns
    -------
    (k,) array
        New parameters in [0, 1).

    Examples
    --------
    >>> import numpy as np, perimctl as pc
    >>> from perimctl.sim.world import project_locally
    >>> per = pc.Perimeter(pc.circle(n=40), degree=5)
    >>> moved = per.refit(per.samples * 1.01)
    >>> u = np.array([0.1, 0.7])
    >>> u2 = project_locally(moved, per.evaluate(u), u)
    >>> np.abs(u2 - moved.closest_point(per.evaluate(u)).param).max() < 1e-9
    np.True_
    """
    from ..perimeter._frames import _project_many
    from ..perimeter.fasteval import SplineTables

    u = np.array(params, dtype=np.float64).reshape(-1)
    q = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    if q.shape[0] != u.size:
        raise InputError("points", f"must have shape ({u.size}, 2), got {q.shape}")
    tab = SplineTables().batch([perimeter]).kernel_tables()
    slot = np.zeros(u.size, dtype=np.int64)
    _project_many(tab, slot, q, u, iterations, window)
    return u


def _exit_table(perimeters):
    from ..allocation import exit_points

    return exit_points(perimeters) if len(perimeters) > 1 else None


@njit
def _left_interval(u, lo, hi):  # pragma: no cover - compiled
    """Whether parameter ``u`` is outside the (cyclic) knot interval ``[lo, hi)``."""
    um = u % 1.0
    inside = (um >= lo and um < hi) if lo < hi else (um >= lo or um < hi)
    return not inside  # (a NaN interval: never inside)


@njit
def _leavers(params, phase, lo, hi):  # pragma: no cover - compiled
    """Indices of the tracking robots whose reference left its knot interval."""
    out = np.empty(params.size, dtype=np.int64)
    m = 0
    for r in range(params.size):
        if phase[r] == _TRACKING and _left_interval(params[r], lo[r], hi[r]):
            out[m] = r
            m += 1
    return out[:m]


@njit
def _team_step(
    poses, params, phase, slot, tab, trk, sched, dt, avoid_on, avo, pairs, pair_radius,
    knot_lo, knot_hi, rec_pose, rec_cmd, rec_ref, rec_err, rec_phase, new_poses,
):  # pragma: no cover - compiled  # fmt: skip
    """One step of the whole team: navigation, avoidance, log row, unicycle motion.

    :func:`perimctl.navigation_step` (its compiled core and the compiled Algorithm 6,
    with the references as goals and idle robots parked) followed by the exact unicycle
    step, writing the log row ``k`` (``rec_*`` are the row views) and the new poses.
    ``params`` and ``phase`` are updated in place (to ``t + dt``). ``pairs`` are the
    neighbour pairs of a large team (k-d tree, by the caller); for an empty ``pairs`` of a
    team of at most 48 robots they are found here. Returns ``(finite, left)``: whether all
    commands and new poses are finite, and whether some tracking robot's reference left
    the knot interval ``[knot_lo, knot_hi)`` (then the caller updates its visited set).
    """
    n = poses.shape[0]
    rec_pose[:, :] = poses
    nom_v, nom_w = np.empty(n), np.empty(n)
    adjusted = np.empty(n, dtype=np.bool_)
    _navigation_core(
        poses, params, phase, slot, tab, trk, sched, dt,
        params, phase, rec_ref, rec_err, nom_v, nom_w, adjusted,
    )  # fmt: skip
    v, w = nom_v, nom_w
    if avoid_on:
        if pairs.shape[0] == 0 and n <= 48:
            pairs = _pairs_brute(poses[:, :2], pair_radius)
        v, w = np.empty(n), np.empty(n)
        a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14 = avo
        _avoid_core(
            poses, nom_v, nom_w, rec_ref[:, :2], phase == _IDLE, pairs, dt,
            a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14,
            v, w, np.empty((n, 2)), np.empty(n), np.empty(n, dtype=np.bool_),
            np.empty(n, dtype=np.bool_), np.empty(pairs.shape[0]),
        )  # fmt: skip
    finite = True
    left = False
    for r in range(n):
        rec_cmd[r, 0], rec_cmd[r, 1] = v[r], w[r]
        rec_phase[r] = phase[r]
        finite &= math.isfinite(v[r]) and math.isfinite(w[r])
        if phase[r] == _TRACKING:
            left |= _left_interval(params[r], knot_lo[r], knot_hi[r])
    finite &= _unicycle_core(poses, v, w, dt, new_poses)
    return finite, left


class _Run:
    """The mutable state of one :meth:`World.run` (not shared between runs)."""

    def __init__(self, world: World, duration: float | None, progress) -> None:
        sc = world.scenario
        if duration is not None:
            sc = sc.with_overrides(duration=duration)
        self.w = world
        self.sc = sc
        self.progress = progress
        self.dt = sc.simulation.dt
        self.n_steps = sc.simulation.n_steps
        self.R = len(sc.robots)
        self.names = sc.robot_names
        self.v_max = sc.robot.v_max
        a = sc.allocation
        self.alloc_kw = dict(
            v_max=self.v_max, strategy=a.strategy, method=a.method, length=a.length
        )

    # -------------------------------------------------------------- bookkeeping

    def _pid(self, name: str | None) -> int:
        if name is None:
            return -1
        if name not in self.pid_index:
            self.pid_index[name] = len(self.pid_table)
            self.pid_table.append(name)
        return self.pid_index[name]

    def _snapshot(self, t: float) -> None:
        if self.snapshots and abs(self.snapshots[-1].t - t) < 1e-9:
            self.snapshots.pop()
        pers = self.pset.perimeters
        self.snapshots.append(
            PerimeterSnapshot(
                float(t),
                {k: p.samples for k, p in pers.items()},
                {k: p.calculated_samples for k, p in pers.items()},
            )
        )

    def _perimeter_list(self) -> list:
        pers = self.pset.perimeters
        return [None if a is None else pers[a] for a in self.assigned]

    def _set_exits(self, exits=None) -> None:
        pers = list(self.pset.perimeters.values())
        self.exits = exits if exits is not None else _exit_table(pers)
        self.visited: list = [None] * self.R
        self.knot_lo = np.full(self.R, np.nan)  # knot interval of each reference
        self.knot_hi = np.full(self.R, np.nan)

    def _counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for a in self.assigned:
            if a is not None:
                out[a] = out.get(a, 0) + 1
        return out

    # -------------------------------------------------------------- allocation

    def _allocate(self) -> None:
        self.allocation = self.w._initial_allocation
        self.assigned = list(self.allocation.assignment)

    def _reallocate(self, events, old_pers, positions, tables) -> None:
        """Successors, rerun of the allocation and reference carry after events.

        ``tables`` is the run's :class:`~perimctl.perimeter.fasteval.SplineTables` (the
        allocation's closest points are one batched, compiled search over it).
        """
        from ..allocation import reallocate

        prev = dataclasses.replace(self.allocation, assignment=tuple(self.assigned))
        new_pers = self.pset.perimeters
        r = reallocate(
            prev, positions, list(new_pers.values()), events, tables=tables, **self.alloc_kw
        )
        self.allocation = r.allocation
        new_assigned = list(r.allocation.assignment)
        # reference points on the old curves (params are already those of t + dt)
        keep = np.array(
            [
                a is not None and s is not None and a == s and np.isfinite(u)
                for a, s, u in zip(new_assigned, r.robot_successor, self.params, strict=True)
            ]
        )
        for name in {new_assigned[i] for i in np.flatnonzero(keep)}:
            idx = np.flatnonzero(keep & np.array([a == name for a in new_assigned]))
            old_ids = [self.assigned[i] for i in idx]
            pts = np.array(
                [old_pers[o].evaluate(self.params[i]) for o, i in zip(old_ids, idx, strict=True)]
            ).reshape(-1, 2)
            same = all(o == name for o in old_ids) and old_pers.get(name) is not None
            near = self.params[idx] if same else None
            self.params[idx] = carry_reference_params(new_pers[name], pts, near=near)
        restart = ~keep
        self.params[restart] = np.nan
        self.phase[restart & (self.phase != _IDLE)] = _TRANSIT
        self.assigned = new_assigned
        self._set_exits()

    def _carry_refits(self, old_pers, old_tab, old_slot, new_tab, new_slot) -> None:
        """Project the references of robots whose perimeter was refitted (no event).

        A refit keeps the parametrisation and the curve moved by at most the
        boundary speed times ``update_interval``, so a few Newton steps from
        the previous parameter (:func:`project_locally`, here batched over all
        perimeters: ``old_tab`` and ``new_tab`` are the kernel tables of the stacked
        curves before and after the update, ``old_slot`` and ``new_slot`` index them by
        robot) find the projection.
        """
        new_pers = self.pset.perimeters
        tracking = self.phase == _TRACKING
        if not tracking.any():
            return
        # per perimeter id: 0 unchanged, 1 refitted on the same parametrisation, 2 re-fitted
        code = np.zeros(len(self.pid_table), dtype=np.int8)
        for name, per in new_pers.items():
            old = old_pers.get(name)
            if old is not None and per is not old:
                code[self.pid_index[name]] = 1 if per.knot_params is old.knot_params else 2
        how = np.where(tracking, code[np.maximum(self.assigned_arr, 0)], 0)
        local = np.flatnonzero(how == 1)  # same parametrisation: local Newton
        if local.size:
            u = np.ascontiguousarray(self.params[local])
            _carry_many(old_tab, old_slot[local], new_tab, new_slot[local], u, 3, 0.05)
            self.params[local] = u
        for i in np.flatnonzero(how == 2).tolist():  # re-parametrised: project globally
            name = self.assigned[i]
            q = old_pers[name].evaluate(self.params[i : i + 1])
            self.params[i : i + 1] = carry_reference_params(new_pers[name], q)
            self.knot_lo[i] = self.knot_hi[i] = np.nan

    def _exit_swaps(self, positions: np.ndarray) -> bool:
        """Visited-sample bookkeeping and the exit-point swap decision (Sec. 3.3.5).

        Each tracking robot remembers the knot interval ``[lo, hi)`` its reference is
        in; only robots that left it (vectorised test) update their visited set and,
        at an exit point, take the swap decision.
        """
        from ..allocation import VisitedSamples, decide_swap, swap_ruled_out

        if self.exits is None:
            return False
        swapped = False
        pers = self.pset.perimeters
        lo, hi = self.knot_lo, self.knot_hi
        todo = _leavers(self.params, self.phase, lo, hi)
        counts = None
        for i in todo.tolist():
            name = self.assigned[i]
            kp = pers[name].knot_params
            j = int((np.searchsorted(kp, self.params[i] % 1.0, side="right") - 1) % kp.size)
            lo[i], hi[i] = kp[j], kp[(j + 1) % kp.size]
            vis = self.visited[i]
            if vis is None or vis.perimeter != name:
                self.visited[i] = VisitedSamples.start(name, kp.size, index=j)
                continue
            if vis.last == j:
                continue
            self.visited[i] = vis = vis.advance(j)
            if not self.exits.is_exit(name, j):
                continue
            if counts is None:
                counts = self._counts()
            team = self.sc.allocation.swap_team
            others = [counts.get(e.other(name), 0) for e in self.exits.exits_at(name, j)]
            if swap_ruled_out(counts.get(name, 1), others, team=team):
                continue  # the team sizes alone rule the swap out (no decision needed)
            dec = decide_swap(
                vis,
                positions[i],
                pers,
                self.exits,
                counts,
                v_max=self.v_max,
                team=team,
                cache=self.alloc_cache,
                unvisited=False,  # Eq. 3.27 cannot change the decision (ALC-3.27-MOOT)
            )
            if dec is not None and dec.swap:
                self.assigned[i] = dec.other_perimeter
                self.assigned_arr[i] = self._pid(dec.other_perimeter)
                self.params[i] = np.nan
                self.phase[i] = _TRANSIT
                self.visited[i] = None
                lo[i] = hi[i] = np.nan
                counts = self._counts()
                self.swaps.append(
                    SwapRecord(round(float(self.t), 9), self.names[i], name, dec.other_perimeter)
                )
                swapped = True
        return swapped

    # -------------------------------------------------------------- guards

    def _guard(self, k: int, cmd: np.ndarray, poses: np.ndarray) -> None:
        bad = ~np.all(np.isfinite(poses), axis=1) | ~np.all(np.isfinite(cmd), axis=1)
        i = int(np.flatnonzero(bad)[0]) if bad.any() else 0
        raise SimulationError(
            f"robot {self.names[i]!r}: non-finite pose or command at step {k} "
            f"(t = {k * self.dt:.3f} s) in scenario {self.sc.name!r}"
        )

    def _guard_perimeters(self, k: int, old_pers) -> None:
        changed = [p for n, p in self.pset.perimeters.items() if old_pers.get(n) is not p]
        if not changed or np.isfinite(np.concatenate([p.samples for p in changed])).all():
            return
        bad = next(p for p in changed if not np.isfinite(p.samples).all())
        raise SimulationError(
            f"perimeter {bad.name!r}: non-finite samples at step {k} "
            f"(t = {k * self.dt:.3f} s) in scenario {self.sc.name!r}"
        )

    # -------------------------------------------------------------- main loop

    def execute(self) -> SimulationResult:
        wall0 = time.perf_counter()
        w, sc, dt, R = self.w, self.sc, self.dt, self.R
        T = self.n_steps + 1
        self.pset = w._set0.copy()
        self.alloc_cache = AllocationCache()  # swap-decision quantities per perimeter object
        self.pid_table: list[str] = []
        self.pid_index: dict[str, int] = {}
        for name in self.pset.perimeters:
            self._pid(name)
        self.snapshots: list[PerimeterSnapshot] = []
        self.events: list[EventRecord] = []
        self.swaps: list[SwapRecord] = []

        poses = np.ascontiguousarray(sc.start_poses, dtype=np.float64).copy()
        new_poses = np.empty_like(poses)
        self._allocate()
        self.assigned_arr = np.array([self._pid(a) for a in self.assigned], dtype=np.int64)
        self.params = np.full(R, np.nan)
        self.phase = np.zeros(R, dtype=np.int8)
        self._set_exits(w._initial_exits)

        rec_t = np.round(np.arange(T) * dt, 10)
        rec_pose = np.empty((T, R, 3))
        rec_cmd = np.empty((T, R, 2))
        rec_ref = np.empty((T, R, 5))
        rec_err = np.empty((T, R, 3))
        rec_asg = np.empty((T, R), dtype=np.int16)
        rec_phase = np.empty((T, R), dtype=np.int8)
        rec_nper = np.empty(T, dtype=np.int16)

        trk, sched, avo = _kernel_params(w.schedule, w.robot, w.config)
        avoid_cfg = w.config.avoidance
        avoid_on = avoid_cfg is not None
        if not avoid_on:  # same argument types either way (the kernel compiles once)
            avoid_cfg = AvoidanceConfig()
            avo = _core_params(w.robot, avoid_cfg)
        pair_radius = _pair_radius(w.robot, avoid_cfg, dt)
        no_pairs = np.empty((0, 2), dtype=np.int64)
        kd_tree = avoid_on and R > 48  # larger teams: neighbour pairs from a k-d tree

        snap_every = max(1, round(sc.simulation.snapshot_interval / dt))
        update_every = sc.perimeter.update_every(dt)
        report_every = max(1, self.n_steps // 200)
        self._snapshot(0.0)
        tables = w._initial_tables.copy()  # curve conversions, reused until a refit
        per_list = self._perimeter_list()
        batch = tables.batch(per_list)
        tab = batch.kernel_tables()
        slot = np.ascontiguousarray(batch.slot, dtype=np.int64)
        for k in range(T):
            self.t = k * dt
            pairs = _neighbour_pairs(poses[:, :2], pair_radius) if kd_tree else no_pairs
            finite, left = _team_step(
                poses, self.params, self.phase, slot, tab, trk, sched, dt, avoid_on, avo,
                pairs, pair_radius, self.knot_lo, self.knot_hi, rec_pose[k], rec_cmd[k],
                rec_ref[k], rec_err[k], rec_phase[k], new_poses,
            )  # fmt: skip
            rec_asg[k] = self.assigned_arr
            rec_nper[k] = len(self.pset.perimeters)
            if k % snap_every == 0 and k > 0:
                self._snapshot(self.t)
            if k == T - 1:
                break
            if not finite:
                self._guard(k, rec_cmd[k], new_poses)
            poses, new_poses = new_poses, poses

            self.t = (k + 1) * dt
            events = ()
            if (k + 1) % update_every == 0:
                old_pers = dict(self.pset.perimeters)
                try:
                    events = self.pset.step(update_every * dt)
                except PerimctlError as err:
                    raise SimulationError(
                        f"perimeter update at step {k + 1} (t = {self.t:.3f} s) in scenario "
                        f"{sc.name!r} failed: {err}"
                    ) from err
                self._guard_perimeters(k + 1, old_pers)
                if not events:
                    per_list, old_tab, old_slot = self._perimeter_list(), tab, slot
                    batch = tables.batch(per_list)
                    tab = batch.kernel_tables()
                    slot = np.ascontiguousarray(batch.slot, dtype=np.int64)
                    self._carry_refits(old_pers, old_tab, old_slot, tab, slot)
                left = True  # references were carried (or reset): recheck the knot intervals
            if events:
                for e in events:
                    self.events.append(
                        EventRecord(round(float(e.t), 9), e.kind, tuple(e.before), tuple(e.after))
                    )
                    for pid in e.after:
                        self._pid(pid)
                self._reallocate(events, old_pers, poses[:, :2], tables)
                self.assigned_arr = np.array([self._pid(a) for a in self.assigned], dtype=np.int64)
                self._snapshot(self.t)
                per_list = None
            if left and sc.allocation.exit_swaps and self._exit_swaps(poses[:, :2]):
                per_list = None
            if per_list is None:
                per_list = self._perimeter_list()
                batch = tables.batch(per_list)
                tab = batch.kernel_tables()
                slot = np.ascontiguousarray(batch.slot, dtype=np.int64)
            if (k + 1) % update_every == 0:
                tables.prune(per_list)  # forget the curves of the previous update
            if self.progress is not None and (k + 1) % report_every == 0:
                self.progress(k + 1, self.n_steps)
        if self.snapshots[-1].t < rec_t[-1] - 1e-9:
            self._snapshot(rec_t[-1])
        if self.progress is not None:
            self.progress(self.n_steps, self.n_steps)
        return SimulationResult(
            scenario=sc.name,
            seed=sc.simulation.seed,
            dt=dt,
            robot_names=self.names,
            robot_colours=tuple(r.colour for r in sc.robots),
            robot_radius=sc.robot.radius,
            v_max=sc.robot.v_max,
            w_max=sc.robot.w_max,
            time=rec_t,
            poses=rec_pose,
            commands=rec_cmd,
            references=rec_ref,
            errors=rec_err,
            assigned=rec_asg,
            perimeter_ids=tuple(self.pid_table),
            phase=rec_phase,
            phase_names=tuple(p.name.lower() for p in sorted(NavigationPhase)),
            n_perimeters=rec_nper,
            events=tuple(self.events),
            swaps=tuple(self.swaps),
            snapshots=tuple(self.snapshots),
            wall_time=time.perf_counter() - wall0,
        )
