"""The mutable state of a running :class:`perimctl.World` (one per :meth:`World.reset`).

The engine advances the team, the perimeters and the allocation by one step at a time and
keeps the log. Two paths compute a step's commands:

* the **compiled path**, when every part is a built-in one (unicycle vehicle, tangent
  linear or De Luca controller, straight-line transit, the potential-field avoidance or
  none): one call of :func:`perimctl._kernels.team.team_step` for the whole team;
* the **Python path**, when a part is a user's own: the same compiled navigation kernel
  decides phases and references (and advances them), then the user's parts give the
  commands of the robots in their phase, the vehicle saturates and integrates them and
  collision avoidance (built-in or the user's) adjusts them in between.

Everything else (perimeter updates, reference carry across refits, events and
reallocation, visited samples and exit-point swaps) is shared by both paths.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from .._kernels import flat
from .._kernels.avoidance import neighbour_pairs
from .._kernels.frames import _carry_many
from .._kernels.navigation import _IDLE, _TRACKING, _TRANSIT
from .._kernels.team import (
    LogArrays,
    StepParams,
    TeamArrays,
    leavers,
    navigate,
    team_finish,
    team_step,
)
from ..errors import PerimctlError
from ..navigation.avoidance import avoid_collisions
from ..navigation.controller import TrackingContext
from ..navigation.reference import carry_reference_params
from ..navigation.tracker import NavigationPhase
from .exposure import HazardLog
from .idleness import IdlenessTracker
from .result import EventRecord, PerimeterSnapshot, SimulationResult, SwapRecord
from .state import WorldState

if TYPE_CHECKING:
    from .world import World

__all__: list[str] = []


class SimulationError(PerimctlError):
    """The simulation produced a non-finite state (names the robot/perimeter and the step)."""


def _exit_table(perimeters: list, previous: Any = None) -> Any:
    """The exit points of ``perimeters``: the full table, or for many perimeters one whose
    rows are computed on demand (the pairs still valid carried over from ``previous``)."""
    from ..allocation import exit_points
    from ..allocation.exit_table import LAZY_EXIT_PERIMETERS, RowExitPointTable

    if len(perimeters) <= 1:
        return None
    if len(perimeters) <= LAZY_EXIT_PERIMETERS:
        return exit_points(perimeters)
    if isinstance(previous, RowExitPointTable):
        return previous.successor(perimeters)
    return RowExitPointTable.of_perimeters(perimeters)


class _Log:
    """Growable per-step arrays of the run (rows ``0 .. k``)."""

    def __init__(self, n_robots: int, capacity: int) -> None:
        self.R = n_robots
        self._alloc(max(1, capacity))

    def _alloc(self, cap: int) -> None:
        R = self.R
        self.cap = cap
        self.pose = np.empty((cap, R, 3))
        self.cmd = np.empty((cap, R, 2))
        self.ref = np.empty((cap, R, 5))
        self.err = np.empty((cap, R, 3))
        self.asg = np.empty((cap, R), dtype=np.int16)
        self.phase = np.empty((cap, R), dtype=np.int8)
        self.nper = np.empty(cap, dtype=np.int16)
        #: the kernel's record of the log, flattened (see perimctl._kernels.flat)
        self.arrays = flat(LogArrays(self.pose, self.cmd, self.ref, self.err, self.phase))

    def ensure(self, k: int) -> None:
        if k < self.cap:
            return
        old = {n: getattr(self, n) for n in ("pose", "cmd", "ref", "err", "asg", "phase", "nper")}
        self._alloc(max(2 * self.cap, k + 1))
        for n, a in old.items():
            getattr(self, n)[: a.shape[0]] = a


class Engine:
    """One run of a world: state, log and the step (see the module docstring)."""

    def __init__(self, world: World, capacity: int) -> None:
        w = self.w = world
        self.dt = w.dt
        self.R = w.team.size
        self.names = w.team.names
        self.v_max = w.team.v_max
        self.wall0 = time.perf_counter()
        plan = self.plan = w.plan
        start_ = w.start
        # the parts as their declared interfaces (perimctl.sim.plan)
        self.policy = plan.allocation.hooks
        self.law = plan.controller.hooks
        self.planner = plan.transit.hooks
        self.layer = None if plan.avoidance is None else plan.avoidance.hooks
        self.model = plan.vehicle.hooks
        self.v_alloc = w.team.allocation_speeds()  # (R,) for a team of different speeds
        for part in (self.policy, self.law, self.planner, self.layer, self.model):
            if part is not None:  # (the built-in avoidance is a configuration: no state)
                part.reset()  # parts with a state per run start afresh
        self.swap_policy = self.policy if plan.swaps else None
        # robots whose tracking commands the compiled navigation computes (a mixed team's
        # unicycles): the controller is asked for the others only
        self.law_rows = np.ones(self.R, dtype=bool)
        self.law_rows[plan.controller.kernel_robots] = False
        self.pset = start_.perimeters.copy()
        self.pid_table: list[str] = []
        self.pid_index: dict[str, int] = {}
        for name in self.pset.perimeters:
            self._pid(name)
        self.snapshots: list[PerimeterSnapshot] = []
        self.events: list[EventRecord] = []
        self.swaps: list[SwapRecord] = []
        self._step_marks = (0, 0)  # events and swaps recorded before the last step

        self.poses = np.ascontiguousarray(w.team.poses, dtype=np.float64).copy()
        self.new_poses = np.empty_like(self.poses)
        # each robot's reference speed along its perimeter (the even-spacing controller
        # changes it step by step)
        self.ref_speed = np.full(self.R, float(w.tracker.speed))
        self.allocation = start_.allocation
        self.assigned: list[str | None] = list(self.allocation.assignment)
        self.assigned_arr = np.array([self._pid(a) for a in self.assigned], dtype=np.int64)
        self.params = np.full(self.R, np.nan)
        self.phase = np.zeros(self.R, dtype=np.int8)
        self._set_exits(start_.exits)

        self.log = _Log(self.R, capacity)
        self.hazard = HazardLog(self.R, radius=w.team.radius, capacity=capacity)
        self.k = 0
        self.t = 0.0
        self.prm: StepParams = plan.records
        self._prm_flat = flat(self.prm)
        # large teams: neighbour pairs from a grid of cells (neighbour_pairs)
        self.find_pairs = plan.neighbour_grid
        self.no_pairs = np.empty((0, 2), dtype=np.int64)
        self.snap_every = plan.snapshot_every
        self.update_every = plan.update_every
        self._snapshot(0.0)
        self.tables = start_.tables.copy()  # curve conversions, reused until a refit
        self.idle: IdlenessTracker | None = None
        if w.idleness is not None:
            self.idle = IdlenessTracker(
                w.idleness, fov_radius=w.team.fov_radius, t0=0.0, perimeters=self.pset.perimeters
            )
            self.idle.observe(0.0, self.poses[:, :2], self.pset.perimeters)
        self.per_list: list | None = self._perimeter_list()
        self._rebatch()
        self.law.observe(0.0, self.pset.perimeters, ())
        self.override: np.ndarray | None = None  # commands of the next step from outside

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
        self.snapshots.append(self._make_snapshot(t))

    def _make_snapshot(self, t: float) -> PerimeterSnapshot:
        pers = self.pset.perimeters
        return PerimeterSnapshot(
            float(t),
            {k: p.samples for k, p in pers.items()},
            {k: p.calculated_samples for k, p in pers.items()},
        )

    def _perimeter_list(self) -> list:
        pers = self.pset.perimeters
        return [None if a is None else pers[a] for a in self.assigned]

    def _rebatch(self) -> None:
        self.per_list = self._perimeter_list()
        batch = self.tables.batch(self.per_list)
        self.tab = batch.kernel_tables()
        self._tab_flat = flat(self.tab)
        self.slot = np.ascontiguousarray(batch.slot, dtype=np.int64)

    def _set_exits(self, exits: Any = None) -> None:
        if self.swap_policy is None:
            self.exits = None
        else:
            pers = list(self.pset.perimeters.values())
            previous = getattr(self, "exits", None)
            self.exits = exits if exits is not None else _exit_table(pers, previous)
        self.visited: list = [None] * self.R
        self._counts_of: tuple[np.ndarray, dict[str, int]] | None = None  # (see _counts)
        self.knot_lo = np.full(self.R, np.nan)  # knot interval of each reference
        self.knot_hi = np.full(self.R, np.nan)

    def _counts(self) -> dict[str, int]:
        """Robots per assigned perimeter (first-assigned order).

        The same object while the assignment stays the same (a swap policy's statistics
        are computed once per counts object); a new one after a swap or a reallocation.
        """
        kept = self._counts_of
        if kept is not None and np.array_equal(kept[0], self.assigned_arr):
            return kept[1]
        out: dict[str, int] = {}
        for a in self.assigned:
            if a is not None:
                out[a] = out.get(a, 0) + 1
        self._counts_of = (self.assigned_arr.copy(), out)
        return out

    # -------------------------------------------------------------- commands of a step

    def _commands(self, k: int, *, commit: bool) -> tuple[bool, bool]:
        """Commands at ``t_k`` for the whole team, written to log row ``k``.

        ``commit``: update the references and phases in place (a real step); otherwise
        the row is computed on copies (the final row of a result). Returns ``(finite,
        left)`` as :func:`perimctl._kernels.team.team_step` does; the new poses are in
        ``self.new_poses``. The plan (:class:`perimctl.sim.plan.StepPlan`) says which
        parts the kernel computes; the phases are decided before any command.
        """
        log, plan = self.log, self.plan
        params = self.params if commit else self.params.copy()
        phase = self.phase if commit else self.phase.copy()
        pairs = self.no_pairs
        if self.find_pairs:
            pairs = neighbour_pairs(self.poses[:, :2], self.prm.pair_radius)
        # (TeamArrays holds arrays only: its flattened form is the tuple of them)
        team = (self.poses, params, phase, self.slot, self.knot_lo, self.knot_hi,
                self.new_poses, self.ref_speed)  # fmt: skip
        override = self.override if commit else None  # commands given from outside
        if plan.fused and override is None:
            finite, left = team_step(team, self._tab_flat, self._prm_flat, pairs, log.arrays, k)
            return bool(finite), bool(left)
        # phases and references first (advanced in place), with the built-in law's commands
        rec_ref, rec_err = log.ref[k], log.err[k]
        nom_v, nom_w = np.empty(self.R), np.empty(self.R)
        navigate(team, self._tab_flat, self._prm_flat, rec_ref, rec_err, nom_v, nom_w)
        if plan.compiled_without_transit and override is None and not (phase == _TRANSIT).any():
            # nobody needs the user's planner: the kernel's avoidance, log row and motion
            finite, left = team_finish(team, self._prm_flat, pairs, log.arrays, k, nom_v, nom_w)
            return bool(finite), bool(left)
        return self._python_commands(TeamArrays(*team), k, nom_v, nom_w, commit=commit,
                                     override=override)  # fmt: skip

    def _python_commands(
        self, a: TeamArrays, k: int, nom_v: np.ndarray, nom_w: np.ndarray, *,
        commit: bool = True, override: np.ndarray | None = None,
    ) -> tuple[bool, bool]:
        """The step through the parts' Python methods, after the compiled navigation.

        ``nom_v``, ``nom_w``: the built-in law's commands of every row (the compiled
        parts'); ``override``: ``(R, 2)`` commands given from outside
        (:meth:`World.step`), whose finite rows replace the parts' commands before the
        vehicle's saturation and the safety layer.
        """  # fmt: skip
        plan = self.plan
        log = self.log
        rec_pose, rec_cmd, rec_ref, rec_phase = log.pose[k], log.cmd[k], log.ref[k], log.phase[k]
        rec_pose[:, :] = a.poses
        cmd = np.column_stack([nom_v, nom_w])
        phase = a.phase
        tracking = np.flatnonzero(phase == _TRACKING)
        transit = np.flatnonzero(phase == _TRANSIT)
        idle = phase == _IDLE
        custom = False
        asked = tracking[self.law_rows[tracking]]  # (the others: the kernel's thesis law)
        if not plan.controller.compiled and asked.size:
            context = TrackingContext(
                self.t, self.pset.perimeters, tuple(str(self.assigned[i]) for i in asked),
                a.params[asked],
            )  # fmt: skip
            out = self.law.command(
                a.poses[asked], rec_ref[asked], self.dt, robots=asked, context=context
            )
            cmd[asked] = self._checked("controller", out, asked)
            custom = True
        if not plan.transit.compiled and transit.size:
            out = self.planner.command(
                a.poses[transit], rec_ref[transit, :3], dt=self.dt,
                perimeters=tuple(self.pset.perimeters.values()), robots=transit,
                v_max=self.v_max,
            )  # fmt: skip
            cmd[transit] = self._checked("transit planner", out, transit)
            custom = True
        cmd[idle] = 0.0
        if override is not None:
            given = np.isfinite(override).all(axis=1)
            cmd[given] = override[given]
            custom = True
        if custom or not plan.vehicle.compiled:
            cmd = np.asarray(self.model.saturate(cmd), dtype=float).reshape(self.R, 2)
        planned = cmd
        if plan.avoidance is not None:
            goals = np.ascontiguousarray(rec_ref[:, :2])
            if plan.avoid_config is not None and plan.robot is not None:
                res = avoid_collisions(
                    a.poses, cmd[:, 0], cmd[:, 1], goals=goals, parked=idle, robot=plan.robot,
                    config=plan.avoid_config, dt=self.dt,
                )  # fmt: skip
                cmd = np.column_stack([res.v, res.w])
            elif self.layer is not None:
                out = self.layer.adjust(a.poses, cmd, goals, idle, self.dt)
                cmd = self._checked("collision avoidance", out, np.arange(self.R))
            if transit.size and not plan.transit.compiled:
                # the region constraint of the safety layer: avoidance never pushes a
                # robot in transit into a region
                cmd[transit] = self.planner.keep_out(
                    a.poses[transit], planned[transit], cmd[transit], dt=self.dt,
                    perimeters=tuple(self.pset.perimeters.values()), radius=self.w.team.radius,
                    robots=transit,
                )  # fmt: skip
        rec_cmd[:, :] = cmd
        rec_phase[:] = phase
        finite = bool(np.isfinite(cmd).all())
        if finite:
            new = np.asarray(self.model.step(a.poses, cmd, self.dt), dtype=float)
            if new.shape != a.poses.shape:
                raise SimulationError(
                    f"vehicle model {plan.vehicle.name}.step returned shape "
                    f"{new.shape}, expected {a.poses.shape}"
                )
            a.new_poses[:, :] = new
            finite = bool(np.isfinite(new).all())
            if commit:
                self.model.commit()  # a model's own states (velocity, steering...)
        left = leavers(a.params, phase, a.knot_lo, a.knot_hi).size > 0
        return finite, left

    def _checked(self, part: str, out: Any, rows: np.ndarray) -> np.ndarray:
        try:
            c = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise SimulationError(
                f"{part} returned {type(out).__name__} that is not an ({rows.size}, 2) array "
                f"of numbers at step {self.k} (t = {self.t:.3f} s)"
            ) from None
        if c.shape != (rows.size, 2):
            raise SimulationError(
                f"{part} returned commands of shape {c.shape}, expected ({rows.size}, 2) "
                f"at step {self.k} (t = {self.t:.3f} s)"
            )
        bad = ~np.isfinite(c).all(axis=1)
        if bad.any():
            i = int(rows[np.flatnonzero(bad)[0]])
            raise SimulationError(
                f"robot {self.names[i]!r}: the {part} returned a non-finite command at step "
                f"{self.k} (t = {self.t:.3f} s)"
            )
        return c

    # -------------------------------------------------------------- allocation

    def _reallocate(self, events: Any, old_pers: dict, positions: np.ndarray) -> None:
        """Successors, rerun of the allocation and reference carry after events."""
        prev = dataclasses.replace(self.allocation, assignment=tuple(self.assigned))
        new_pers = self.pset.perimeters
        r = self.policy.reallocate(
            prev, positions, list(new_pers.values()), events, v_max=self.v_alloc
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
            if name is None:  # (kept robots have a perimeter)
                continue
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

    def _carry_refits(self, old_pers: dict, old_tab: Any, old_slot: np.ndarray) -> None:
        """Project the references of robots whose perimeter was refitted (no event).

        A refit keeps the parametrisation and the curve moved by at most the boundary
        speed times the update interval, so a few Newton steps from the previous parameter,
        batched over all perimeters (``old_tab`` / ``self.tab`` are the kernel tables of the
        stacked curves before and after the update), find the projection; a re-parametrised
        curve gets the global closest-point search.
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
            _carry_many(old_tab, old_slot[local], self.tab, self.slot[local], u, 3, 0.05)
            self.params[local] = u
        for i in np.flatnonzero(how == 2).tolist():  # re-parametrised: project globally
            pid = self.assigned[i]
            if pid is None:  # (a tracking robot always has a perimeter)
                continue
            q = old_pers[pid].evaluate(self.params[i : i + 1])
            self.params[i : i + 1] = carry_reference_params(new_pers[pid], q)
            self.knot_lo[i] = self.knot_hi[i] = np.nan

    def _space(self) -> None:
        """Even spacing: the reference speed of each tracking robot for this step (the
        spacing controller's for robots sharing a perimeter, else the tracker's)."""
        from .spacing import spacing_reference_speeds

        cfg = self.w.spacing
        if cfg is None:
            return
        pid = np.where(self.phase == _TRACKING, self.assigned_arr, -1)
        self.ref_speed[:] = spacing_reference_speeds(self.params, pid, self.w.tracker.speed, cfg)

    def _exit_swaps(self, positions: np.ndarray) -> bool:
        """Visited-sample bookkeeping and the exit-point swap decision (Sec. 3.3.5).

        Each tracking robot remembers the knot interval ``[lo, hi)`` its reference is in;
        only robots that left it update their visited set and, at an exit point, ask the
        swap policy.
        """
        from ..allocation import VisitedSamples

        if self.exits is None or self.swap_policy is None:
            return False
        swapped = False
        pers = self.pset.perimeters
        lo, hi = self.knot_lo, self.knot_hi
        todo = leavers(self.params, self.phase, lo, hi)
        counts = None
        policy = self.swap_policy
        every_knot = policy.every_knot
        for i in todo.tolist():
            name = self.assigned[i]
            if name is None:  # (a tracking robot always has a perimeter)
                continue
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
            if counts is None:
                counts = self._counts()
            if not policy.may_swap(name, counts, pers):  # team sizes rule every swap out
                continue
            if not every_knot and not self.exits.is_exit(name, j):
                continue
            if counts is None:
                counts = self._counts()
            dec = policy.decide_swap(
                vis, positions[i], pers, self.exits, counts,
                v_max=self.v_max if np.ndim(self.v_alloc) == 0 else float(self.v_alloc[i]),
                robot=i,
            )  # fmt: skip
            if dec is not None and dec.swap:
                self._restart(i, dec.other_perimeter)
                counts = self._counts()
                self.swaps.append(
                    SwapRecord(round(float(self.t), 9), self.names[i], name, dec.other_perimeter)
                )
                swapped = True
        return swapped

    def reassign(self, i: int, name: str | None) -> None:
        """Send robot ``i`` to perimeter ``name`` (None: idle) from the next step on.

        As an exit-point swap does: the reference restarts, the robot enters transit (or
        parks) and its visited samples begin anew. Its own perimeter again: no change.
        """
        if name == self.assigned[i]:
            return
        self._restart(i, name)
        self.per_list = None  # (the next step's commands rebatch the curves first)

    def _restart(self, i: int, name: str | None) -> None:
        """Robot ``i`` now serves ``name`` (None: parks): its reference, knot interval and
        visited samples start anew, and it drives there in transit."""
        self.assigned[i] = name
        self.assigned_arr[i] = self._pid(name)
        self.params[i] = np.nan
        self.phase[i] = _IDLE if name is None else _TRANSIT
        self.visited[i] = None
        self.knot_lo[i] = self.knot_hi[i] = np.nan

    # -------------------------------------------------------------- guards

    def _guard(self, k: int, cmd: np.ndarray, poses: np.ndarray) -> None:
        bad = ~np.all(np.isfinite(poses), axis=1) | ~np.all(np.isfinite(cmd), axis=1)
        i = int(np.flatnonzero(bad)[0]) if bad.any() else 0
        raise SimulationError(
            f"robot {self.names[i]!r}: non-finite pose or command at step {k} "
            f"(t = {k * self.dt:.3f} s) in {self.w.name!r}"
        )

    def _guard_perimeters(self, k: int, old_pers: dict) -> None:
        changed = [p for n, p in self.pset.perimeters.items() if old_pers.get(n) is not p]
        if not changed or np.isfinite(np.concatenate([p.samples for p in changed])).all():
            return
        bad = next(p for p in changed if not np.isfinite(p.samples).all())
        raise SimulationError(
            f"perimeter {bad.name!r}: non-finite samples at step {k} "
            f"(t = {k * self.dt:.3f} s) in {self.w.name!r}"
        )

    # -------------------------------------------------------------- the step

    def set_poses(self, poses: Any) -> None:
        """Replace the current poses (measured poses of an external simulator or robot)."""
        from ..errors import InputError

        p = np.asarray(poses, dtype=float)
        if p.shape != (self.R, 3):
            raise InputError("poses", f"must have shape ({self.R}, 3), got {p.shape}")
        if not np.isfinite(p).all():
            raise InputError("poses", "contain NaN or infinite values")
        self.poses[:, :] = p

    def advance(self, commands: np.ndarray | None = None) -> None:
        """One step: commands at ``t_k`` (log row ``k``), motion, perimeters, allocation.

        ``commands``: ``(R, 2)`` commands from outside for this step (NaN rows: the parts').
        """
        k, dt, log = self.k, self.dt, self.log
        if k >= log.cap:
            log.ensure(k)
        self.t = k * dt
        if self.w.spacing is not None:
            self._space()
        if self.per_list is None:  # robots were reassigned from outside since the last step
            self._rebatch()
        self.override = commands
        try:
            finite, left = self._commands(k, commit=True)
        finally:
            self.override = None
        log.asg[k] = self.assigned_arr
        log.nper[k] = len(self.pset.perimeters)
        if k % self.snap_every == 0 and k > 0:
            self._snapshot(self.t)
        if not finite:
            self._guard(k, log.cmd[k], self.new_poses)
        self.poses, self.new_poses = self.new_poses, self.poses
        self._step_marks = (len(self.events), len(self.swaps))

        self.t = (k + 1) * dt
        events: Any = ()
        ue = self.update_every
        if (k + 1) % ue == 0:
            self._record_hazard(k)  # (rows up to k saw the perimeters before the update)
            old_pers = dict(self.pset.perimeters)
            try:
                events = self.pset.step(ue * dt)
            except PerimctlError as err:
                raise SimulationError(
                    f"perimeter update at step {k + 1} (t = {self.t:.3f} s) in "
                    f"{self.w.name!r} failed: {err}"
                ) from err
            self._guard_perimeters(k + 1, old_pers)
            self.law.observe(self.t, self.pset.perimeters, events)
            if not events:
                old_tab, old_slot = self.tab, self.slot
                self._rebatch()
                self._carry_refits(old_pers, old_tab, old_slot)
            left = True  # references were carried (or reset): recheck the knot intervals
        if events:
            for e in events:
                self.events.append(
                    EventRecord(round(float(e.t), 9), e.kind, tuple(e.before), tuple(e.after))
                )
                for pid in e.after:
                    self._pid(pid)
            self._reallocate(events, old_pers, self.poses[:, :2])
            self.assigned_arr = np.array([self._pid(a) for a in self.assigned], dtype=np.int64)
            self._snapshot(self.t)
            self.per_list = None
        if left and self._exit_swaps(self.poses[:, :2]):
            self.per_list = None
        if self.per_list is None:
            self._rebatch()
        if (k + 1) % ue == 0:
            self.tables.prune(self.per_list)  # forget the curves of the previous update
        if self.idle is not None and ((k + 1) % self.plan.idle_every == 0 or events):
            self.idle.observe(self.t, self.poses[:, :2], self.pset.perimeters, events)
        self.k = k + 1

    def _record_hazard(self, k: int) -> None:
        """Exposure flags of the rows not yet evaluated, up to row ``k`` (current perimeters)."""
        h, log = self.hazard, self.log
        if h.done <= k:
            rows = slice(h.done, k + 1)
            h.record(log.pose[rows, :, :2], log.asg[rows],
                     list(self.pset.perimeters.values()), self.pid_index)  # fmt: skip

    # -------------------------------------------------------------- views

    def state(self) -> WorldState:
        pers = self.pset.perimeters
        return WorldState(
            t=float(round(self.k * self.dt, 10)),
            step=self.k,
            robot_names=self.names,
            poses=self.poses,
            commands=self.log.cmd[self.k - 1] if self.k else np.full((self.R, 2), np.nan),
            phase=self.phase,
            params=self.params,
            assignment=tuple(self.assigned),
            perimeters=dict(pers),
            events=tuple(self.events[self._step_marks[0] :]),
            swaps=tuple(self.swaps[self._step_marks[1] :]),
            errors=self.log.err[self.k - 1] if self.k else np.full((self.R, 3), np.nan),
        )

    def result(self) -> SimulationResult:
        """The log up to now, with the row of the current time (the state is not changed)."""
        k, log = self.k, self.log
        log.ensure(k)
        self.t = k * self.dt
        if self.per_list is None:  # (reassigned from outside since the last step)
            self._rebatch()
        self._commands(k, commit=False)
        log.asg[k] = self.assigned_arr
        log.nper[k] = len(self.pset.perimeters)
        snaps = list(self.snapshots)
        t_end = round(k * self.dt, 10)
        t_snap = None
        if k % self.snap_every == 0 and k > 0:
            t_snap = k * self.dt  # (as a step records it)
        elif snaps[-1].t < t_end - 1e-9:
            t_snap = t_end
        if t_snap is not None:
            if abs(snaps[-1].t - t_snap) < 1e-9:
                snaps.pop()
            snaps.append(self._make_snapshot(t_snap))
        T = k + 1
        self._record_hazard(k)
        w = self.w
        return SimulationResult(
            scenario=w.name,
            seed=w.seed,
            dt=self.dt,
            robot_names=self.names,
            robot_colours=w.team.colours,
            robot_radius=w.team.radius,
            v_max=self.v_max,
            w_max=float(self.model.limits().get("w_max", np.inf)),
            time=np.round(np.arange(T) * self.dt, 10),
            poses=log.pose[:T],
            commands=log.cmd[:T],
            references=log.ref[:T],
            errors=log.err[:T],
            assigned=log.asg[:T],
            perimeter_ids=tuple(self.pid_table),
            phase=log.phase[:T],
            phase_names=tuple(p.name.lower() for p in sorted(NavigationPhase)),
            n_perimeters=log.nper[:T],
            events=tuple(self.events),
            swaps=tuple(self.swaps),
            snapshots=tuple(snaps),
            wall_time=time.perf_counter() - self.wall0,
            robot_models=w.team.models(),
            idleness=None if self.idle is None else self.idle.log(t_end),
            hazard=self.hazard.result(T),
        )
