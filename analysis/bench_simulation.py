"""Benchmark of the integrated simulator: steps per second and real-time factor vs team size.

Cases: 4, 16, 64 and 256 robots with perimeters in proportion (3 per 4 robots), all
perimeters dynamic (bounded random walk, smoothed noise, slow radial growth). The
4-robot case is the built-in ``dynamic_demo`` scenario (4 robots, 3 dynamic perimeters,
dt = 0.05 s); the others are :func:`perimctl.grid_scenario` scenes (the same ingredients
on a grid). Only
``World.run`` is timed (building the World -- fitting the initial perimeters, validating
the scenario, the initial allocation and the polynomial conversion of the initial curves
-- is not; it is printed as ``setup s``). ``cpu s`` is the process CPU time of the same
run: on a shared machine it varies less than the wall clock. Before the timed runs, one
untimed run of the same case loads every compiled kernel it uses (numba compiles them
on the first use in a fresh checkout and loads them from its on-disk cache, ~5-10 ms
each, on the first call in a process); it is reported as ``warm-up s``, so the timed
runs measure the simulation, not the compiler or the cache. Targets: 4 robots / 3 perimeters
>= 500x real time, 256 robots >= 10x; the swarm case 1024 robots / 768 perimeters >= 10x
with construction under 5 s (``--cases 1024``; 4096 robots / 3072 perimeters is measured
over 10 simulated seconds). ``analysis/scale_simulation.py`` fits how both costs grow.

``--transit hazard_aware`` runs every case with the hazard-aware transit planner
(:class:`perimctl.HazardAwareTransit`, scenario key ``navigation.transit``; paths planned
around the other perimeters and replanned as they move, allocation by path length)
instead of the thesis's straight-line transit (``straight``, default).

``--mode`` chooses what is timed: ``run`` (``World.run``, default), ``step`` (``reset()``,
one ``World.step()`` call per step, then ``result()``: the cost of driving the loop from
outside) or ``python`` (the tracking controller replaced by a Python object computing the
same law: the cost of a user's own part, which runs outside the compiled team kernel).

OpenBLAS threads are limited to one (``OPENBLAS_NUM_THREADS=1`` unless already set)
before numpy is imported: on this busy 2-core machine a threaded OpenBLAS makes the
tiny per-perimeter LU solves of the spline refit 40x slower or worse.

Usage::

    .venv/bin/python analysis/bench_simulation.py [--json] [--cases 4,16,64,256] [--repeats N]
        [--mode run|step|python] [--transit straight|hazard_aware]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import math
import time

import perimctl as pc

#: Simulated seconds per case (keeps the default cases well under two minutes; the swarm
#: cases 1024 and 4096 are run on request, ``--cases 1024,4096``).
DURATIONS = {4: 30.0, 16: 30.0, 64: 30.0, 256: 30.0, 1024: 30.0, 4096: 10.0}


class PythonLaw:
    """The thesis's tracking law as a user's own (Python) controller."""

    def __init__(self, schedule: pc.GainSchedule) -> None:
        self.inner = pc.TangentLinearController(schedule)

    def command(self, poses, references, dt):
        return self.inner.command(poses, references, dt)


def _stepped(world: pc.World) -> pc.SimulationResult:
    world.reset()
    for _ in range(round(world.duration / world.dt)):
        world.step()
    return world.result()


def run_case(
    n_robots: int, *, repeats: int = 1, mode: str = "run", transit: str = "straight"
) -> dict:
    """Time one case (best of ``repeats`` runs; wall clock, and CPU time alongside)."""
    duration = DURATIONS.get(n_robots, 5.0)
    if n_robots == 4:
        sc = pc.load_scenario("dynamic_demo").with_overrides(duration=duration)
    else:
        sc = pc.grid_scenario(n_robots, duration=duration)
    if transit != "straight":
        sc = sc.with_overrides(transit=transit)
    t0 = time.perf_counter()
    world = pc.World.from_scenario(sc)
    if mode == "python":
        world = pc.World(
            world.perimeters, world.team, controller=PythonLaw(world.schedule),
            transit=world.transit if transit != "straight" else None,
            allocation=world.allocation, tracker=world.tracker, dt=world.dt,
            duration=world.duration, update_interval=world.update_interval,
        )  # fmt: skip
    setup = time.perf_counter() - t0
    simulate = _stepped if mode == "step" else (lambda w: w.run())
    t0 = time.perf_counter()
    simulate(world)  # every kernel the case uses compiled / loaded
    warm = time.perf_counter() - t0
    wall = cpu = math.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = simulate(world)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    steps = len(res.time) - 1
    return {
        "robots": n_robots,
        "perimeters": len(sc.perimeters),
        "steps_per_second": steps / wall,
        "realtime_factor": res.duration / wall,
        "simulated_s": res.duration,
        "wall_s": wall,
        "cpu_s": cpu,
        "setup_s": setup,
        "warmup_s": warm,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object as last line")
    ap.add_argument("--cases", default="4,16,64,256", help="comma-separated team sizes")
    ap.add_argument(
        "--repeats", type=int, default=1, help="runs per case; the fastest counts (default 1)"
    )
    ap.add_argument("--mode", choices=("run", "step", "python"), default="run",
                    help="World.run, World.step() loop, or a user's Python controller")
    ap.add_argument("--transit", choices=("straight", "hazard_aware"), default="straight",
                    help="transit planner of every case (scenario key navigation.transit)")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.cases.split(",") if s.strip()]
    print(
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, mode {args.mode}, "
        f"transit {args.transit}"
    )
    print(
        f"{'robots':>6} {'perims':>6} {'sim s':>6} {'wall s':>7} {'cpu s':>7} {'steps/s':>9} "
        f"{'x real':>8} {'setup s':>8} {'warm-up s':>9}"
    )
    cases = []
    for n in sizes:
        c = run_case(n, repeats=max(1, args.repeats), mode=args.mode, transit=args.transit)
        cases.append(c)
        print(
            f"{c['robots']:6d} {c['perimeters']:6d} {c['simulated_s']:6.1f} {c['wall_s']:7.2f} "
            f"{c['cpu_s']:7.2f} {c['steps_per_second']:9.1f} {c['realtime_factor']:8.1f} "
            f"{c['setup_s']:8.2f} {c['warmup_s']:9.2f}",
            flush=True,
        )
    if args.json:
        keys = ("robots", "perimeters", "steps_per_second", "realtime_factor")
        print(json.dumps({"mode": args.mode, "transit": args.transit,
                          "cases": [{k: c[k] for k in keys} for c in cases]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
