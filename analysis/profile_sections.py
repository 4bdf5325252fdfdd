"""Where a simulation's time goes: wall time of the main parts of a step, summed over a run.

Wraps, for the duration of one ``World.run`` of :func:`perimctl.grid_scenario` (after an
untimed warm-up run that loads the compiled kernels), the perimeter update
(``PerimeterSet.step``, and inside it the batched refit's Python side and its compiled
kernel), the exposure record, the idleness observation and the engine's per-step parts
(the team step with its commands, the batch tables, the reference carry after a refit, the
exit-point bookkeeping) with ``time.perf_counter``, and prints each total. Unlike a
``cProfile`` run, the per-call overhead is one timer pair per wrapped call, so the
Python-heavy parts are not inflated. Nested parts are indented under their caller.

Usage::

    .venv/bin/python analysis/profile_sections.py [--robots 1024] [--duration 15]
        [--transit straight|hazard_aware]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import collections
import gc
import time
from collections.abc import Callable
from typing import Any

import perimctl as pc
from perimctl.perimeter import evolving, refit
from perimctl.sim import _engine, exposure, idleness

#: (owner, attribute, label): the parts timed, callers before what they call
PARTS: tuple[tuple[Any, str, str], ...] = (
    (evolving.PerimeterSet, "step", "perimeter update (PerimeterSet.step)"),
    (evolving, "_refit_many", "  batched refit, Python and kernel"),
    (refit, "refit_batch", "    compiled refit kernel call"),
    (evolving, "rings_ok", "  ring checks (rings_ok)"),
    (evolving, "_rings_ok_stacked", "  ring checks (rings_ok)"),  # (the stacked rings)
    (_engine.Engine, "_commands", "team step (commands, motion)"),
    (_engine.Engine, "_rebatch", "batch tables for the team kernel"),
    (_engine.Engine, "_carry_refits", "reference carry after refits"),
    (_engine.Engine, "_exit_swaps", "exit-point bookkeeping and swaps"),
    (_engine.Engine, "_reallocate", "reallocation at events"),
    (exposure.HazardLog, "record", "hazard exposure record"),
    (idleness.IdlenessTracker, "observe", "idleness observation"),
)


def _timed(f: Callable[..., Any], label: str, acc: collections.Counter) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            acc[label] += time.perf_counter() - t0

    return wrapper


def profile(robots: int, duration: float, transit: str = "straight") -> dict[str, float]:
    """Seconds per part over one run (and ``"run"``, ``"build"``) of the grid scene."""

    def scene(d: float) -> pc.Scenario:
        sc = pc.grid_scenario(robots, duration=d)
        return sc if transit == "straight" else sc.with_overrides(transit=transit)

    pc.World.from_scenario(scene(2.0)).run()  # loads every compiled kernel the run uses
    acc: collections.Counter = collections.Counter()
    sc = scene(duration)
    gc.collect()  # (the warm-up's garbage is not the build's)
    t0 = time.perf_counter()
    world = pc.World.from_scenario(sc)  # (as bench_simulation.py: the World, not the scenario file)
    acc["build"] = time.perf_counter() - t0
    parts = [(owner, name, label) for owner, name, label in PARTS if hasattr(owner, name)]
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in parts]
    try:
        for (owner, name, label), (_, _, f) in zip(parts, saved, strict=True):
            setattr(owner, name, _timed(f, label, acc))
        t0 = time.perf_counter()
        world.run()
        acc["run"] = time.perf_counter() - t0
    finally:
        for owner, name, f in saved:
            setattr(owner, name, f)
    return dict(acc)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1024)
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--transit", choices=("straight", "hazard_aware"), default="straight")
    args = ap.parse_args(argv)
    t = profile(args.robots, args.duration, args.transit)
    run = t.pop("run")
    print(f"{args.robots} robots, {args.duration:g} s simulated: build {t.pop('build'):.2f} s, "
          f"run {run:.2f} s ({args.duration / run:.1f}x real time)")  # fmt: skip
    for label in dict.fromkeys(label for _, _, label in PARTS):  # (each label once)
        if label in t:
            print(f"  {label:42s} {t[label]:7.3f} s  {100 * t[label] / run:5.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
