"""The CBF safety filter's cost per step (the collision study's timing,
:mod:`perimctl.figures.ctrl_avoidance`): the sparse filter against the dense baseline on
dense random teams, and the filter's share of a simulator step (:func:`run_filter_cost`).

The timings are wall times of the machine that runs them: they change from run to run
(:meth:`FilterCost.markdown` reports them; the ratios are the result).

Examples
--------
>>> from perimctl.figures.ctrl_avoidance_cost import run_filter_cost
>>> cost = run_filter_cost(sizes=(9,), steps=2, world_robots=None)
>>> [r["robots"] for r in cost.rows], cost.world  # (no simulator timing asked for)
([9], {})
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .ctrl_avoidance_scene import DT, _int_in, _positive_number

__all__ = ["FilterCost", "run_filter_cost"]


@dataclass(frozen=True, eq=False)
class FilterCost:
    """What :func:`run_filter_cost` measured.

    Attributes
    ----------
    rows : tuple of dict
        Per team size: ``robots, pairs, rows, qp_robots`` (means over the steps),
        ``sparse_ms`` (median) and ``sparse_max_ms``, ``dense_ms`` (median; None when
        skipped), ``dense_steps``, ``dense`` (``"run"`` or why it was skipped) and
        ``max_command_difference`` (sparse vs dense).
    world : dict
        The simulator at ``world_robots`` robots: median and mean ``World.step()`` (ms)
        with the CBF filter (``cbf_*``), without avoidance (``none_*``) and with a
        pass-through avoidance that keeps the commands (``python_*``: the Python step any
        avoidance that is not built in needs, without a filter), interleaved; the filter's
        own time (``filter_median_ms``); ``share``: ``1 - none / cbf`` of the medians (what
        the filter adds to a step, the Python step it needs included; ``share_of_mean``
        the same of the means); ``own_share``: the filter's own median over the CBF step's
        median (``own_share_of_mean``: of the means); ``python_share``: ``1 - none /
        python`` of the medians; ``stats``: the filter's counters.
    steps, seed : int
    wall_time : float
    """

    rows: tuple[dict[str, Any], ...] = field(repr=False)
    world: dict[str, Any] = field(repr=False)
    steps: int
    seed: int
    wall_time: float

    def to_dataframe(self) -> Any:
        """One row per team size (pandas DataFrame)."""
        import pandas as pd

        return pd.DataFrame(list(self.rows))

    def markdown(self) -> str:
        """The cost table and the share of a simulator step, as a report section."""
        lines = [
            f"Filter cost per step (dense random teams, one robot per m^2, all crossing; "
            f"{self.steps} steps, seed {self.seed}):",
            "",
            "| robots | pairs | rows | QP robots | sparse ms (max) | dense ms | dense / sparse | "
            "max command difference |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in self.rows:
            if r["dense"] == "run":
                dense = (f"{r['dense_ms']:.2f} ({r['dense_steps']} steps) | "
                         f"{r['dense_ms'] / r['sparse_ms']:.1f}x | "
                         f"{r['max_command_difference']:.1e}")  # fmt: skip
            else:
                dense = f"skipped: {r['dense']} | - | -"
            lines.append(
                f"| {r['robots']} | {r['pairs']:.0f} | {r['rows']:.0f} | {r['qp_robots']:.0f} | "
                f"{r['sparse_ms']:.2f} ({r['sparse_max_ms']:.2f}) | {dense} |"
            )
        w = self.world
        if w:
            ok = "within" if w["share"] <= 0.20 else "above"
            lines += [
                "",
                f"Simulator, `grid_scenario({w['robots']}, spacing={w['spacing']:g})`, "
                f"{w['steps']} interleaved steps after {w['warmup']}"
                f"{' (gc frozen)' if w['freeze_gc'] else ''}: median `World.step()` "
                f"{w['cbf_median_ms']:.2f} ms with the CBF filter, {w['none_median_ms']:.2f} ms "
                f"without avoidance, {w['python_median_ms']:.2f} ms with a pass-through "
                f"avoidance (means {w['cbf_mean_ms']:.2f} / {w['none_mean_ms']:.2f} / "
                f"{w['python_mean_ms']:.2f} ms, perimeter refits every fifth step included): "
                f"the filter's share of the step is **{100 * w['share']:.1f} %** of the median "
                f"({ok} the 20 % target; {100 * w['share_of_mean']:.1f} % of the mean). The "
                f"filter's own call: median {w['filter_median_ms']:.2f} ms "
                f"({100 * w['own_share']:.1f} % of the median CBF step), mean "
                f"{w['filter_mean_ms']:.2f} ms ({100 * w['own_share_of_mean']:.1f} % of the mean "
                f"CBF step); the pass-through avoidance (the Python step an avoidance that is "
                f"not built in needs) adds {100 * w['python_share']:.1f} % to the median step "
                "without avoidance. "
                f"Counters: {w['stats']}.",
            ]
        return "\n".join(lines) + "\n"


def _dense_team(n: int, seed: int, lookahead: float) -> tuple[NDArray, NDArray]:
    """Poses and goals of a dense random team (as ``analysis/bench_cbf.py``)."""
    rng = np.random.default_rng(seed)
    k = math.ceil(math.sqrt(n))
    grid = np.mgrid[0:k, 0:k].reshape(2, -1).T[:n].astype(float)
    pts = grid + rng.uniform(-0.15, 0.15, (n, 2))
    theta = rng.uniform(-math.pi, math.pi, n)
    xy = pts - lookahead * np.column_stack((np.cos(theta), np.sin(theta)))
    return np.column_stack((xy, theta)), 2.0 * xy.mean(axis=0) - xy


def _go_to_goal(poses: NDArray, goals: NDArray, robot: Any) -> NDArray:
    from ..navigation.robot import wrap_angle

    d = goals - poses[:, :2]
    err = wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - poses[:, 2])
    v = np.minimum(robot.v_max, np.hypot(d[:, 0], d[:, 1])) * np.maximum(np.cos(err), 0.0)
    return np.column_stack(robot.saturate(v, 2.0 * err))


class _TimedFilter:
    """A CBF filter whose ``adjust`` is timed (a CollisionAvoidance for the World)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.times: list[float] = []

    def reset(self) -> None:
        self.inner.reset()
        self.times.clear()

    def adjust(self, *args: Any) -> Any:
        t = time.perf_counter()
        out = self.inner.adjust(*args)
        self.times.append(time.perf_counter() - t)
        return out


class _PassThrough:
    """A CollisionAvoidance that keeps the commands: the World's Python step, no filter."""

    def adjust(self, poses: Any, commands: Any, goals: Any, parked: Any, dt: float) -> Any:
        return commands


def run_filter_cost(
    *,
    sizes: Iterable[int] = (16, 256, 1024),
    steps: int = 20,
    seed: int = 0,
    world_robots: int | None = 1024,
    world_steps: int = 200,
    warmup: int = 20,
    spacing: float = 6.0,
    dense_memory_gb: float = 2.0,
    dense_budget_s: float = 30.0,
    freeze_gc: bool = False,
) -> FilterCost:
    """The CBF filter's cost per step, sparse against dense, and its share of a World step.

    **Filter.** As ``analysis/bench_cbf.py``: ``R`` robots on a jittered 1 m grid, random
    headings, each driving at full speed to the point opposite the team's centre; the team
    is stepped ``steps`` times through the sparse filter, and the dense baseline
    (``dense=True``) is timed on the same inputs where its constraint matrix fits in
    ``dense_memory_gb`` and while a size stays within ``dense_budget_s`` (a larger size is
    skipped once a smaller one exceeded it); skipped sizes say why.

    **Simulator.** ``grid_scenario(world_robots, spacing=spacing)`` with the CBF filter,
    without avoidance and with a pass-through avoidance, stepped in turn (one step of each,
    rotating which goes first, ``world_steps`` times, after ``warmup`` untimed steps each),
    medians of the wall times of ``World.step()``.

    Parameters
    ----------
    sizes : iterable of int
        Team sizes (>= 2) of the filter timing.
    steps : int
        Filter steps per size (>= 1).
    seed : int
        Seed of the random teams.
    world_robots : int or None
        Team size of the simulator timing (None: skipped).
    world_steps, warmup : int
        Timed and untimed simulator steps.
    spacing : float
        Grid spacing (m) of the simulator scene (6 m: some robots meet on their way).
    dense_memory_gb, dense_budget_s : float
        Limits of the dense baseline.
    freeze_gc : bool
        Diagnosis: :func:`gc.freeze` the objects alive once the worlds are built, during
        the simulator timing (unfrozen after), so that the cyclic garbage collector's
        pauses, which the filter's allocations trigger more often, do not scan the worlds
        (default False: the steps as a user gets them).

    Returns
    -------
    FilterCost

    Raises
    ------
    InputError
        On a bad argument.

    Examples
    --------
    >>> from perimctl.figures.ctrl_avoidance import run_filter_cost
    >>> cost = run_filter_cost(sizes=(9,), steps=2, world_robots=None)
    >>> cost.rows[0]["robots"], cost.rows[0]["dense"]
    (9, 'run')
    >>> run_filter_cost(sizes=(1,))
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: sizes: must be an integer in 2..100000, got 1
    """
    from ..navigation.cbf import CBFConfig, CBFSafetyFilter, cbf_filter
    from ..navigation.robot import RobotParams, unicycle_step

    if isinstance(sizes, str | bytes) or not isinstance(sizes, Iterable):
        raise InputError("sizes", f"must be team sizes (integers), got {sizes!r}")
    ns = sorted({_int_in("sizes", n, 2, 100_000) for n in sizes})
    if not ns:
        raise InputError("sizes", "must name at least one team size")
    steps = _int_in("steps", steps, 1, 100_000)
    seed = _int_in("seed", seed, 0, 2**63 - 1)
    if world_robots is not None:
        world_robots = _int_in("world_robots", world_robots, 2, 100_000)
    world_steps = _int_in("world_steps", world_steps, 1, 100_000)
    warmup = _int_in("warmup", warmup, 0, 100_000)
    spacing = _positive_number("spacing", spacing)
    if not isinstance(freeze_gc, bool):
        raise InputError("freeze_gc", f"must be True or False, got {freeze_gc!r}")
    mem = _positive_number("dense_memory_gb", dense_memory_gb)
    budget = _positive_number("dense_budget_s", dense_budget_s)
    robot, cfg = RobotParams(), CBFConfig()
    t_start = time.perf_counter()
    p, g = _dense_team(9, seed, cfg.lookahead)  # (imports, first solver call: untimed)
    cbf_filter(p, _go_to_goal(p, g, robot), robot=robot, config=cfg, dt=DT, dense=True)
    rows: list[dict[str, Any]] = []
    dense_ok = True
    for n in ns:
        poses, goals = _dense_team(n, seed + n, cfg.lookahead)
        cbf_filter(poses, _go_to_goal(poses, goals, robot), robot=robot, config=cfg, dt=DT)
        inputs, times, pairs, nrows, qp = [], [], [], [], []
        for _ in range(steps):
            u = _go_to_goal(poses, goals, robot)
            inputs.append((poses, u))
            t = time.perf_counter()
            out = cbf_filter(poses, u, robot=robot, config=cfg, dt=DT)
            times.append(time.perf_counter() - t)
            pairs.append(len(out.pairs))
            nrows.append(out.rows)
            qp.append(out.qp_robots)
            poses = unicycle_step(poses, out.commands[:, 0], out.commands[:, 1], DT)
        row: dict[str, Any] = {
            "robots": n, "pairs": float(np.mean(pairs)), "rows": float(np.mean(nrows)),
            "qp_robots": float(np.mean(qp)), "sparse_ms": 1e3 * float(np.median(times)),
            "sparse_max_ms": 1e3 * float(np.max(times)), "dense_ms": None, "dense_steps": 0,
            "max_command_difference": None,
        }  # fmt: skip
        gbytes = n * (n - 1) / 2 * 2 * n * 8 / 1e9  # the dense constraint matrix
        if not dense_ok:
            row["dense"] = f"a smaller size exceeded the {budget:g} s budget"
        elif gbytes > mem:
            row["dense"] = f"its constraint matrix needs {gbytes:.1f} GB (> {mem:g} GB)"
        else:
            d_times, diff = [], 0.0
            start = time.perf_counter()
            for (pp, u), _ in zip(inputs, times, strict=True):
                a = cbf_filter(pp, u, robot=robot, config=cfg, dt=DT)
                t = time.perf_counter()
                b = cbf_filter(pp, u, robot=robot, config=cfg, dt=DT, dense=True)
                d_times.append(time.perf_counter() - t)
                diff = max(diff, float(np.abs(a.commands - b.commands).max()))
                if time.perf_counter() - start > budget:
                    break
            row.update(
                dense="run", dense_ms=1e3 * float(np.median(d_times)), dense_steps=len(d_times),
                max_command_difference=diff,
            )  # fmt: skip
            if np.median(d_times) * steps > budget:
                dense_ok = False
        rows.append(row)
    world: dict[str, Any] = {}
    if world_robots is not None:
        from ..sim.scenario import grid_scenario
        from ..sim.world import World

        dur = (warmup + world_steps + 10) * DT
        timer = _TimedFilter(CBFSafetyFilter(cfg, robot))
        scene = grid_scenario(world_robots, duration=dur, spacing=spacing)
        worlds = {
            "cbf": World.from_scenario(scene, avoidance=timer),
            "none": World.from_scenario(scene, avoidance=None),
            "python": World.from_scenario(scene, avoidance=_PassThrough()),
        }
        for w in worlds.values():
            w.reset()
            for _ in range(warmup):
                w.step()
        first = len(timer.times)
        ts: dict[str, list[float]] = {name: [] for name in worlds}
        names = list(worlds)
        if freeze_gc:
            gc.freeze()
        try:
            for k in range(world_steps):  # interleaved, rotating which goes first
                for name in names[k % 3 :] + names[: k % 3]:
                    t = time.perf_counter()
                    worlds[name].step()
                    ts[name].append(time.perf_counter() - t)
        finally:
            if freeze_gc:
                gc.unfreeze()
        own = timer.times[first:]
        st = timer.inner.stats
        med = {k: float(np.median(v)) for k, v in ts.items()}
        world = {
            "robots": world_robots, "spacing": spacing, "steps": world_steps, "warmup": warmup,
            "freeze_gc": bool(freeze_gc),
            **{f"{k}_median_ms": 1e3 * med[k] for k in worlds},
            **{f"{k}_mean_ms": 1e3 * float(np.mean(ts[k])) for k in worlds},
            "filter_median_ms": 1e3 * float(np.median(own)),
            "filter_mean_ms": 1e3 * float(np.mean(own)),
            "share": 1.0 - med["none"] / med["cbf"],
            "share_of_mean": 1.0 - float(np.mean(ts["none"]) / np.mean(ts["cbf"])),
            "own_share": float(np.median(own)) / med["cbf"],
            "own_share_of_mean": float(np.mean(own) / np.mean(ts["cbf"])),
            "python_share": 1.0 - med["none"] / med["python"],
            "stats": {"steps": st.steps, "solved": st.solved, "direct": st.direct,
                      "infeasible": st.infeasible, "fallbacks": st.fallbacks},
        }  # fmt: skip
    return FilterCost(
        rows=tuple(rows), world=world, steps=steps, seed=seed,
        wall_time=time.perf_counter() - t_start,
    )  # fmt: skip
