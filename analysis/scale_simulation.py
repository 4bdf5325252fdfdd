"""Scaling of the simulator with the team size: World construction and time per step.

For each team size R (default 4, 16, 64, 256, 1024, 4096) the scene is
``pc.grid_scenario(R)`` (round(0.75 R) dynamic perimeters on a 10 m grid; 4 robots: the
same generator, not ``dynamic_demo``), as in ``bench_simulation.py``. Measured, in one
process per size so that no case inherits another's caches:

* ``build``: ``pc.World.from_scenario(scenario)`` (initial fits reused, allocation, exit points, the
  polynomial forms), wall clock and process CPU time;
* ``step``: ``World.run`` over ``--duration`` simulated seconds after an untimed warm-up
  of one simulated second (kernels loaded), per step, wall and CPU;
* the number of events and exit-point swaps of the timed run.

The exponent ``b`` of ``time = a R^b`` is fitted by least squares on log-log axes over the
sizes from 16 on (CPU time: on a shared machine the wall clock mostly measures the other
processes). The figure (``--figure``) shows both costs against R with the fits.

OpenBLAS and numba are limited to one thread (unless already set), so CPU time is the
work of the simulation alone.

Usage::

    .venv/bin/python analysis/scale_simulation.py [--cases 4,16,64,256,1024,4096]
        [--duration 10] [--json OUT.json] [--figure analysis/figures/scaling.png]
        [--from-json OUT.json]   # only redraw the figure
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def measure(n_robots: int, duration: float) -> dict:
    """One size, in this process."""
    import perimctl as pc

    sc = pc.grid_scenario(n_robots, duration=duration)
    t0, c0 = time.perf_counter(), time.process_time()
    world = pc.World.from_scenario(sc)
    build_wall, build_cpu = time.perf_counter() - t0, time.process_time() - c0
    world.run(duration=1.0)  # warm-up: every kernel loaded
    t0, c0 = time.perf_counter(), time.process_time()
    res = world.run(duration=duration)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = len(res.time) - 1
    return {
        "robots": n_robots,
        "perimeters": len(sc.perimeters),
        "build_wall_s": build_wall,
        "build_cpu_s": build_cpu,
        "simulated_s": res.duration,
        "steps": steps,
        "step_wall_s": wall / steps,
        "step_cpu_s": cpu / steps,
        "realtime_factor_wall": res.duration / wall,
        "realtime_factor_cpu": res.duration / cpu,
        "events": len(res.events),
        "swaps": len(res.swaps),
    }


def fit(sizes: list[int], values: list[float], *, from_size: int = 16) -> tuple[float, float]:
    """``(a, b)`` of ``value = a size^b`` (least squares in log-log, sizes >= from_size)."""
    x = np.array([s for s in sizes if s >= from_size], dtype=float)
    y = np.array([v for s, v in zip(sizes, values, strict=True) if s >= from_size])
    if x.size < 2:
        return float("nan"), float("nan")
    b, log_a = np.polyfit(np.log(x), np.log(y), 1)
    return float(np.exp(log_a)), float(b)


def figure(cases: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from perimctl._io import atomic_path

    sizes = [c["robots"] for c in cases]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, title in (
        (axes[0], "build", "World construction"),
        (axes[1], "step", "time per step (dt = 0.05 s)"),
    ):
        for kind, style in (("cpu", "o-"), ("wall", "s--")):
            vals = [c[f"{key}_{kind}_s"] for c in cases]
            a, b = fit(sizes, vals)
            ax.loglog(sizes, vals, style, label=f"{kind}: fitted exponent {b:.2f}")
            if np.isfinite(b):
                xs = np.array([max(16, min(sizes)), max(sizes)], dtype=float)
                ax.loglog(xs, a * xs**b, ":", color=ax.lines[-1].get_color(), lw=1)
        if key == "step":
            ax.axhline(0.05 / 10, color="0.5", lw=0.8, label="10x real time")
        ax.set_xlabel("robots R (perimeters 0.75 R)")
        ax.set_ylabel("s")
        ax.set_title(title)
        ax.legend(fontsize=8)
        ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="4,16,64,256,1024,4096")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated s per case")
    ap.add_argument("--json", help="write the measurements here")
    ap.add_argument("--figure", help="draw the scaling figure here (PNG)")
    ap.add_argument("--from-json", help="redraw the figure from earlier measurements")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)  # (the per-size subprocess)
    args = ap.parse_args(argv)
    if args.one is not None:
        print(json.dumps(measure(args.one, args.duration)))
        return 0
    if args.from_json:
        cases = json.loads(Path(args.from_json).read_text())["cases"]
    else:
        cases = []
        print(
            f"{'robots':>6} {'perims':>6} {'build cpu':>9} {'build wall':>10} {'step cpu ms':>11}"
            f" {'step wall ms':>12} {'x real cpu':>10} {'x real wall':>11}"
        )
        for n in [int(s) for s in args.cases.split(",") if s.strip()]:
            out = subprocess.run(
                [sys.executable, __file__, "--one", str(n), "--duration", str(args.duration)],
                check=True, capture_output=True, text=True,
            )  # fmt: skip
            c = json.loads(out.stdout.strip().splitlines()[-1])
            cases.append(c)
            print(
                f"{c['robots']:6d} {c['perimeters']:6d} {c['build_cpu_s']:9.2f} "
                f"{c['build_wall_s']:10.2f} {1e3 * c['step_cpu_s']:11.2f} "
                f"{1e3 * c['step_wall_s']:12.2f} {c['realtime_factor_cpu']:10.1f} "
                f"{c['realtime_factor_wall']:11.1f}",
                flush=True,
            )
    sizes = [c["robots"] for c in cases]
    for key in ("build_cpu_s", "step_cpu_s", "build_wall_s", "step_wall_s"):
        _, b = fit(sizes, [c[key] for c in cases])
        print(f"fitted exponent of {key} (R >= 16): {b:.2f}")
    if args.json:
        from perimctl._io import atomic_write_text

        atomic_write_text(Path(args.json), json.dumps({"cases": cases}, indent=1) + "\n")
    if args.figure:
        figure(cases, Path(args.figure))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
