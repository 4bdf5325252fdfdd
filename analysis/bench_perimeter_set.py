"""Benchmark of the perimeter side of a simulation step (against its speed targets).

Two scenes, built like :class:`perimctl.World` builds its perimeter set (the scenario's
``initial_perimeters`` and ``build_motion`` of each perimeter's motion spec):

* ``dynamic_demo``: 3 moving perimeters (rough circle n=60 random walk, circle n=40 noise,
  ellipse n=48 radial; degree 20, 1000 calculated samples);
* ``grid192``: the 192 perimeters of :func:`perimctl.grid_scenario` for 256 robots;
* ``grid768``: its 768 perimeters for 1024 robots (``--swarm``).

Numbers (milliseconds; the process is warm, the set is advanced ``--warmup`` updates
before timing; the median over ``--updates`` timed updates counts):

* ``step_ms``: one :meth:`PerimeterSet.step` of the update interval (0.25 s);
* ``batch_ms``: :meth:`SplineTables.batch` of the set's perimeters after that update
  (the World's rebuild of the evaluation table of the changed curves; the unchanged ones
  are cached);
* ``update_ms``: the two together (targets: 0.25 ms for ``dynamic_demo``, 8 ms for
  ``grid192``);
* ``init_ms``: constructing the :class:`PerimeterSet` from the fitted initial perimeters
  (validation; target 30 ms for ``grid192``), best of 3, once they have been validated
  before (their simplicity and polygons cached, as for a second ``World.run``);
* ``init_fresh_ms``: the same from freshly fitted perimeters whose calculated samples
  are evaluated but nothing else (the simplicity test and the polygons of the
  containment test are timed), best of 3;
* ``copy_ms``: :meth:`PerimeterSet.copy` of the initial set (what ``World.run`` may use
  instead of re-validating), best of 3, when the method exists;
* ``displace_ms``: the motion step's displacements of the moving perimeters, batched as a
  step makes them (the draws in one compiled call, each model kind's arithmetic in
  another), and ``displace_each_ms``: the same displacements by one ``displace`` call per
  perimeter (NumPy's draws one model at a time, the same numbers), the baseline measured in
  the same run; best of 5.

``--refit-threads`` sets :attr:`PerimeterSet.refit_threads` (default: automatic, threaded
from 32 moving perimeters; ``1``: serial). The results do not depend on it, the time does:
threads help on an idle machine and cost time when other processes keep the cores busy.

OpenBLAS threads are limited to one (``OPENBLAS_NUM_THREADS=1`` unless already set)
before numpy is imported, as in ``bench_simulation.py``.

Usage::

    .venv/bin/python analysis/bench_perimeter_set.py [--json] [--updates N] [--warmup N]
        [--refit-threads K] [--swarm]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import math
import statistics
import time

import numpy as np
from timing import best_of

import perimctl as pc
from perimctl.perimeter.fasteval import SplineTables
from perimctl.perimeter.motion import _displace_all
from perimctl.sim.scenario import build_motion


def _make_set(sc: pc.Scenario, perimeters=None, refit_threads=None) -> pc.PerimeterSet:
    motions = {}
    for p in sc.perimeters:
        m = build_motion(p.motion, source=sc.source, key="motion")
        if m is not None:
            motions[p.name] = m
    return pc.PerimeterSet(
        sc.initial_perimeters if perimeters is None else perimeters,
        motions=motions,
        merge_distance=sc.perimeter.merge_distance,
        split_delta=sc.perimeter.split_delta,
        fov_area=sc.perimeter.fov_area,
        seed=sc.simulation.seed,
        **({} if refit_threads is None else {"refit_threads": refit_threads}),
    )


def measure(sc: pc.Scenario, *, updates: int, warmup: int, refit_threads=None) -> dict:
    """The numbers of the module docstring for one scenario."""
    sc.initial_perimeters  # noqa: B018  (fitting is not timed)
    _make_set(sc)  # numba kernels loaded, is_simple and polygons cached
    init = best_of(lambda: _make_set(sc))
    fresh = []
    for _ in range(3):  # validation of fresh fits (curves evaluated, nothing else cached)
        pers = [
            pc.Perimeter(p.samples, name=p.name, degree=p.degree, n_calculated=p.n_calculated)
            for p in sc.initial_perimeters
        ]
        for p in pers:
            p.calculated_samples  # noqa: B018
        t0 = time.perf_counter()
        _make_set(sc, pers)
        fresh.append(time.perf_counter() - t0)
    pset = _make_set(sc, refit_threads=refit_threads)
    copy = best_of(pset.copy) if hasattr(pset, "copy") else None
    dt = sc.perimeter.update_every(sc.simulation.dt) * sc.simulation.dt
    moving = [(pset.motions[n], p.samples) for n, p in pset.perimeters.items()
              if not pset.motions[n].is_static]  # fmt: skip
    models, rings = [m for m, _ in moving], [p for _, p in moving]
    rng = np.random.default_rng(0)
    displace = best_of(lambda: _displace_all(models, rings, 0.0, dt, rng), 5)
    each = best_of(lambda: [m.displace(p, 0.0, dt, rng) for m, p in moving], 5)
    tables = SplineTables()
    tables.batch(list(pset.perimeters.values()))
    steps, batches = [], []
    for k in range(warmup + updates):
        t0 = time.perf_counter()
        pset.step(dt)
        t1 = time.perf_counter()
        pers = list(pset.perimeters.values())
        tables.batch(pers)
        t2 = time.perf_counter()
        tables.prune(pers)
        if k >= warmup:
            steps.append(t1 - t0)
            batches.append(t2 - t1)
    tot = [a + b for a, b in zip(steps, batches, strict=True)]
    return {
        "scene": sc.name,
        "perimeters": len(sc.perimeters),
        "step_ms": 1e3 * statistics.median(steps),
        "batch_ms": 1e3 * statistics.median(batches),
        "update_ms": 1e3 * statistics.median(tot),
        "init_ms": 1e3 * init,
        "init_fresh_ms": 1e3 * min(fresh),
        "copy_ms": None if copy is None else 1e3 * copy,
        "displace_ms": 1e3 * displace,
        "displace_each_ms": 1e3 * each,
        "events": len(pset.events),
        "stats": pset.motion_stats.__dict__,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object as last line")
    ap.add_argument("--updates", type=int, default=40, help="timed updates (default 40)")
    ap.add_argument("--warmup", type=int, default=5, help="untimed updates first (default 5)")
    ap.add_argument(
        "--refit-threads", type=int, default=None, help="PerimeterSet refit_threads (default auto)"
    )
    ap.add_argument("--swarm", action="store_true", help="also the 768 perimeters of 1024 robots")
    args = ap.parse_args(argv)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    scenes = [
        pc.load_scenario("dynamic_demo"),
        pc.grid_scenario(256, duration=10.0),
        *([pc.grid_scenario(1024, duration=10.0)] if args.swarm else []),
    ]
    print(
        f"{'scene':>14} {'perims':>6} {'step ms':>8} {'batch ms':>8} {'update ms':>9} "
        f"{'init ms':>8} {'fresh ms':>8} {'copy ms':>8} {'disp ms':>8} {'each ms':>8}"
    )
    rows = []
    for sc in scenes:
        r = measure(sc, updates=args.updates, warmup=args.warmup, refit_threads=args.refit_threads)
        rows.append(r)
        cp = math.nan if r["copy_ms"] is None else r["copy_ms"]
        print(
            f"{r['scene']:>14} {r['perimeters']:6d} {r['step_ms']:8.3f} {r['batch_ms']:8.3f} "
            f"{r['update_ms']:9.3f} {r['init_ms']:8.2f} {r['init_fresh_ms']:8.2f} {cp:8.3f} "
            f"{r['displace_ms']:8.3f} {r['displace_each_ms']:8.3f}",
            flush=True,
        )
    if args.json:
        keys = (
            "scene",
            "perimeters",
            "step_ms",
            "batch_ms",
            "update_ms",
            "init_ms",
            "init_fresh_ms",
            "copy_ms",
            "displace_ms",
            "displace_each_ms",
        )
        print(json.dumps({"scenes": [{k: r[k] for k in keys} for r in rows]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
