"""The compiled floor of a swarm run: how fast the run could be if its Python cost nothing.

One ``World.run`` of :func:`perimctl.grid_scenario` (after an untimed warm-up run that
loads the compiled kernels), with a timer pair around every call of the two compiled
parts that any implementation of the thesis's pipeline has to do at each update and
step:

* the batched refit (:func:`perimctl.perimeter.refit.refit_batch`: every moving
  perimeter's coefficients, power form, calculated samples, bounding box and
  simplicity certificate, Sec. 3.1.3.2), whose calls are recorded and then timed again
  alone on the same inputs (best of ``--repeats``), with the default threads and
  serially (``threads=1``: the CPU work);
* the team kernel (:func:`perimctl._kernels.team.team_step`: navigation, avoidance,
  motion of every robot, the log row).

It prints the run's wall time, each part's total, the share of the run that is neither
(the Python of the loop: perimeter objects, merge and split tests, exit points,
idleness, exposure, allocation), and the **cap**: the simulated time divided by the
compiled parts' time, i.e. the real-time factor of the run if everything else took no
time at all (with the refit timed in the run, and timed alone). With ``--json`` the last
line is one JSON object of the same figures. ``--calculated N`` gives every perimeter ``N``
calculated samples instead of the scene's 1000 (``perimeter.n_calculated``): another scene
than the target's, to see how far a cheaper refit goes.

Usage::

    .venv/bin/python analysis/bench_floor.py [--robots 1024] [--duration 15] [--repeats 3]
        [--calculated N] [--json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import dataclasses
import gc
import json
import time
from collections.abc import Callable
from typing import Any

from timing import best_of

import perimctl as pc
from perimctl.perimeter import refit
from perimctl.sim import _engine


def _recording(
    f: Callable[..., Any], spent: list[float], calls: list | None = None
) -> Callable[..., Any]:
    """``f`` adding its wall time to ``spent[0]`` (and its arguments to ``calls``)."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0
            if calls is not None:
                calls.append((args, kwargs))

    return wrapper


def scene(robots: int, duration: float, calculated: int | None) -> pc.Scenario:
    """The grid scene, with ``calculated`` calculated samples a perimeter if given."""
    sc = pc.grid_scenario(robots, duration=duration)
    if calculated is None:
        return sc
    return dataclasses.replace(
        sc, perimeter=dataclasses.replace(sc.perimeter, n_calculated=calculated)
    )


def measure(
    robots: int, duration: float, repeats: int, calculated: int | None = None
) -> dict[str, float]:
    """The figures of one run of the grid scene (seconds, and the caps)."""
    pc.World.from_scenario(scene(robots, 2.0, calculated)).run()  # loads every compiled kernel
    sc = scene(robots, duration, calculated)
    world = pc.World.from_scenario(sc)
    refits: list = []
    refit_s, team_s = [0.0], [0.0]
    # (the set's refit looks refit_batch up in its module at each call, the engine
    # team_step in its own)
    saved = [(refit, "refit_batch", refit.refit_batch), (_engine, "team_step", _engine.team_step)]
    gc.collect()
    try:
        refit.refit_batch = _recording(saved[0][2], refit_s, refits)
        _engine.team_step = _recording(saved[1][2], team_s)
        t0 = time.perf_counter()
        world.run()
        run_s = time.perf_counter() - t0
    finally:
        for owner, name, f in saved:
            setattr(owner, name, f)
    alone = {"threaded": 0.0, "serial": 0.0}
    for args, kwargs in refits:
        for mode, threads in (("threaded", kwargs.get("threads")), ("serial", 1)):
            kw = dict(kwargs, threads=threads)
            alone[mode] += best_of(lambda a=args, kw=kw: refit.refit_batch(*a, **kw), repeats)
    compiled_run = refit_s[0] + team_s[0]
    return {
        "robots": robots,
        "calculated": sc.perimeter.n_calculated,
        "duration_s": duration,
        "run_s": run_s,
        "realtime_factor": duration / run_s,
        "refit_calls": len(refits),
        "refit_in_run_s": refit_s[0],
        "refit_alone_s": alone["threaded"],
        "refit_alone_serial_s": alone["serial"],
        "team_kernel_s": team_s[0],
        "python_s": run_s - compiled_run,
        "cap_in_run": duration / compiled_run,
        "cap_alone": duration / (alone["threaded"] + team_s[0]),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1024)
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--calculated", type=int, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.robots < 1 or args.duration <= 0 or args.repeats < 1:
        ap.error("--robots and --repeats must be >= 1 and --duration > 0")
    if args.calculated is not None and args.calculated < 16:
        ap.error("--calculated must be >= 16")
    m = measure(args.robots, args.duration, args.repeats, args.calculated)
    run = m["run_s"]
    print(f"{args.robots} robots, {m['calculated']} calculated samples a perimeter, "
          f"{args.duration:g} s simulated in {run:.2f} s "
          f"({m['realtime_factor']:.1f}x real time); {m['refit_calls']} refit calls")  # fmt: skip
    rows = (
        ("batched refit, in the run", m["refit_in_run_s"]),
        ("batched refit, alone (same threads)", m["refit_alone_s"]),
        ("batched refit, alone, one thread", m["refit_alone_serial_s"]),
        ("team kernel, in the run", m["team_kernel_s"]),
        ("the rest (Python of the loop)", m["python_s"]),
    )
    for label, s in rows:
        print(f"  {label:38s} {s:7.3f} s  {100 * s / run:5.1f} % of the run")
    print(f"cap (no Python at all): {m['cap_in_run']:.1f}x real time with the refit as in "
          f"the run, {m['cap_alone']:.1f}x with it timed alone")  # fmt: skip
    if args.json:
        print(json.dumps(m))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
