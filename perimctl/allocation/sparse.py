"""The greedy allocation of a large team without every robot-perimeter distance (Sec. 3.2.4).

The rank rule of :func:`perimctl.greedy_allocation` needs, at every pick, the best
coverage efficiency :math:`C_e = f(N)\\, v\\, L / (d + L)` (Eq. 3.3-3.7) over the free
robots and open perimeters. :math:`C_e` falls with the distance :math:`d` to the entry
point, and :math:`d` is bounded below by the distance to a disc around the perimeter:
a B-spline lies in the convex hull of its control points, so every curve point is within
``reach`` (the largest distance of a control point from their mean) of the mean. So each
robot's exact closest points (the compiled kernel of
:meth:`perimctl.Perimeter.closest_point`) are computed only for its ``k`` perimeters with
the nearest centres; every other perimeter of that row is bounded above with the
``(k+1)``-th centre distance, the largest length and the largest team factor. A pick
whose tie window could hold an unevaluated pair doubles ``k`` and starts again, so the
picks, and hence the assignment, slots and utilities, are those of the dense rule
(Algorithm 5 in the rank form) exactly; the cost is O(R k log P) instead of O(R P).

What changes is only what the result *stores* about the pairs never evaluated:
:attr:`Allocation.efficiency` is a :class:`scipy.sparse.csr_array` holding the
evaluated pairs, :attr:`Allocation.visiting_order` lists, for every robot, the leading
part of its visiting order that is certain (the evaluated perimeters whose :math:`C_e`
exceeds the bound of all the others), and ``entry_points`` is ``None``.

:func:`prefer_sparse` says when the reference policies take this path (many pairs,
``Perimeter`` objects, the rank rule).

Examples
--------
>>> import numpy as np, perimctl as pc
>>> from perimctl.allocation.sparse import sparse_greedy
>>> from perimctl.perimeter.fasteval import SplineTables
>>> pers = [pc.Perimeter(pc.circle(n=40, radius=1.0, center=(4.0 * j, 0.0)), name=f"P{j}",
...                      degree=3) for j in range(6)]
>>> x = np.array([[4.0 * j, -2.0] for j in range(8)])
>>> a = sparse_greedy(x, pers, v_max=0.5, robot_ids=None, tables=SplineTables(), k0=2)
>>> d = pc.allocate_robots(x, pers, v_max=0.5)
>>> a.assignment == d.assignment, a.slot == d.slot, bool(np.allclose(a.utility, d.utility))
(True, True, True)
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import sparse as _sp
from scipy.spatial import cKDTree

from .efficiency import (
    PerimeterLike,
    Team,
    _all_splines,
    _check_lengths,
    _check_v_max,
    _team_factor,
    canonical_team,
    check_perimeters,
    check_positions,
)
from .greedy import Allocation, _current_index, _ids, _visiting_order

__all__: list[str] = []

#: Above this many robot-perimeter pairs the reference policies allocate sparsely.
SPARSE_PAIRS = 1 << 15


def prefer_sparse(n_robots: int, perimeters: Sequence[PerimeterLike], method: str) -> bool:
    """Whether :func:`sparse_greedy` replaces the dense greedy rule (same assignment)."""
    return (
        method == "rank" and n_robots * len(perimeters) > SPARSE_PAIRS and _all_splines(perimeters)
    )


def _discs(perimeters: Sequence[Any]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centre (mean control point) and reach (largest control-point distance) of each."""
    centre = np.empty((len(perimeters), 2))
    reach = np.empty(len(perimeters))
    for j, p in enumerate(perimeters):
        c = np.asarray(p.spline.c, dtype=float)
        centre[j] = c.mean(axis=0)
        reach[j] = float(np.hypot(*(c - centre[j]).T).max())
    return centre, reach * (1.0 + 1e-9) + 1e-12


class _Pairs:
    """The evaluated pairs: ``cols[r]`` (the ``k`` nearest centres) and their distances."""

    def __init__(self, x: NDArray, perimeters: Sequence[Any], tables: Any) -> None:
        self.x = x
        self.P = len(perimeters)
        self.centre, self.reach = _discs(perimeters)
        self.tree = cKDTree(self.centre)
        self.batch = tables.batch(list(perimeters))
        self.k = 0
        self.cols = np.zeros((x.shape[0], 0), dtype=np.intp)
        self.d = np.zeros((x.shape[0], 0))
        self.next_lb = np.zeros(x.shape[0])  # lower bound of d for the unevaluated pairs

    def grow(self, k: int) -> None:
        """Evaluate the ``k`` nearest-centre perimeters of every robot (keeps the known)."""
        k = min(k, self.P)
        R = self.x.shape[0]
        q = min(k + 1, self.P)
        dc, cols = self.tree.query(self.x, k=q)
        dc = np.asarray(dc).reshape(R, q)
        cols = np.asarray(cols, dtype=np.intp).reshape(R, q)
        if k < self.P:
            self.next_lb = np.maximum(dc[:, k] - self.reach.max(), 0.0)
            dc, cols = dc[:, :k], cols[:, :k]
        else:
            self.next_lb = np.full(R, np.inf)
        order = np.argsort(cols, axis=1, kind="stable")  # columns ascending within a row
        cols = np.take_along_axis(cols, order, axis=1)
        d: NDArray[np.float64] = np.full(cols.shape, np.nan)
        if self.k:  # reuse the distances already evaluated
            for r in range(R):
                known = dict(zip(self.cols[r].tolist(), self.d[r].tolist(), strict=True))
                for c, col in enumerate(cols[r].tolist()):
                    if col in known:
                        d[r, c] = known[col]
        todo = np.flatnonzero(np.isnan(d.ravel()))
        if todo.size:
            rows = todo // cols.shape[1]
            slot = self.batch.slot[cols.ravel()[todo]]
            _, dist = self.batch.closest_point(slot, self.x[rows])
            d.ravel()[todo] = dist
        self.k, self.cols, self.d = k, cols, np.asarray(d, dtype=float)


def sparse_greedy(
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    *,
    v_max: ArrayLike,
    robot_ids: Sequence[str] | None,
    tables: Any,
    length: Literal["polyline", "spline"] = "polyline",
    team: Team = "multiply",
    count_self: bool = False,
    current: Sequence[str | None] | None = None,
    tie_rtol: float = 1e-12,
    k0: int = 8,
) -> Allocation:
    """The rank-rule greedy allocation from positions, evaluating few pairs (module docs).

    Parameters
    ----------
    positions : array_like, shape (R, 2) or (R, 3)
    perimeters : sequence of Perimeter
    v_max : float or array_like, shape (R,)
    robot_ids : sequence of str or None
    tables : SplineTables
        Polynomial forms for the batched closest-point search.
    length, team, count_self, current, tie_rtol : optional
        As in :func:`perimctl.allocate_robots` and :func:`perimctl.greedy_allocation`.
    k0 : int
        Perimeters evaluated per robot to begin with (doubled as needed).

    Returns
    -------
    Allocation
        The assignment, slots and utilities of ``allocate_robots(..., method="rank")``;
        sparse ``efficiency``, certain prefix of ``visiting_order``, no ``entry_points``.
    """
    x = check_positions(positions)
    pids = check_perimeters(perimeters)
    attr = "polyline_length" if length == "polyline" else "length"
    L = _check_lengths([float(getattr(p, attr)) for p in perimeters], pids)
    R = x.shape[0]
    v = _check_v_max(v_max, R)
    rids = _ids(robot_ids, R, "R", "robot_ids")
    team = canonical_team(team)
    cur = _current_index(current, R, pids)
    pairs = _Pairs(x, perimeters, tables)
    k = max(1, int(k0))
    while True:
        pairs.grow(k)
        out = _rank(pairs, L, v, cur, team, count_self, tie_rtol)
        if out is not None:
            break
        k *= 2
    assigned, slot, utility, ce1, bound1 = out
    return _result(rids, pids, assigned, slot, utility, ce1, bound1, pairs, team, count_self)


def _rank(
    pairs: _Pairs,
    L: NDArray,
    v: NDArray,
    cur: NDArray,
    team: Team,
    count_self: bool,
    tol: float,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray] | None:
    """The two phases of the rank rule on the evaluated pairs, or None if ``k`` is short."""
    R, P = pairs.x.shape[0], pairs.P
    cols, d = pairs.cols, pairs.d
    Lc = L[cols]
    base = v[:, None] * (Lc / (d + Lc))  # as the dense rule: C_e per unit team factor
    ce1 = 1.0 * base  # N = 1 (the dense rule's factor 1.0 times the same product)
    Lmax = float(L.max()) if P else 0.0
    bound1 = v * (Lmax / (pairs.next_lb + Lmax))  # C_e (N = 1) of any unevaluated pair
    incumbent = cols == cur[:, None]
    # inverse index: the (row, position) entries of every column
    flat = cols.ravel()
    order = np.argsort(flat, kind="stable")
    starts = np.searchsorted(flat[order], np.arange(P + 1))
    rows_of = order // max(cols.shape[1], 1)
    pos_of = order % max(cols.shape[1], 1)

    def entries(p: int) -> tuple[NDArray, NDArray]:
        s = slice(starts[p], starts[p + 1])
        return rows_of[s], pos_of[s]

    assigned = np.full(R, -1, dtype=np.int64)
    slot = np.full(R, -1, dtype=np.int64)
    utility = np.zeros(R)
    counts = np.zeros(P, dtype=np.int64)
    free = np.ones(R, dtype=bool)

    def pick(vals: NDArray, rowmax: NDArray, bound: NDArray) -> tuple[int, int, int] | None:
        m = rowmax.max()
        thr = m - tol * abs(m)
        bf = bound[free]
        if bf.size and bf.max() >= thr:
            return None  # an unevaluated pair may be in the tie window: evaluate more
        r = int(np.argmax(rowmax >= thr))
        pos = np.flatnonzero(vals[r] >= thr)
        c = cols[r, pos]
        inc = pos[incumbent[r, pos]]
        j = int(inc[0]) if inc.size else int(pos[np.argmin(c)])
        return r, j, int(cols[r, j])

    if P and R:  # phase one: every perimeter one robot while robots remain
        vals = ce1.copy()
        rowmax = vals.max(axis=1)
        for _ in range(min(R, P)):
            got = pick(vals, rowmax, bound1)
            if got is None:
                return None
            r, j, p = got
            assigned[r], slot[r], utility[r] = p, 0, ce1[r, j]
            counts[p] += 1
            free[r] = False
            vals[r] = -np.inf
            rowmax[r] = -np.inf
            rr, pp = entries(p)
            vals[rr, pp] = -np.inf
            rowmax[rr] = vals[rr].max(axis=1)
    rest = np.flatnonzero(assigned < 0) if P else np.zeros(0, dtype=np.int64)
    if rest.size:  # phase two: the others choose with N counting the robots there
        fac = _team_factor(counts, team, count_self)
        vals = np.where(free[:, None], fac[cols] * base, -np.inf)
        rowmax = vals.max(axis=1)
        unit = v * (Lmax / (pairs.next_lb + Lmax))
        for _ in range(rest.size):
            got = pick(vals, rowmax, float(fac.max()) * unit)
            if got is None:
                return None
            r, j, p = got
            assigned[r], slot[r], utility[r] = p, counts[p], vals[r, j]
            counts[p] += 1
            free[r] = False
            vals[r] = -np.inf
            rowmax[r] = -np.inf
            fac[p] = _team_factor(counts[p : p + 1], team, count_self)[0]
            rr, pp = entries(p)
            keep = free[rr]
            vals[rr, pp] = np.where(keep, fac[p] * base[rr, pp], -np.inf)
            rowmax[rr] = vals[rr].max(axis=1)
    return assigned, slot, utility, ce1, bound1


def _result(
    rids: tuple[str, ...],
    pids: tuple[str, ...],
    assigned: NDArray,
    slot: NDArray,
    utility: NDArray,
    ce1: NDArray,
    bound1: NDArray,
    pairs: _Pairs,
    team: str,
    count_self: bool,
) -> Allocation:
    R, P = len(rids), len(pids)
    k = pairs.cols.shape[1]
    eff = _sp.csr_array(
        (ce1.ravel(), (np.repeat(np.arange(R), k), pairs.cols.ravel())), shape=(R, P)
    )
    order = np.take_along_axis(pairs.cols, _visiting_order(ce1), axis=1)  # by C_e, ties: index
    vals = np.take_along_axis(ce1, _visiting_order(ce1), axis=1)
    certain = vals > bound1[:, None] * (1.0 + 1e-9)  # above every unevaluated pair
    covered = np.zeros(P, dtype=bool)
    covered[assigned[assigned >= 0]] = True
    visiting = tuple(
        tuple(pids[j] for j in row[ok].tolist()) for row, ok in zip(order, certain, strict=True)
    )
    return Allocation(
        robot_ids=rids,
        perimeter_ids=pids,
        assignment=tuple(pids[p] if p >= 0 else None for p in assigned.tolist()),
        efficiency=eff,
        utility=np.asarray(utility, dtype=float),
        slot=tuple(int(s) for s in slot.tolist()),
        uncovered=tuple(pids[j] for j in np.flatnonzero(~covered).tolist()),
        visiting_order=visiting,
        strategy="greedy-rank",
        team=team,
        count_self=count_self,
    )


def sparse_reallocate(
    previous: Allocation,
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    events: Iterable[Any],
    *,
    v_max: ArrayLike,
    length: Literal["polyline", "spline"],
    tables: Any,
) -> Any:
    """:func:`perimctl.reallocate` (rank rule) through :func:`sparse_greedy`.

    The successors and outcomes are those of :func:`perimctl.reallocate_arrays`; a robot
    whose perimeter split follows the nearest piece (its exact distance to each piece).
    """
    from .reallocation import _outcomes, perimeter_successors

    pers = list(perimeters)
    x = check_positions(positions)
    pids = check_perimeters(pers)
    succ_map = perimeter_successors(previous.perimeter_ids, pids, events)
    succ: dict[str, tuple[str, ...]] = {
        p: tuple(succ_map.get(p, (p,) if p in pids else ())) for p in previous.perimeter_ids
    }
    col = {p: j for j, p in enumerate(pids)}
    batch = tables.batch(pers)
    robot_succ: list[str | None] = []
    for i, a in enumerate(previous.assignment):
        qs = succ.get(a, ()) if a is not None else ()
        if not qs:
            robot_succ.append(None)
        elif len(qs) == 1:
            robot_succ.append(qs[0])
        else:  # split: the nearest piece (first listed on a tie)
            slots = batch.slot[[col[q] for q in qs]]
            _, dist = batch.closest_point(slots, np.repeat(x[i : i + 1], len(qs), axis=0))
            robot_succ.append(qs[int(np.argmin(dist))])
    new = sparse_greedy(
        x, pers, v_max=v_max, robot_ids=previous.robot_ids, tables=tables, length=length,
        team=canonical_team(previous.team), count_self=previous.count_self, current=robot_succ,
    )  # fmt: skip
    return _outcomes(previous, new, succ, robot_succ)
