"""The world behind both environments: building, seeding, decision points, stepping.

:class:`EnvCore` holds one :class:`perimctl.World` built from a scenario and steps it at
one of two levels:

* ``"task"``: an action per robot chooses which perimeter to serve (0: keep what the
  allocation policy decided; ``k >= 1``: the ``k``-th perimeter slot of the robot's last
  observation). Only robots at a *decision point* may choose; a step runs the simulator
  until the next one. Decision points: the start, every merge or split (every robot),
  a robot's reference reaching an exit point of its perimeter, a robot completing a lap
  of its perimeter (its reference parameter advanced by a whole turn since it last
  decided), every ``decision_interval`` seconds without another decision point (so that
  an agent is asked at least that often), and the end of the episode.
* ``"control"``: an action per robot is its command, scaled to the vehicle's limits
  (``[-1, 1]`` each); one step is one simulator step; the vehicle's saturation and the
  safety layer still apply.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..allocation import AllocationBase
from ..errors import InputError
from .observation import (
    ObservationConfig,
    PerimeterGeometry,
    check_sectors,
    idleness_rows,
    observe,
)
from .rewards import IDLENESS_TERMS, reward_rate, reward_weights

Level = Literal["task", "control"]


class _Watched(AllocationBase):
    """An allocation policy that tells the environment where robots reached exit points.

    Every call goes to the wrapped policy unchanged (its decisions, hence the run, are
    those of the policy alone); its declared ``may_swap`` is asked here, so that the
    simulator asks ``decide_swap`` at every exit point (and records it).
    """

    def __init__(self, inner: Any) -> None:
        self.inner = AllocationBase.of(inner)
        self.at_exit: set[int] = set()

    def allocate(self, positions: Any, perimeters: Any, *, robot_ids: Any, v_max: Any) -> Any:
        return self.inner.allocate(positions, perimeters, robot_ids=robot_ids, v_max=v_max)

    def reallocate(self, previous: Any, positions: Any, perimeters: Any, events: Any, *,
                   v_max: Any) -> Any:  # fmt: skip
        return self.inner.reallocate(previous, positions, perimeters, events, v_max=v_max)

    def reset(self) -> None:
        self.at_exit.clear()
        self.inner.reset()

    @property
    def exit_swaps(self) -> bool:
        return self.inner.exit_swaps

    @property
    def every_knot(self) -> bool:
        return self.inner.every_knot

    def decide_swap(self, visited: Any, position: Any, perimeters: Any, exits: Any,
                    counts: Any, *, v_max: float, robot: int | None = None) -> Any:  # fmt: skip
        name = visited.perimeter
        if exits is not None and exits.is_exit(name, visited.last) and robot is not None:
            self.at_exit.add(int(robot))
        if not self.inner.may_swap(name, counts, perimeters):
            return None
        if not self.every_knot and (exits is None or not exits.is_exit(name, visited.last)):
            return None
        return self.inner.decide_swap(visited, position, perimeters, exits, counts,
                                      v_max=v_max, robot=robot)  # fmt: skip


def command_bounds(vehicle: Any, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(n, 2)`` lowest and highest command of each robot, as the vehicle's own
    ``saturate`` limits one input at a time (the other zero)."""
    big = 1e9
    lo, hi = np.empty((n, 2)), np.empty((n, 2))
    for j in range(2):
        for sign, out in ((1.0, hi), (-1.0, lo)):
            c = np.zeros((n, 2))
            c[:, j] = sign * big
            out[:, j] = np.asarray(vehicle.saturate(c), dtype=float).reshape(n, 2)[:, j]
    if not (np.isfinite(lo).all() and np.isfinite(hi).all() and (hi > lo).all()):
        raise InputError("vehicle", "its saturate() must bound both commands of every robot")
    return lo, hi


def _with_strategy(sc: Any, strategy: str) -> Any:
    """``sc`` with its ``[allocation] strategy`` replaced (checked as the file key is)."""
    import dataclasses

    from ..sim.scenario.values import check_setting

    value = check_setting(sc.source, "allocation", strategy, sc.allocation, "strategy")
    return dataclasses.replace(sc, allocation=dataclasses.replace(sc.allocation, strategy=value))


def _scenario(scenario: Any) -> Any:
    from ..sim.scenario import Scenario, load_scenario

    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str | Path):
        return load_scenario(scenario)
    raise InputError("scenario", f"must be a scenario name, a path or a Scenario, got {scenario!r}")


class EnvCore:
    """One scenario's world, stepped at the task or the control level (module docstring).

    Parameters
    ----------
    scenario : str, Path or Scenario
    level : {"task", "control"}
    observation : ObservationConfig
    reward : str or mapping of str to float
        :func:`perimctl.envs.reward_weights`.
    duration : float or None
        Episode length (s); default the scenario's.
    decision_interval : float or None
        Task level: the longest simulated time between two decision points (s); None:
        only the events of the module docstring.
    allocation : str or None
        An ``[allocation] strategy`` replacing the scenario's (``"greedy"``,
        ``"optimal"``, ``"patrol_sequence"``, ``"patrol_tour"``): what action 0 follows.
    """

    def __init__(
        self,
        scenario: Any,
        *,
        level: Level,
        observation: ObservationConfig | None = None,
        reward: str | Mapping[str, float] = "mean_idleness",
        duration: float | None = None,
        decision_interval: float | None = 10.0,
        allocation: str | None = None,
    ) -> None:
        if level not in ("task", "control"):
            raise InputError("level", f"must be 'task' or 'control', got {level!r}")
        self.level = level
        self.base = _scenario(scenario)
        if duration is not None:
            self.base = self.base.with_overrides(duration=duration)
        if allocation is not None:
            self.base = _with_strategy(self.base, allocation)
        self.obs_cfg = ObservationConfig() if observation is None else observation
        if not isinstance(self.obs_cfg, ObservationConfig):
            raise InputError("observation", "must be an ObservationConfig")
        self.weights = reward_weights(reward)
        self._idle_terms = bool(IDLENESS_TERMS & self.weights.keys())
        self._idle: NDArray[np.float64] = np.zeros((0, 0))  # (P, M) rows, at step _idle_k
        self._idle_k = -1
        self.interval_steps: int | None = None
        if decision_interval is not None:
            from .._validate import positive

            di = positive("decision_interval", decision_interval)
            self.interval_steps = max(1, round(di / self.base.simulation.dt))
        self.seed = int(self.base.simulation.seed)
        self.world = self._build(self.base)
        self.names: tuple[str, ...] = tuple(self.world.team.names)
        self.R = len(self.names)
        self.K = self.obs_cfg.perimeters
        points = self.world.idleness.points if self.world.idleness is not None else 64
        check_sectors(self.obs_cfg, points)
        self._points = points
        self.cmd_lo, self.cmd_hi = command_bounds(self.world.team.vehicle, self.R)
        self._cmd_span = self.cmd_hi - self.cmd_lo
        self.n_steps = max(1, round(self.world.duration / self.world.dt))
        self.reset(None)

    # ---------------------------------------------------------------- building

    def _build(self, sc: Any) -> Any:
        from ..sim.scenario.parts import scenario_allocation
        from ..sim.world import World

        planner = sc.transit_planner()
        inner = scenario_allocation(sc, planner)
        self.policy = _Watched(inner)
        if self.level == "control":  # no decision points: the policy as the scenario has it
            return World.from_scenario(sc, transit=planner, allocation=inner)
        return World.from_scenario(sc, transit=planner, allocation=self.policy)

    def reset(self, seed: int | None) -> None:
        """Start an episode (``seed``: the scene's randomness; None keeps the last one)."""
        if seed is not None and int(seed) != self.seed:
            self.seed = int(seed)
            self.world = self._build(self.base.with_overrides(seed=self.seed))
        self.state = self.world.reset()
        self._idle_k = -1
        self.geometry = PerimeterGeometry(self._points)
        self.k = 0
        self.lap = np.zeros(self.R)  # reference-parameter advance since the last decision
        self.last_u = np.full(self.R, np.nan)
        self.decide = np.ones(self.R, dtype=bool)  # the start is a decision point
        self.invalid = 0
        self._observe()

    # ---------------------------------------------------------------- observing

    def _idleness(self) -> NDArray[np.float64]:
        """The world's boundary idleness now: keeps its ``(P, M)`` rows (in the order of
        the state's perimeters) for the observation, returns its values flat (for the
        reward)."""
        names, rows = self.world.boundary_idleness_array()
        if rows.shape == (len(names), self._points) and names == tuple(self.state.perimeters):
            flat = rows.reshape(-1)  # (the world's rows, in the state's order: no copy)
        else:
            rows, flat = idleness_rows(dict(zip(names, rows, strict=True)),
                                       list(self.state.perimeters), self._points)  # fmt: skip
        self._idle, self._idle_k = rows, self.k
        return flat

    def _observe(self) -> None:
        s = self.state
        if self._idle_k != self.k:
            self._idleness()
        feats, mask, slots = observe(
            self.obs_cfg, self.geometry, poses=s.poses, phase=s.phase, errors=s.errors,
            params=s.params, assignment=s.assignment, perimeters=s.perimeters,
            idleness=self._idle,
        )  # fmt: skip
        self.features, self.perimeter_mask, self.slots = feats, mask, slots

    def action_mask(self) -> NDArray[np.int8]:
        """``(R, K + 1)`` task-level masks: 0 always; slots only at a decision point."""
        m = np.zeros((self.R, self.K + 1), dtype=np.int8)
        m[:, 0] = 1
        m[:, 1:] = self.perimeter_mask * self.decide[:, None]
        return m

    @property
    def done(self) -> bool:
        return self.k >= self.n_steps

    # ---------------------------------------------------------------- stepping

    def _world_step(self, commands: NDArray[np.float64] | None) -> float:
        self.state = self.world.step(commands=commands)
        self.k += 1
        idle = self._idleness() if self._idle_terms else None
        return reward_rate(self.weights, self.world, self.state.poses, idle) * self.world.dt

    def step_control(self, actions: NDArray[np.float64]) -> float:
        """One simulator step with ``(R, 2)`` actions in ``[-1, 1]`` (NaN rows: the world's)."""
        a = np.asarray(actions, dtype=float)
        # lo + (clip(a, -1, 1) + 1) / 2 (hi - lo), the same operations in the same order
        scaled = np.maximum(a, -1.0)
        np.minimum(scaled, 1.0, out=scaled)
        scaled += 1.0
        scaled *= 0.5
        scaled *= self._cmd_span
        np.add(self.cmd_lo, scaled, out=scaled)
        if not math.isfinite(np.add.reduce(a, axis=None)):  # (a NaN or an inf, or overflow)
            scaled[~np.isfinite(a).all(axis=1)] = np.nan
        r = self._world_step(scaled)
        self._observe()
        return r

    def step_task(self, actions: Sequence[int]) -> float:
        """Apply the perimeter choices, then simulate until the next decision point."""
        chosen: dict[str | int, str | None] = {}
        for i, a in enumerate(actions):
            a = int(a)
            if a == 0:
                continue
            target = self.slots[i][a - 1] if 1 <= a <= self.K and self.decide[i] else None
            if target is None:
                self.invalid += 1
                continue
            chosen[i] = target
        if chosen:
            self.world.assign_many(chosen)
        self.decide[:] = False
        self.lap[:] = 0.0
        self.last_u = np.where(self.state.phase == 2, self.state.params, np.nan)
        own = list(self.state.assignment)
        total = 0.0
        k0 = self.k
        while not self.done:
            total += self._world_step(None)
            s = self.state
            if s.events:
                self.decide[:] = True
            if self.policy.at_exit:
                self.decide[list(self.policy.at_exit)] = True
                self.policy.at_exit.clear()
            # laps: the reference's advance on the same perimeter since the last decision
            same = np.array([a == b for a, b in zip(s.assignment, own, strict=True)])
            u = np.where(s.phase == 2, s.params, np.nan)
            du = (u - self.last_u + 0.5) % 1.0 - 0.5
            ok = same & np.isfinite(du)
            self.lap[ok] += np.abs(du[ok])
            self.lap[~same] = 0.0
            own = list(s.assignment)
            self.last_u = u
            self.decide |= self.lap >= 1.0
            if self.interval_steps is not None and self.k - k0 >= self.interval_steps:
                self.decide[:] = True
            if self.decide.any():
                break
        self.lap[self.decide] = 0.0
        self._observe()
        return total
