"""The CBF safety filter's cost per step: sparse (neighbour pairs) against the dense baseline,
and its share of a simulator step at 1024 robots.

**Dense random teams.** ``R`` robots whose look-ahead points sit on a jittered square grid
1 m apart (jitter +-0.15 m, so the closest are 0.7 m apart, beyond the safe distance 0.62 m
of the defaults: one robot a square metre), random headings, each driving at full speed to
the point opposite the team's centre (a plain go-to-goal law): everybody crosses the crowd.
The team is stepped ``--steps`` times through :func:`perimctl.navigation.cbf.cbf_filter`
(sparse); on the same inputs the script times the filter with a warm start (the previous
step's commands) and the dense baseline (``dense=True``: a row for every pair, dense
matrices, the same OSQP settings), and checks that both give the same commands. The dense
baseline runs only where its constraint matrix fits in ``--dense-memory`` GB and while a
case stays within ``--dense-budget`` s (the steps timed are reported).

**Simulator.** ``pc.grid_scenario(1024, spacing=...)`` (``--world-spacings``: the default
10 m grid, where robots seldom come near each other, and a 6 m grid, where some meet on
their way), stepped with the thesis's avoidance, without avoidance and with the CBF filter
(a :class:`CBFSafetyFilter` given to the :class:`perimctl.World` as its collision
avoidance, its ``adjust`` timed inside the step):
median and mean wall time of ``World.step()`` after ``--warmup`` steps, and the filter's
share. Times are medians over steps (one call each; the first call of a case, which
compiles and imports, is not timed).

**Interleaved** (``--interleaved``): the same team cases and the simulator share measured
by :func:`perimctl.figures.ctrl_avoidance.run_filter_cost` instead: ``World.step()`` with the
CBF filter and without avoidance are timed *in turn* (one step of each, alternating which
goes first), so that a load change on the shared machine hits both alike, and the share is
``1 - median(none) / median(cbf)``: what the filter adds to a step, including the Python
step a non-built-in avoidance needs (the filter's own call is reported beside it), and a
third world with a pass-through avoidance times that Python step alone. ``--freeze-gc``
(diagnosis) freezes the objects of the built worlds during the timing (:func:`gc.freeze`).

Usage::

    .venv/bin/python analysis/bench_cbf.py [--cases 16,256,1024] [--steps 20]
        [--world-steps 200] [--json] [--interleaved [--freeze-gc]]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import math
import sys
import time
from typing import Any

import numpy as np

import perimctl as pc
from perimctl.navigation.cbf import CBFConfig, CBFSafetyFilter, cbf_filter

ROBOT = pc.RobotParams()
DT = 0.05


def dense_team(n: int, seed: int, cfg: CBFConfig) -> tuple[np.ndarray, np.ndarray]:
    """Poses (R, 3) and goals (R, 2) of a dense random team (see the module docstring)."""
    rng = np.random.default_rng(seed)
    k = math.ceil(math.sqrt(n))
    grid = np.mgrid[0:k, 0:k].reshape(2, -1).T[:n].astype(float)
    pts = grid + rng.uniform(-0.15, 0.15, (n, 2))
    theta = rng.uniform(-math.pi, math.pi, n)
    xy = pts - cfg.lookahead * np.column_stack((np.cos(theta), np.sin(theta)))
    goals = 2.0 * xy.mean(axis=0) - xy
    return np.column_stack((xy, theta)), goals


def go_to_goal(poses: np.ndarray, goals: np.ndarray) -> np.ndarray:
    d = goals - poses[:, :2]
    rho = np.hypot(d[:, 0], d[:, 1])
    err = pc.wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - poses[:, 2])
    v = np.minimum(ROBOT.v_max, rho) * np.maximum(np.cos(err), 0.0)
    return np.column_stack(ROBOT.saturate(v, 2.0 * err))


def timed(fn: Any) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def team_case(n: int, steps: int, cfg: CBFConfig, dense_ok: bool, budget: float) -> dict:
    """Roll a dense team out with the sparse filter; time warm-start and dense on its inputs."""
    poses, goals = dense_team(n, n, cfg)
    cbf_filter(poses, go_to_goal(poses, goals), robot=ROBOT, config=cfg, dt=DT)  # (warm-up)
    inputs, sparse_t, warm_t, its, warm_its = [], [], [], [], []
    pairs, rows, qp, fallback, statuses = [], [], [], 0, {}
    prev = None
    for _ in range(steps):
        u = go_to_goal(poses, goals)
        inputs.append((poses, u))
        out, t = timed(lambda p=poses, u=u: cbf_filter(p, u, robot=ROBOT, config=cfg, dt=DT))
        sparse_t.append(t)
        its.append(out.iterations)
        pairs.append(len(out.pairs))
        rows.append(out.rows)
        qp.append(out.qp_robots)
        fallback += int(out.fallback.any())
        statuses[out.status] = statuses.get(out.status, 0) + 1
        w_out, t = timed(
            lambda p=poses, u=u, prev=prev: cbf_filter(
                p, u, robot=ROBOT, config=cfg, dt=DT, warm_start=prev
            )
        )
        warm_t.append(t)
        warm_its.append(w_out.iterations)
        prev = out.commands
        poses = pc.unicycle_step(poses, out.commands[:, 0], out.commands[:, 1], DT)
    res: dict[str, Any] = {
        "robots": n,
        "pairs": float(np.mean(pairs)),
        "rows": float(np.mean(rows)),
        "qp_robots": float(np.mean(qp)),
        "iterations": float(np.median(its)),
        "statuses": statuses,
        "fallback_steps": fallback,
        "sparse_ms": 1e3 * float(np.median(sparse_t)),
        "sparse_max_ms": 1e3 * float(np.max(sparse_t)),
        "warm_ms": 1e3 * float(np.median(warm_t)),
        "warm_iterations": float(np.median(warm_its)),
    }
    gbytes = n * (n - 1) / 2 * 2 * n * 8 / 1e9  # the dense constraint matrix
    res["dense_matrix_gb"] = gbytes
    if not dense_ok:
        res["dense"] = f"not run (a smaller case exceeded the {budget:g} s budget)"
        return res
    if gbytes > BENCH_LIMITS["dense_memory"]:
        res["dense"] = f"not run (its constraint matrix needs {gbytes:.1f} GB)"
        return res
    dense_t, diff, dense_its = [], 0.0, []
    start = time.perf_counter()
    for p, u in inputs:
        a = cbf_filter(p, u, robot=ROBOT, config=cfg, dt=DT)
        b, t = timed(lambda p=p, u=u: cbf_filter(p, u, robot=ROBOT, config=cfg, dt=DT, dense=True))
        dense_t.append(t)
        dense_its.append(b.iterations)
        diff = max(diff, float(np.abs(a.commands - b.commands).max()))
        if time.perf_counter() - start > budget:
            break
    res.update(
        dense_ms=1e3 * float(np.median(dense_t)),
        dense_steps=len(dense_t),
        dense_iterations=float(np.median(dense_its)),
        dense_over_sparse=float(np.median(dense_t) / np.median(sparse_t[: len(dense_t)])),
        max_command_difference=diff,
        dense="run",
    )
    return res


class TimedFilter:
    """A CBFSafetyFilter whose ``adjust`` is timed (a CollisionAvoidance for the World)."""

    def __init__(self, inner: CBFSafetyFilter) -> None:
        self.inner = inner
        self.times: list[float] = []

    def reset(self) -> None:
        self.inner.reset()
        self.times.clear()

    def adjust(self, *args: Any) -> np.ndarray:
        out, t = timed(lambda: self.inner.adjust(*args))
        self.times.append(t)
        return out


def world_case(n: int, spacing: float, warmup: int, steps: int, cfg: CBFConfig) -> dict:
    """Median and mean ``World.step()`` with each avoidance, and the filter's share."""
    duration = (warmup + steps + 10) * DT
    res: dict[str, Any] = {"robots": n, "spacing": spacing, "warmup_steps": warmup}
    res["steps"] = steps
    timer = TimedFilter(CBFSafetyFilter(cfg, ROBOT))
    for name, kw in (("thesis", {}), ("none", {"avoidance": None}), ("cbf", {"avoidance": timer})):
        world = pc.World.from_scenario(
            pc.grid_scenario(n, duration=duration, spacing=spacing), **kw
        )
        world.reset()
        for _ in range(warmup):
            world.step()
        first = len(timer.times)
        ts = [timed(world.step)[1] for _ in range(steps)]
        res[f"step_{name}_median_ms"] = 1e3 * float(np.median(ts))
        res[f"step_{name}_mean_ms"] = 1e3 * float(np.mean(ts))
        if name == "cbf":
            ft = timer.times[first:]
            res["filter_median_ms"] = 1e3 * float(np.median(ft))
            res["filter_mean_ms"] = 1e3 * float(np.mean(ft))
            res["filter_share_of_median_step"] = float(np.median(ft) / np.median(ts))
            res["filter_share_of_mean_step"] = float(np.mean(ft) / np.mean(ts))
            stats = timer.inner.stats
            res["filter_stats"] = {
                "steps": stats.steps, "solved": stats.solved, "direct": stats.direct,
                "infeasible": stats.infeasible, "fallbacks": stats.fallbacks,
                "min_barrier": stats.min_barrier,
            }  # fmt: skip
    return res


BENCH_LIMITS = {"dense_memory": 2.0}


def interleaved(args: argparse.Namespace, cases: list[int], spacings: list[float], out: int) -> int:
    """``--interleaved``: :func:`perimctl.figures.ctrl_avoidance.run_filter_cost`."""
    from perimctl.figures.ctrl_avoidance import run_filter_cost

    costs = [
        run_filter_cost(
            sizes=cases,
            steps=args.steps,
            world_robots=args.world_robots,
            world_steps=args.world_steps,
            warmup=args.warmup,
            spacing=sp,
            dense_memory_gb=args.dense_memory,
            dense_budget_s=args.dense_budget,
            freeze_gc=args.freeze_gc,
        )
        for sp in spacings
    ]
    if args.json:
        sys.stdout.flush()
        os.dup2(out, 1)
        doc = {"teams": list(costs[0].rows), "worlds": [c.world for c in costs]}
        print(json.dumps(doc, indent=1))
        return 0
    print(costs[0].markdown())
    for c in costs[1:]:
        print(c.markdown().rsplit("\n\n", 1)[-1])  # (the simulator paragraph)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="16,256,1024")
    ap.add_argument("--steps", type=int, default=20, help="filter steps per team case")
    ap.add_argument("--dense-budget", type=float, default=30.0, help="s per dense case")
    ap.add_argument("--dense-memory", type=float, default=2.0, help="GB for the dense matrix")
    ap.add_argument("--world-robots", type=int, default=1024)
    ap.add_argument("--world-spacings", default="10,6", help="grid spacings (m) of the scenes")
    ap.add_argument("--warmup", type=int, default=20, help="World steps before timing")
    ap.add_argument("--world-steps", type=int, default=200)
    ap.add_argument("--json", action="store_true", help="print one JSON document instead")
    ap.add_argument(
        "--interleaved", action="store_true",
        help="time with perimctl.figures.ctrl_avoidance.run_filter_cost (interleaved steps)",
    )  # fmt: skip
    ap.add_argument(
        "--freeze-gc", action="store_true",
        help="with --interleaved: gc.freeze() the worlds during the timing (diagnosis)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    cases = [int(c) for c in args.cases.split(",")]
    if any(c < 2 for c in cases) or args.steps < 1 or args.world_steps < 1:
        ap.error("--cases must be >= 2 robots, --steps and --world-steps >= 1")
    BENCH_LIMITS["dense_memory"] = args.dense_memory
    real_stdout = -1
    if args.json:  # OSQP's C code prints notes on stdout: keep them off the JSON document
        sys.stdout.flush()
        real_stdout = os.dup(1)
        os.dup2(2, 1)
    cfg = CBFConfig()
    spacings = [float(x) for x in args.world_spacings.split(",")]
    if args.interleaved:
        return interleaved(args, cases, spacings, real_stdout)
    # (imports and first solver call out of the timings)
    p, g = dense_team(9, 0, cfg)
    cbf_filter(p, go_to_goal(p, g), robot=ROBOT, config=cfg, dt=DT, dense=True)
    teams = []
    dense_ok = True
    for n in sorted(cases):
        r = team_case(n, args.steps, cfg, dense_ok, args.dense_budget)
        if r["dense"] == "run" and r["dense_ms"] * 1e-3 * args.steps > args.dense_budget:
            dense_ok = False
        teams.append(r)
    worlds = [
        world_case(args.world_robots, sp, args.warmup, args.world_steps, cfg) for sp in spacings
    ]
    big = next((t for t in teams if t["robots"] == args.world_robots), None)
    for world in worlds:
        if big is not None:
            world["dense_team_filter_over_cbf_median_step"] = (
                big["sparse_ms"] / world["step_cbf_median_ms"]
            )
    if args.json:
        sys.stdout.flush()
        os.dup2(real_stdout, 1)
        doc = {"config": repr(cfg), "dt": DT, "teams": teams, "worlds": worlds}
        print(json.dumps(doc, indent=1))
        return 0
    print(f"dense random teams (1 robot/m^2, all crossing), {args.steps} steps, dt = {DT} s, "
          f"{cfg!r}")  # fmt: skip
    print("robots   pairs    rows  QP rob  iters  sparse ms (max)   warm ms (iters)   "
          "dense ms  dense/sparse  max |du|   fallback steps")  # fmt: skip
    for t in teams:
        dense = (f"{t['dense_ms']:9.2f}  {t['dense_over_sparse']:11.1f}x  "
                 f"{t['max_command_difference']:8.1e}" if t["dense"] == "run"
                 else f"{t['dense']}")  # fmt: skip
        print(f"{t['robots']:6d}  {t['pairs']:6.0f}  {t['rows']:6.0f}  {t['qp_robots']:6.0f}  "
              f"{t['iterations']:5.0f}  {t['sparse_ms']:7.2f} ({t['sparse_max_ms']:6.2f})  "
              f"{t['warm_ms']:7.2f} ({t['warm_iterations']:4.0f})    {dense}  "
              f"{t['fallback_steps']:3d}")  # fmt: skip
    for w in worlds:
        print(
            f"\nsimulator: grid_scenario({w['robots']}, spacing={w['spacing']:g}), "
            f"{w['steps']} steps after {w['warmup_steps']}"
        )
        print("avoidance      step median ms  step mean ms")
        for name in ("none", "thesis", "cbf"):
            med, mean = w[f"step_{name}_median_ms"], w[f"step_{name}_mean_ms"]
            print(f"{name:12s}  {med:14.3f}  {mean:12.3f}")
        share_med = 100 * w["filter_share_of_median_step"]
        share_mean = 100 * w["filter_share_of_mean_step"]
        print(f"CBF filter in the step: median {w['filter_median_ms']:.3f} ms, mean "
              f"{w['filter_mean_ms']:.3f} ms = {share_med:.1f} % of the median step, "
              f"{share_mean:.1f} % of the mean step")  # fmt: skip
        print(f"  filter counters: {w['filter_stats']}")
        if "dense_team_filter_over_cbf_median_step" in w:
            ratio = w["dense_team_filter_over_cbf_median_step"]
            print(f"  (the sparse filter on the dense {w['robots']}-robot team above costs "
                  f"{ratio:.1f} x this median step)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
