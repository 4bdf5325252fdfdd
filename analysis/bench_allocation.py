"""Benchmark of the allocation calls the simulator makes, at 192 perimeters / 256 robots.

The scene is the initial state of ``perimctl.grid_scenario(256)``, the 256-robot case of
``bench_simulation.py`` (192 fitted perimeters on a 10 m grid, 256 robots at their start
poses, the World's initial allocation). Timed (wall clock, one core; the best of
``--repeats`` rounds):

``decide_swap``
    A tracking robot at an exit point of its perimeter: for every perimeter, the robot
    stands on the knot sample that carries the most exit pairs (the typical exit point at
    192 perimeters carries ~17 pairs), its visited set has come from the knot before. Per
    call, averaged over the 192 calls of a round, the perimeter objects being the same as
    in the previous round (``decide_swap_ms``: the calls between two perimeter updates),
    and over 24 calls each made on a freshly refitted set of all perimeters
    (``decide_swap_fresh_ms``: the first call after an update, nothing memoised). Calls are
    made as the World makes them (``--api``):

    ``policy`` (default)
        :meth:`perimctl.GreedyAllocation.decide_swap` (the name -> perimeter mapping; the
        policy's per-run memo; the team-size short-cut :func:`perimctl.swap_ruled_out`
        first, then the decision without Eq. 3.27);
    ``memo``
        the policy's decision without its team-size short-cut: the memoised decision
        without Eq. 3.27 (``perimctl.allocation.swap._decide_swap`` with a per-run memo);
    ``plain``
        the public :func:`perimctl.decide_swap`: a list of the perimeters, no memo,
        Eq. 3.27 computed.

    Every decision is checked to equal the plain call's. ``ruled_out`` counts the calls
    the short-cut answers.
``exit_points``
    The exit-point table of all 192 perimeters (18 336 pairs), as at a merge/split event.
``reallocate``
    The rerun of the allocation after an event (no-op event list): efficiency inputs of
    256 robots x 192 perimeters, then the greedy rule; plain (192 ``Perimeter.closest_point``
    calls), with a warm ``SplineTables`` (one compiled batched closest-point call, as the
    private ``_reallocate`` the policies call), and as
    :meth:`perimctl.GreedyAllocation.reallocate` with its own tables
    (``reallocate_policy_ms``: a fresh policy, its first event of a run;
    ``reallocate_policy_warm_ms``: a later event), checked to give the same assignment
    and outcomes.

Numbers go to a table; with ``--json`` the last line is one JSON object with ``robots``,
``perimeters``, ``pairs``, ``api`` and the times in ms (``decide_swap_ms``,
``decide_swap_fresh_ms``, ``exit_points_ms``, ``reallocate_ms``, ``reallocate_tables_ms``,
``reallocate_policy_ms``, ``reallocate_policy_warm_ms``; null where the API does not
exist). ``OPENBLAS_NUM_THREADS`` is limited to one as in ``bench_simulation.py``.

Usage::

    .venv/bin/python analysis/bench_allocation.py [--json] [--repeats N] [--api API]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import math
import time

import numpy as np

import perimctl as pc


def build_scene(n_robots: int = 256) -> dict:
    """Perimeters, positions, the initial allocation and the exit table of the grid scene."""
    sc = pc.grid_scenario(n_robots, duration=1.0)
    world = pc.World.from_scenario(sc)
    pers = list(sc.initial_perimeters)
    return {
        "scenario": sc,
        "perimeters": pers,
        "positions": np.array(sc.start_poses[:, :2], dtype=float),
        "allocation": world.start.allocation,
        "exits": pc.exit_points(pers),
        "v_max": float(sc.robot.v_max),
        "team": sc.allocation.swap_team,
        "alloc_kw": {
            "strategy": sc.allocation.strategy,
            "method": sc.allocation.method,
            "length": sc.allocation.length,
        },
    }


def swap_calls(scene: dict) -> list[dict]:
    """One typical ``decide_swap`` call per perimeter (see the module docstring)."""
    exits = scene["exits"]
    counts: dict[str, int] = {}
    for a in scene["allocation"].assignment:
        if a is not None:
            counts[a] = counts.get(a, 0) + 1
    calls = []
    for p in scene["perimeters"]:
        idx = [e.index_on(p.name) for e in exits.of(p.name)]
        j = int(np.bincount(idx).argmax())
        n = len(p.samples)
        vis = pc.VisitedSamples.start(p.name, n, index=(j - 1) % n).advance(j)
        c = dict(counts)
        c[p.name] = c.get(p.name, 0) + 1  # the calling robot is on it
        calls.append({"visited": vis, "position": np.array(p.samples[j]), "counts": c})
    return calls


def _best(fn, repeats: int, setup=None) -> float:
    best = math.inf
    for _ in range(repeats):
        arg = setup() if setup is not None else None
        t0 = time.perf_counter()
        fn(arg)
        best = min(best, time.perf_counter() - t0)
    return best


def _refitted(perimeters: list) -> list:
    """New perimeter objects (same curves), as after a perimeter update of the World."""
    return [p.refit(p.samples) for p in perimeters]


def run(*, repeats: int = 3, api: str = "policy") -> dict:
    scene = build_scene()
    pers, exits = scene["perimeters"], scene["exits"]
    calls = swap_calls(scene)
    team = scene["team"]
    kw = {"v_max": scene["v_max"], "team": team}
    from perimctl.allocation._cache import _AllocationCache
    from perimctl.allocation.reallocation import _reallocate
    from perimctl.allocation.swap import _decide_swap

    def as_given(perimeters):
        """What the call takes: a name -> perimeter mapping, or the list (plain)."""
        return list(perimeters) if api == "plain" else {p.name: p for p in perimeters}

    def new_memo():
        """Per-run state: a policy (its memo inside) or a bare memo."""
        if api == "policy":
            return pc.GreedyAllocation(swap_team=team, method=scene["alloc_kw"]["method"])
        return _AllocationCache() if api == "memo" else None

    def one(c, given, memo):
        """One decision as the World makes it (see the module docstring)."""
        args = (c["visited"], c["position"], given, exits, c["counts"])
        if api == "policy":
            return memo.decide_swap(*args, v_max=kw["v_max"])
        if api == "memo":
            return _decide_swap(*args, rule="arc", cache=memo, unvisited=False, **kw)
        return pc.decide_swap(*args, **kw)

    def swaps(perimeters, memo=None):
        given = as_given(perimeters)
        return [one(c, given, memo) for c in calls]

    memo = new_memo()
    decisions = swaps(pers, memo)
    reference = [
        pc.decide_swap(c["visited"], c["position"], list(pers), exits, c["counts"], **kw)
        for c in calls
    ]
    ruled_out = 0
    for d, r in zip(decisions, reference, strict=True):
        if d is None:  # the team sizes alone rule the swap out: the plain call does not swap
            assert not r.swap
            ruled_out += 1
            continue
        assert (d.swap, d.other_perimeter, d.other_efficiency, d.own_efficiency) == (
            r.swap,
            r.other_perimeter,
            r.other_efficiency,
            r.own_efficiency,
        )
    # steady state: the same perimeter objects as the previous calls (memo warm)
    t_swap = _best(lambda _: swaps(pers, memo), repeats) / len(calls)
    # first call after a perimeter update: every perimeter object is new (refitted), so
    # nothing memoised on the objects or in the memo helps; one call per 8 perimeters,
    # each on its own refitted set
    t_fresh = 0.0
    some = calls[::8]
    groups = [_refitted(pers) for _ in some]  # kept alive: freeing them is not timed
    for c, group in zip(some, groups, strict=True):
        given = as_given(group)
        t0 = time.perf_counter()
        one(c, given, memo)
        t_fresh += time.perf_counter() - t0
    t_fresh /= len(some)
    t_exits = _best(lambda _: pc.exit_points(pers), repeats)
    prev = scene["allocation"]
    positions = scene["positions"]
    real_kw = dict(v_max=scene["v_max"], **scene["alloc_kw"])
    t_real = _best(lambda _: pc.reallocate(prev, positions, pers, (), **real_kw), repeats)
    t_real_tables = t_policy = t_policy_warm = math.nan
    plain = pc.reallocate(prev, positions, pers, (), **real_kw)
    # with the run's spline tables (already warm)
    from perimctl.perimeter.fasteval import SplineTables

    tables = SplineTables()
    tables.batch(pers)
    more = dict(team=None, count_self=None, tables=tables)
    fast = _reallocate(prev, positions, pers, (), **more, **real_kw)
    assert fast.allocation.assignment == plain.allocation.assignment
    assert fast.outcomes == plain.outcomes
    np.testing.assert_allclose(
        fast.allocation.efficiency, plain.allocation.efficiency, rtol=1e-12, atol=0
    )
    t_real_tables = _best(
        lambda _: _reallocate(prev, positions, pers, (), **more, **real_kw),
        repeats,
    )
    # the policy's own tables: cold at its first event, then warm
    a = scene["alloc_kw"]
    mk = lambda: pc.GreedyAllocation(method=a["method"], length=a["length"])  # noqa: E731
    v = scene["v_max"]
    t_policy = _best(
        lambda p: p.reallocate(prev, positions, pers, (), v_max=v), repeats, setup=mk
    )
    warm = mk()
    got = warm.reallocate(prev, positions, pers, (), v_max=v)
    assert got.allocation.assignment == plain.allocation.assignment
    assert got.outcomes == plain.outcomes
    t_policy_warm = _best(
        lambda _: warm.reallocate(prev, positions, pers, (), v_max=v), repeats
    )
    n_pairs = sum(len(exits.exits_at(c["visited"].perimeter, c["visited"].last)) for c in calls)
    return {
        "robots": len(scene["positions"]),
        "perimeters": len(pers),
        "pairs": len(exits.pairs),
        "pairs_per_swap_call": n_pairs / len(calls),
        "swaps_decided": sum(bool(d is not None and d.swap) for d in decisions),
        "ruled_out": ruled_out,
        "api": api,
        "decide_swap_ms": 1e3 * t_swap,
        "decide_swap_fresh_ms": 1e3 * t_fresh,
        "exit_points_ms": 1e3 * t_exits,
        "reallocate_ms": 1e3 * t_real,
        "reallocate_tables_ms": 1e3 * t_real_tables,
        "reallocate_policy_ms": 1e3 * t_policy,
        "reallocate_policy_warm_ms": 1e3 * t_policy_warm,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object as last line")
    ap.add_argument("--repeats", type=int, default=3, help="rounds; the fastest counts")
    ap.add_argument(
        "--api",
        choices=("policy", "memo", "plain"),
        default="policy",
        help="how decide_swap is called (see the module docstring)",
    )
    args = ap.parse_args(argv)
    r = run(repeats=max(1, args.repeats), api=args.api)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(
        f"{r['robots']} robots, {r['perimeters']} perimeters, {r['pairs']} exit pairs; "
        f"{r['pairs_per_swap_call']:.1f} pairs per decide_swap call, "
        f"{r['swaps_decided']} of {r['perimeters']} calls swap, {r['ruled_out']} ruled out "
        f"by the team sizes; decide_swap API: {r['api']}"
    )
    print(f"{'decide_swap':>12} {r['decide_swap_ms']:10.4f} ms per call (same objects)")
    print(f"{'':>12} {r['decide_swap_fresh_ms']:10.4f} ms per call (new objects: after a refit)")
    print(f"{'exit_points':>12} {r['exit_points_ms']:10.2f} ms")
    print(f"{'reallocate':>12} {r['reallocate_ms']:10.2f} ms")
    print(f"{'':>12} {r['reallocate_tables_ms']:10.2f} ms (SplineTables: batched closest points)")
    print(f"{'':>12} {r['reallocate_policy_ms']:10.2f} ms (policy, its first event: cold tables)")
    print(f"{'':>12} {r['reallocate_policy_warm_ms']:10.2f} ms (policy, a later event)")
    if args.json:
        keys = (
            "robots",
            "perimeters",
            "pairs",
            "decide_swap_ms",
            "decide_swap_fresh_ms",
            "exit_points_ms",
            "reallocate_ms",
            "reallocate_tables_ms",
            "reallocate_policy_ms",
            "reallocate_policy_warm_ms",
            "api",
        )
        nan = lambda v: isinstance(v, float) and math.isnan(v)  # noqa: E731
        print(json.dumps({k: None if nan(r[k]) else r[k] for k in keys}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
