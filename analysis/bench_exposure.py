"""The exposure record's pair search: the compiled box sweep against a shapely R-tree.

At every perimeter update the hazard-exposure record (:mod:`perimctl.sim.exposure`) asks
which of the team's positions since the last update lie in which region's bounding box
(grown by the robot radius). This script takes those inputs from a run of
:func:`perimctl.grid_scenario` (after ``--warmup`` simulated seconds, default 10, when the
robots track their perimeters: the last 5 rows of positions,
the boxes of the current perimeters) and times, best of ``--repeats``:

* ``sweep``: :func:`perimctl._kernels.boxes.points_in_boxes` (what the record calls);
* ``rtree``: the same pairs from a :class:`shapely.STRtree` of the boxes, queried by one
  box per robot (its positions' bounding box), the candidates then compared exactly (the
  search the record used before; the tree is built at every update, since the regions
  move);

and checks that both give the same pairs.

Usage::

    .venv/bin/python analysis/bench_exposure.py [--cases 64,256,1024] [--repeats 20]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse

import numpy as np
import shapely
from timing import best_of

import perimctl as pc
from perimctl._kernels.boxes import points_in_boxes
from perimctl.navigation.planning import bounding_boxes


def rtree_pairs(pos: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The R-tree search (the baseline): candidates by box, then the exact closed test."""
    n, n_rob = pos.shape[:2]
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    tree = shapely.STRtree(shapely.box(boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3]))
    rob, box = tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    rows = np.repeat(np.arange(n), rob.size)
    rob, box = np.tile(rob, n), np.tile(box, n)
    q, b = pos[rows, rob], boxes[box]
    inside = (q[:, 0] >= b[:, 0]) & (q[:, 0] <= b[:, 2])
    inside &= (q[:, 1] >= b[:, 1]) & (q[:, 1] <= b[:, 3])
    return (rows * n_rob + rob)[inside], box[inside]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="64,256,1024", help="team sizes (default 64,256,1024)")
    ap.add_argument("--repeats", type=int, default=20, help="timed calls, best counts")
    ap.add_argument("--warmup", type=float, default=10.0, help="simulated seconds first")
    args = ap.parse_args(argv)
    print(f"{'robots':>6} {'regions':>7} {'pairs':>6} {'sweep ms':>9} {'rtree ms':>9} {'ratio':>6}")
    for n in (int(c) for c in args.cases.split(",")):
        world = pc.World.from_scenario(pc.grid_scenario(n, duration=args.warmup))
        res = world.run()
        pers = list(world._engine.pset.perimeters.values())  # (the regions at the end)
        pos = np.ascontiguousarray(res.poses[-5:, :, :2])
        boxes = bounding_boxes(pers, float(np.max(res.robot_radius)))
        a = points_in_boxes(pos, boxes)
        b = rtree_pairs(pos, boxes)
        same = sorted(zip(*a[0:2], strict=True)) == sorted(zip(*b[0:2], strict=True))
        if not same:
            raise SystemExit(f"{n} robots: the two searches found different pairs")
        ts = best_of(lambda p=pos, b=boxes: points_in_boxes(p, b), args.repeats, warm=True)
        tr = best_of(lambda p=pos, b=boxes: rtree_pairs(p, b), args.repeats, warm=True)
        print(f"{n:6d} {len(pers):7d} {a[0].size:6d} {1e3 * ts:9.3f} {1e3 * tr:9.3f} "
              f"{tr / ts:6.1f}", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
