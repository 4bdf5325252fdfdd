"""The greedy allocation of a large team without every robot-perimeter distance (Sec. 3.2.4).

The rank rule of :func:`perimctl.greedy_allocation` needs, at every pick, the best
coverage efficiency :math:`C_e = f(N)\\, v\\, L / (d + L)` (Eq. 3.3-3.7) over the free
robots and open perimeters. :math:`C_e` falls with the distance :math:`d` to the entry
point, and :math:`d` is bounded below by the distance to a disc around the perimeter:
a B-spline lies in the convex hull of its control points, so every curve point is within
``reach`` (the largest distance of a control point from their mean) of the mean. Each
robot's exact closest points (the algorithm of :meth:`perimctl.Perimeter.closest_point`)
are first computed for its few perimeters with the nearest centres; each perimeter ``p``
then keeps a radius within which every free robot's pair has been evaluated, which bounds
the :math:`C_e` of all its other pairs (team factor, largest speed, its length, distance
at least the radius minus its reach). Before every pick, a perimeter whose bound reaches
the tie window of the best evaluated pair gets its radius widened (its robots inside
evaluated) until the bound is below it. So the picks, and hence the assignment, slots and
utilities, are those of the dense rule (Algorithm 5 in the rank form) exactly, while
only the pairs that can matter are evaluated: about ``4 R`` plus the robots near a
perimeter that the team factor makes attractive from afar (the printed Eq. 3.7 draws
robots to crowded perimeters, erratum ``ALC-3.7-N``), instead of ``R P``.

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
>>> pers = [pc.Perimeter(pc.circle(n=40, radius=1.0, center=(4.0 * j, 0.0)), name=f"P{j}",
...                      degree=3) for j in range(6)]
>>> x = np.array([[4.0 * j, -2.0] for j in range(8)])
>>> a = sparse_greedy(x, pers, v_max=0.5, robot_ids=None, tables=None, k0=2)
>>> d = pc.allocate_robots(x, pers, v_max=0.5)
>>> a.assignment == d.assignment, a.slot == d.slot, bool(np.allclose(a.utility, d.utility))
(True, True, True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import sparse as _sp
from scipy.spatial import cKDTree

from .efficiency import (
    AllocationError,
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


class _Lazy:
    """Exact distances of the robot-perimeter pairs evaluated so far, and what bounds the rest.

    Every pair ``(r, p)`` with ``|x_r - c_p| <= radius[p]`` has been evaluated (and a few
    more: each robot's nearest centres, the seed). Any other pair of column ``p`` is at
    least ``radius[p] - reach[p]`` from its entry point.
    """

    def __init__(
        self, x: NDArray, perimeters: Sequence[Any], tables: Any, L: NDArray, v: NDArray
    ) -> None:
        self.x = x
        self.v = v
        self.P = len(perimeters)
        self.L = L
        self.centre, self.reach = _discs(perimeters)
        self.robots = cKDTree(x)
        self.centres = cKDTree(self.centre)
        self.perimeters = list(perimeters)
        self.batch = None if tables is None else tables.batch(self.perimeters)
        self.radius = self.reach.copy()  # nothing guaranteed yet (no robot is closer)
        self.entries: list[dict[int, float]] = [{} for _ in range(x.shape[0])]  # r: {p: d}
        self.base: list[dict[int, float]] = [{} for _ in range(x.shape[0])]  # r: {p: C_e / f}
        self.col_rows: list[list[int]] = [[] for _ in range(self.P)]

    def evaluate(self, rows: NDArray, cols: NDArray) -> list[tuple[int, int]]:
        """Evaluate the pairs not known yet; returns the new ``(r, p)``."""
        new = [
            (r, p)
            for r, p in zip(rows.tolist(), cols.tolist(), strict=True)
            if p not in self.entries[r]
        ]
        new = list(dict.fromkeys(new))
        if not new:
            return []
        rr = np.array([r for r, _ in new], dtype=np.intp)
        pp = np.array([p for _, p in new], dtype=np.intp)
        if self.batch is None:  # each perimeter's own closest-point query (as allocate_robots)
            dist = np.empty(rr.size)
            order = np.argsort(pp, kind="stable")
            cuts = np.flatnonzero(np.diff(pp[order])) + 1
            for grp in np.split(order, cuts):
                cp = self.perimeters[int(pp[grp[0]])].closest_point(self.x[rr[grp]])
                dist[grp] = np.asarray(cp.distance, dtype=float).reshape(-1)
        else:  # one batched query (as the policies' reallocation)
            _, dist = self.batch.closest_point(self.batch.slot[pp], self.x[rr])
        base = self.v[rr] * (self.L[pp] / (dist + self.L[pp]))  # as the dense rule computes it
        for (r, p), d, b in zip(new, dist.tolist(), base.tolist(), strict=True):
            self.entries[r][p] = d
            self.base[r][p] = b
            self.col_rows[p].append(r)
        return new

    def seed(self, k: int) -> None:
        """Each robot's ``k`` nearest centres."""
        k = min(k, self.P)
        _, cols = self.centres.query(self.x, k=k)
        cols = np.asarray(cols, dtype=np.intp).reshape(self.x.shape[0], k)
        self.evaluate(np.repeat(np.arange(self.x.shape[0]), k), cols.ravel())

    def widen(self, cols: NDArray, radii: NDArray, free: NDArray) -> list[tuple[int, int]]:
        """Guarantee ``radii`` for ``cols`` (evaluating the free robots within them)."""
        rows_l: list[int] = []
        cols_l: list[int] = []
        for p, rad in zip(cols.tolist(), radii.tolist(), strict=True):
            inside = self.robots.query_ball_point(self.centre[p], rad)
            inside = [r for r in inside if free[r]]
            rows_l += inside
            cols_l += [p] * len(inside)
            self.radius[p] = max(self.radius[p], rad)
        return self.evaluate(np.array(rows_l, dtype=np.intp), np.array(cols_l, dtype=np.intp))

    def upper(self, fac: NDArray, vmax: float) -> NDArray:
        """Upper bound of the C_e of every column's unevaluated pairs (team factor ``fac``)."""
        lb = np.maximum(self.radius - self.reach, 0.0)
        return fac * (vmax * (self.L / (lb + self.L)))

    def radius_for(self, cols: NDArray, fac: NDArray, vmax: float, thr: float) -> NDArray:
        """Radii beyond which column ``cols``' pairs are below ``thr`` (with a margin)."""
        L = self.L[cols]
        grow = 2.0 * self.radius[cols] - self.reach[cols] + L  # at least double the reach
        if not (np.isfinite(thr) and thr > 0):
            return grow
        d = L * (fac[cols] * vmax / (0.5 * thr) - 1.0)  # fac v L / (d + L) = thr / 2
        return np.maximum(np.maximum(d, 0.0) + self.reach[cols], grow)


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
    k0: int = 4,
    phase_two: str = "frozen",
) -> Allocation:
    """The rank-rule greedy allocation from positions, evaluating few pairs (module docs).

    Parameters
    ----------
    positions : array_like, shape (R, 2) or (R, 3)
    perimeters : sequence of Perimeter
    v_max : float or array_like, shape (R,)
    robot_ids : sequence of str or None
    tables : SplineTables or None
        Polynomial forms for one batched closest-point search (the distances of
        :func:`perimctl.reallocate` through a policy), or None: each perimeter's own
        :meth:`~perimctl.Perimeter.closest_point` (those of :func:`perimctl.allocate_robots`;
        the two agree to rounding, ~1e-15 m).
    length, team, count_self, current, tie_rtol, phase_two : optional
        As in :func:`perimctl.allocate_robots` and :func:`perimctl.greedy_allocation`.
    k0 : int
        Nearest perimeters evaluated per robot to begin with.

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
    if phase_two not in ("frozen", "sequential"):
        raise AllocationError("phase_two", f"must be 'frozen' or 'sequential', got {phase_two!r}")
    cur = _current_index(current, R, pids)
    lazy = _Lazy(x, perimeters, tables, L, v)
    if R and lazy.P:
        lazy.seed(max(1, int(k0)))
    frozen = phase_two == "frozen"
    assigned, slot, utility = _rank(lazy, v, cur, team, count_self, tie_rtol, frozen)
    alloc = _result(rids, pids, assigned, slot, utility, v, lazy, team, count_self)
    return dataclasses.replace(alloc, phase_two=phase_two)


def _rank(
    lazy: _Lazy,
    v: NDArray,
    cur: NDArray,
    team: Team,
    count_self: bool,
    tol: float,
    frozen: bool = True,
) -> tuple[NDArray, NDArray, NDArray]:
    """The two phases of the rank rule, evaluating pairs as the bounds require.

    ``frozen``: phase two as :func:`perimctl.greedy_allocation`'s ``phase_two="frozen"``
    (every remaining robot chooses with the team factors of phase one; slots in the order of
    the chosen values, best first, then robot), else ``"sequential"`` (factors updated after
    every pick).
    """
    R, P = lazy.x.shape[0], lazy.P
    vmax = float(v.max()) if R else 0.0
    assigned = np.full(R, -1, dtype=np.int64)
    slot = np.full(R, -1, dtype=np.int64)
    utility = np.zeros(R)
    counts = np.zeros(P, dtype=np.int64)
    free = np.ones(R, dtype=bool)
    open_ = np.ones(P, dtype=bool)  # phase one: perimeters without a robot
    fac = np.ones(P)
    phase_one = True
    rowmax = np.full(R, -np.inf)
    rowarg = np.full(R, -1, dtype=np.int64)  # the column of each row's maximum

    def value(r: int, p: int) -> float:
        b = lazy.base[r][p]  # C_e per unit team factor (the N = 1 value of phase one)
        return b if phase_one else float(fac[p] * b)

    def refresh(r: int) -> None:
        best, arg = -np.inf, -1
        if free[r]:
            for p in lazy.base[r]:
                if open_[p]:
                    val = value(r, p)
                    if val > best or (val == best and p < arg):
                        best, arg = val, p
        rowmax[r], rowarg[r] = best, arg

    def column_changed(p: int) -> None:
        """Column ``p`` closed (phase one) or its team factor changed (phase two)."""
        for q in lazy.col_rows[p]:
            if not free[q]:
                continue
            if open_[p]:
                val = value(q, p)
                if val > rowmax[q]:
                    rowmax[q], rowarg[q] = val, p
                    continue
            if rowarg[q] == p:
                refresh(q)

    for r in range(R):
        refresh(r)
    n_picks = min(R, P) if P else 0
    later: list[tuple[float, int, int]] = []  # frozen phase two: (-value, robot, perimeter)
    for n in range(R if P else 0):
        if phase_one and n == n_picks:  # phase two: every perimeter, N counts the robots
            phase_one = False
            open_[:] = True
            fac = _team_factor(counts, team, count_self)
            for r in np.flatnonzero(free).tolist():
                refresh(r)
        while True:  # make sure no unevaluated pair reaches the tie window
            m = float(rowmax.max())
            thr = m - tol * abs(m)
            U = np.where(open_, lazy.upper(fac, vmax), -np.inf)
            short = np.flatnonzero(U >= thr) if np.isfinite(m) else np.flatnonzero(open_)
            if short.size == 0:
                break
            added = lazy.widen(short, lazy.radius_for(short, fac, vmax, thr), free)
            for r in {r for r, _ in added}:
                refresh(r)
        if frozen and not phase_one:
            # the row of the largest value is certain (no unevaluated pair reaches its tie
            # window); it chooses alone, as each remaining robot does in the dense rule
            r = int(np.argmax(rowmax))
            cands = sorted(p for p in lazy.base[r] if value(r, p) >= thr)
            inc = [p for p in cands if p == cur[r]]
            p = inc[0] if inc else cands[0]
            later.append((-value(r, p), r, p))
            free[r] = False
            rowmax[r] = -np.inf
            continue
        r = int(np.argmax(rowmax >= thr))  # the lowest row with a candidate
        cands = sorted(p for p in lazy.base[r] if open_[p] and value(r, p) >= thr)
        inc = [p for p in cands if p == cur[r]]
        p = inc[0] if inc else cands[0]
        assigned[r], slot[r] = p, counts[p]
        utility[r] = value(r, p)
        counts[p] += 1
        free[r] = False
        rowmax[r] = -np.inf
        if phase_one:
            open_[p] = False
        else:
            fac[p] = _team_factor(counts[p : p + 1], team, count_self)[0]
        column_changed(p)
    for neg, r, p in sorted(later):  # slots in the order the rank rule serves them
        assigned[r], slot[r], utility[r] = p, counts[p], -neg
        counts[p] += 1
    return assigned, slot, utility


def _result(
    rids: tuple[str, ...],
    pids: tuple[str, ...],
    assigned: NDArray,
    slot: NDArray,
    utility: NDArray,
    v: NDArray,
    lazy: _Lazy,
    team: str,
    count_self: bool,
) -> Allocation:
    R, P, L = len(rids), len(pids), lazy.L
    rows, cols, ce = [], [], []
    for r, ent in enumerate(lazy.entries):
        for p, d in ent.items():
            rows.append(r)
            cols.append(p)
            ce.append(v[r] * (L[p] / (d + L[p])))
    eff = _sp.csr_array((np.array(ce), (np.array(rows), np.array(cols))), shape=(R, P))
    eff.sort_indices()
    # the certain prefix of each visiting order: above the bound of every unevaluated pair
    kq = min(P, max((len(e) for e in lazy.entries), default=0) + 1)
    visiting: list[tuple[str, ...]] = []
    if R and P:
        dc, near = lazy.centres.query(lazy.x, k=kq)
        dc = np.asarray(dc).reshape(R, kq)
        near = np.asarray(near).reshape(R, kq)
        Lmax, reach = float(L.max()), float(lazy.reach.max())
        for r in range(R):
            ent = lazy.entries[r]
            out = [j for j in range(kq) if int(near[r, j]) not in ent]
            dnext = float(dc[r, out[0]]) if out else (np.inf if len(ent) == P else dc[r, -1])
            bound = v[r] * (Lmax / (max(dnext - reach, 0.0) + Lmax))
            cs = np.array(sorted(ent), dtype=np.intp)
            vals = v[r] * (L[cs] / (np.array([ent[c] for c in cs.tolist()]) + L[cs]))
            order = cs[_visiting_order(vals[None, :])[0]]
            vs = vals[_visiting_order(vals[None, :])[0]]
            visiting.append(tuple(pids[j] for j in order[vs > bound * (1.0 + 1e-9)].tolist()))
    else:
        visiting = [()] * R
    covered = np.zeros(P, dtype=bool)
    covered[assigned[assigned >= 0]] = True
    return Allocation(
        robot_ids=rids,
        perimeter_ids=pids,
        assignment=tuple(pids[p] if p >= 0 else None for p in assigned.tolist()),
        efficiency=eff,
        utility=np.asarray(utility, dtype=float),
        slot=tuple(int(s) for s in slot.tolist()),
        uncovered=tuple(pids[j] for j in np.flatnonzero(~covered).tolist()),
        visiting_order=tuple(visiting),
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
        phase_two=getattr(previous, "phase_two", "frozen"),
    )  # fmt: skip
    return _outcomes(previous, new, succ, robot_succ)
