"""Benchmark of the allocation work of one merge/split event at swarm scale.

At an event the simulator asks the policy to reallocate every robot on the new perimeters
and replaces its exit-point table. For ``pc.grid_scenario(R)`` (0.75 R perimeters) this
times, on the perimeters after 1 simulated second (moved and refitted):

* ``reallocate``: ``GreedyAllocation.reallocate`` (the sparse rule above 32 768 pairs,
  :mod:`perimctl.allocation.sparse`) and, for comparison in the same process, the dense
  rule (every robot-perimeter closest point; ``--dense``);
* ``exits``: the new exit-point table with the rows a run had computed carried over
  (:meth:`RowExitPointTable.successor`) plus the rows of 16 perimeters computed anew, and,
  for comparison, the full table of :func:`perimctl.exit_points` (``--dense``).

The assignments of the two rules are compared (they must be equal). Best of ``--repeats``,
process CPU time.

Usage::

    .venv/bin/python analysis/bench_events.py [--cases 256,1024] [--repeats 3] [--dense]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import math
import time


def _best(fn, repeats: int) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(repeats):
        c0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - c0)
    return best, out


def run_case(n: int, repeats: int, dense: bool) -> dict:
    import perimctl as pc
    from perimctl.allocation import sparse
    from perimctl.allocation.exit_table import RowExitPointTable

    world = pc.World.from_scenario(pc.grid_scenario(n, duration=2.0))
    world.run(duration=1.0)
    eng = world._engine
    pers = list(eng.pset.perimeters.values())
    pos = eng.poses[:, :2].copy()
    prev = eng.allocation
    policy = pc.GreedyAllocation()
    out: dict = {"robots": n, "perimeters": len(pers)}
    out["reallocate_s"], r_sparse = _best(
        lambda: policy.reallocate(prev, pos, pers, (), v_max=world.team.v_max), repeats
    )
    table = RowExitPointTable.of_perimeters(pers)
    for p in pers[:64]:
        table.of(p.name)

    def exits():
        t = table.successor(pers)
        for p in pers[64:80]:
            t.of(p.name)
        return t

    out["exits_s"], _ = _best(exits, repeats)
    if dense:
        old = sparse.SPARSE_PAIRS
        sparse.SPARSE_PAIRS = 1 << 62
        try:
            out["reallocate_dense_s"], r_dense = _best(
                lambda: policy.reallocate(prev, pos, pers, (), v_max=world.team.v_max), 1
            )
        finally:
            sparse.SPARSE_PAIRS = old
        out["same_assignment"] = bool(
            r_dense.allocation.assignment == r_sparse.allocation.assignment
        )
        out["exits_full_s"], _ = _best(lambda: pc.exit_points(pers), 1)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="256,1024")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dense", action="store_true", help="also time the dense rule and table")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    cases = []
    for n in [int(s) for s in args.cases.split(",") if s.strip()]:
        c = run_case(n, max(1, args.repeats), args.dense)
        cases.append(c)
        print(", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                        for k, v in c.items()), flush=True)  # fmt: skip
    if args.json:
        print(json.dumps({"cases": cases}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
