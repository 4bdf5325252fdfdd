"""The avoidance's neighbour search: the compiled grid against a k-d tree, same pairs, same order.

On the robots' positions of :func:`perimctl.grid_scenario` after ``--after`` simulated
seconds, a uniform random team over the same area and one of a robot a square metre
(``dense``), times
:func:`perimctl._kernels.avoidance.neighbour_pairs` (a grid of cells as wide as the pair
radius, pairs in row-major order) against the search it replaced,
:meth:`scipy.spatial.cKDTree.query_pairs` (the baseline in the same run), with the tree's
pairs sorted into the same order (``np.lexsort``; without it the avoidance would add the
repulsions in the tree's traversal order). Both give the same pairs (checked). Best of
``--repeats``.

Usage::

    .venv/bin/python analysis/bench_pairs.py [--cases 256,1024,4096] [--after 3] [--repeats 50]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse

import numpy as np
from scipy.spatial import cKDTree
from timing import best_of

import perimctl as pc
from perimctl._kernels.avoidance import neighbour_pairs


def tree_pairs(xy: np.ndarray, radius: float) -> np.ndarray:
    """The k-d tree's pairs in row-major order (the baseline)."""
    p = cKDTree(xy).query_pairs(radius, output_type="ndarray").astype(np.int64).reshape(-1, 2)
    return p[np.lexsort((p[:, 1], p[:, 0]))]


def positions(robots: int, after: float) -> tuple[np.ndarray, float]:
    """The grid scene's robot positions after ``after`` simulated seconds, and the radius."""
    world = pc.World.from_scenario(pc.grid_scenario(robots, duration=after + 1.0))
    for _ in range(round(after / world.dt)):
        world.step()
    engine = world._engine  # (as bench_exposure.py: the running world's state)
    assert engine is not None
    return np.ascontiguousarray(engine.poses[:, :2]), float(engine.prm.pair_radius)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="256,1024,4096")
    ap.add_argument("--after", type=float, default=3.0)
    ap.add_argument("--repeats", type=int, default=50)
    args = ap.parse_args(argv)
    cases = [int(c) for c in args.cases.split(",")]
    if any(c < 2 for c in cases) or args.after < 0 or args.repeats < 1:
        ap.error("--cases must be >= 2 robots, --after >= 0, --repeats >= 1")
    print("robots  scene    pairs  grid ms  k-d tree ms  ratio")
    for n in cases:
        xy, radius = positions(n, args.after)
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        rng = np.random.default_rng(n)
        uniform = rng.uniform(lo, hi, (n, 2))
        dense = rng.uniform(0.0, np.sqrt(n), (n, 2))  # one robot a square metre
        for scene, pts in (("grid", xy), ("uniform", uniform), ("dense", dense)):
            got = neighbour_pairs(pts, radius)
            if not np.array_equal(got, tree_pairs(pts, radius)):
                raise SystemExit(f"{n} robots, {scene}: the two searches differ")
            tg = best_of(lambda p=pts, r=radius: neighbour_pairs(p, r), args.repeats, warm=True)
            tt = best_of(lambda p=pts, r=radius: tree_pairs(p, r), args.repeats, warm=True)
            print(f"{n:6d}  {scene:7s} {len(got):6d}  {1e3 * tg:7.3f}  {1e3 * tt:11.3f}  "
                  f"{tt / tg:5.1f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
