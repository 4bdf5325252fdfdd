"""Benchmark of the split search on perimeters with wide sample gaps that cannot split.

The perimeter set searches for a split only in perimeters that have a gap wider than
``split_delta``; a perimeter whose gaps admit no split (the pieces would be too small,
not simple, or too close) must then cost no more than the refit the update makes
anyway. Scenes (degree 20, 1000 calculated samples, ``split_delta = merge_distance =
0.5 m``, lambda = pi m^2), built with the API (a scenario file with such gaps is refused
at load):

* ``static``: one static :func:`perimctl.complex_shape` of size 40 (150 samples, about
  0.9 m apart): nothing moves, so nothing can change between updates;
* ``noisy``: the same with :class:`perimctl.NoisyMotion` (``sigma`` 1 mm/sqrt(s)): it
  moves and is refitted at every update, its gaps stay wide;
* ``circle``: a circle of radius 4 m with 100 samples (0.25 m apart, no gap), noisy: the
  refit-only baseline of a moving perimeter.

Numbers: milliseconds per :meth:`PerimeterSet.step` of the update interval (0.25 s), the
median over ``--updates`` updates after one warm-up update, and the wall time per
simulated second (4 updates). Run from the checkout to measure (``PYTHONPATH`` decides
which code runs, so the same script measures another checkout for a before/after).

Usage::

    .venv/bin/python analysis/bench_split.py [--json] [--updates N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import perimctl as pc


def _scene(kind: str) -> pc.PerimeterSet:
    if kind == "circle":
        samples = pc.circle(n=100, radius=4.0)
    else:
        samples = pc.complex_shape(size=40.0, n=150)
    per = pc.Perimeter(samples, name="P", degree=20, n_calculated=1000)
    motions = {}
    if kind != "static":
        motions["P"] = pc.NoisyMotion(pc.StaticMotion(), sigma=0.001)
    return pc.PerimeterSet(
        [per], motions=motions, merge_distance=0.5, split_delta=0.5, fov_area=3.14159, seed=0
    )


def measure(kind: str, updates: int) -> dict[str, float]:
    s = _scene(kind)
    s.step(0.25)  # warm-up (compiled kernels, caches)
    times = []
    for _ in range(updates):
        t0 = time.perf_counter()
        events = s.step(0.25)
        times.append(1e3 * (time.perf_counter() - t0))
        assert not events, f"{kind}: {events}"
    ms = statistics.median(times)
    return {"step_ms": ms, "wall_s_per_sim_s": 4 * ms / 1e3}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=8)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = {k: measure(k, args.updates) for k in ("static", "noisy", "circle")}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for k, r in out.items():
        ms, per = r["step_ms"], r["wall_s_per_sim_s"]
        print(f"{k:8s} step {ms:9.2f} ms   {per:8.3f} s per simulated s")


if __name__ == "__main__":
    main()
