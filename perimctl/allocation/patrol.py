"""Patrol policies: robots that visit several perimeters in turn (more perimeters than robots).

With fewer robots than perimeters the allocation of Sec. 3.2.4 leaves perimeters
*uncovered*. A patrol policy gives every robot a cyclic plan of perimeters: it follows
one for a lap (or ``lap_fraction`` of one: its visited knot samples, Sec. 3.3.5), then
transits to the next perimeter of its plan and tracks that one, and so on. Plans are recomputed at
every merge and split. With at least as many robots as perimeters nothing is left
uncovered and a patrol policy behaves as :class:`perimctl.GreedyAllocation` without swaps.

Two plans:

``"sequence"`` (:class:`PatrolAllocation` default; the thesis's visiting sequence
executed as such)
    The thesis lets each robot rank the perimeters by coverage efficiency (its *visiting
    sequence*, Sec. 3.2.2-3.2.4, :attr:`Allocation.visiting_order`) but only ever uses
    the first entry. Here the greedy allocation gives each robot its first perimeter,
    every uncovered perimeter goes to the robot with the highest :math:`C_e` for it
    (Eq. 3.3-3.7 from the positions at the (re)allocation), and each robot visits its
    perimeters in decreasing :math:`C_e`, cyclically. It keeps the thesis's criterion
    and shows what executing it costs: :math:`C_e` orders by size and distance from
    where the robot *was*, not by a path.
``"tour"`` (the cyclic strategy of the patrolling literature)
    One closed tour through all perimeters (nearest-neighbour construction improved by
    2-opt over the perimeter centres), and the robots spread evenly along it (start
    perimeters at equal shares of the tour's cost, lap lengths plus gaps, matched to the
    robots by :func:`scipy.optimize.linear_sum_assignment`); every robot follows the tour
    in the same direction. For one agent the cyclic strategy on a shortest tour is optimal
    for the worst idleness, and for several agents spread along it, it stays within a
    small factor of the optimum (Chevaleyre, "Theoretical analysis of the multi-agent
    patrolling problem", IAT 2004): the well-founded baseline.

Examples
--------
>>> import numpy as np, perimctl as pc
>>> from perimctl.allocation.testing import AnalyticCircle as C
>>> pers = [C(f"P{j}", (6.0 * j, 0.0), 1.0, n_knots=24) for j in range(4)]
>>> x = np.array([[0.0, -2.0], [18.0, -2.0]])
>>> seq = pc.PatrolAllocation()                     # plan="sequence"
>>> seq.allocate(x, pers, robot_ids=("a", "b"), v_max=0.5).assignment
('P0', 'P3')
>>> seq.plan_of(0), seq.plan_of(1)                  # each its nearest (highest C_e) share
(('P0', 'P1'), ('P3', 'P2'))
>>> tour = pc.PatrolAllocation(plan="tour")
>>> tour.allocate(x, pers, robot_ids=("a", "b"), v_max=0.5).assignment
('P0', 'P2')
>>> tour.plan_of(0), tour.plan_of(1)                # one tour, the robots half of it apart
(('P0', 'P1', 'P2', 'P3'), ('P2', 'P3', 'P0', 'P1'))
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from .efficiency import AllocationError, PerimeterLike, check_positions
from .exit_table import ExitPointTable
from .greedy import Allocation
from .policy import AllocationBase, GreedyAllocation
from .reallocation import PerimeterEventLike, Reallocation, _outcomes
from .swap import SwapDecision
from .visited import VisitedSamples

__all__ = ["PatrolAllocation", "patrol_tour"]

Plan = Literal["sequence", "tour"]


def _centres(perimeters: Sequence[PerimeterLike]) -> tuple[NDArray, NDArray]:
    """Centre (mean knot sample) and radius (largest sample distance) of each perimeter."""
    c = np.array([np.asarray(p.samples, dtype=float).mean(axis=0) for p in perimeters])
    r = np.array(
        [np.hypot(*(np.asarray(p.samples, dtype=float) - ci).T).max()
         for p, ci in zip(perimeters, c, strict=True)]
    )  # fmt: skip
    return c.reshape(-1, 2), r


def patrol_tour(centres: ArrayLike, *, neighbours: int = 8, passes: int = 20) -> list[int]:
    """A short closed tour through points: nearest neighbour, then 2-opt (neighbour lists).

    Parameters
    ----------
    centres : array_like, shape (P, 2)
    neighbours : int
        2-opt tries to join each point to its nearest ``neighbours`` only (O(P k) a pass).
    passes : int
        At most this many improving passes.

    Returns
    -------
    list of int
        A cyclic order starting at index 0.

    Examples
    --------
    >>> from perimctl.allocation.patrol import patrol_tour
    >>> patrol_tour([[0, 0], [10, 10], [10, 0], [0, 10]])
    [0, 2, 1, 3]
    """
    x = np.asarray(centres, dtype=float).reshape(-1, 2)
    n = x.shape[0]
    if n <= 3:
        return list(range(n))
    tree = cKDTree(x)
    k = min(n, neighbours + 1)
    _, near = tree.query(x, k=k)
    left = np.ones(n, dtype=bool)
    tour = [0]
    left[0] = False
    for _ in range(n - 1):  # nearest neighbour (widening the query when the near are taken)
        cur = tour[-1]
        nxt = next((int(j) for j in near[cur] if left[j]), -1)
        if nxt < 0:
            cand = np.flatnonzero(left)
            nxt = int(cand[np.argmin(np.hypot(*(x[cand] - x[cur]).T))])
        tour.append(nxt)
        left[nxt] = False

    def d(a: int, b: int) -> float:
        return float(np.hypot(*(x[a] - x[b])))

    pos = np.empty(n, dtype=np.intp)
    for _ in range(passes):
        improved = False
        pos[tour] = np.arange(n)
        for i in range(n):
            a, b = tour[i], tour[(i + 1) % n]
            for c in near[a][1:]:
                j = int(pos[c])
                if j in (i, (i + 1) % n):
                    continue
                cc, dd = tour[j], tour[(j + 1) % n]
                if dd == a:
                    continue
                if d(a, cc) + d(b, dd) < d(a, b) + d(cc, dd) - 1e-12:
                    lo, hi = (i + 1, j) if i < j else (j + 1, i)
                    tour[lo : hi + 1] = tour[lo : hi + 1][::-1]
                    pos[tour] = np.arange(n)
                    improved = True
                    break
        if not improved:
            break
    s = tour.index(0)
    return tour[s:] + tour[:s]


@dataclass(frozen=True, kw_only=True)
class PatrolAllocation(AllocationBase):
    """Patrol policy: every robot covers several perimeters in turn (module docs).

    Parameters
    ----------
    plan : {"sequence", "tour"}
        ``"sequence"`` (default): the thesis's visiting sequence (decreasing coverage
        efficiency) over the perimeters given to each robot; ``"tour"``: one shortest
        tour, robots spread evenly along it (the cyclic strategy).
    lap_fraction : float
        Fraction of a lap (visited knot samples) a robot covers before it may leave
        (> 0; 1 = a whole lap) before it leaves for its next perimeter.
    method, length, team : optional
        Of the greedy allocation that gives every robot its first perimeter
        (:class:`perimctl.GreedyAllocation`).

    Notes
    -----
    The plan of a run lives in the policy (one policy object per world): :meth:`allocate`
    makes it, :meth:`reset` returns to it at the start of every run, :meth:`reallocate`
    remakes it at merges and splits.
    """

    plan: Plan = "sequence"
    lap_fraction: float = 1.0
    method: Literal["rank", "list"] = "rank"
    length: Literal["polyline", "spline"] = "polyline"
    team: Any = "multiply"
    _state: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.plan not in ("sequence", "tour"):
            raise AllocationError("plan", f"must be 'sequence' or 'tour', got {self.plan!r}")
        lf = self.lap_fraction
        if isinstance(lf, bool) or not isinstance(lf, (int, float)) or not (
            np.isfinite(lf) and lf > 0
        ):  # fmt: skip
            raise AllocationError("lap_fraction", f"must be a number > 0, got {lf!r}")
        object.__setattr__(self, "lap_fraction", float(lf))
        # the greedy allocation of every robot's first perimeter (it validates method,
        # length and team)
        self._state["greedy"] = GreedyAllocation(
            method=self.method, length=self.length, team=self.team, exit_swaps=False
        )

    @property
    def _greedy(self) -> GreedyAllocation:
        g: GreedyAllocation = self._state["greedy"]
        return g

    @property
    def every_knot(self) -> bool:
        """The simulator asks :meth:`decide_swap` at every knot, not only at exit points."""
        return True

    @property
    def exit_swaps(self) -> bool:
        """Robots leave their perimeters at exit points (the simulator asks :meth:`decide_swap`)."""
        return True

    def __copy__(self) -> PatrolAllocation:
        return dataclasses.replace(self)

    def __deepcopy__(self, memo: dict[int, object]) -> PatrolAllocation:
        return dataclasses.replace(self)

    def reset(self) -> None:
        """Back to the plan made by :meth:`allocate` (the simulator calls it every run)."""
        self._greedy.reset()
        self._state["plans"] = self._state.get("initial")

    def plan_of(self, robot: int) -> tuple[str, ...]:
        """The cyclic plan of robot ``robot`` (index), empty without one."""
        plans = self._state.get("plans")
        return () if plans is None else tuple(plans[robot])

    # ------------------------------------------------------------- plans

    def _plans(
        self, alloc: Allocation, x: NDArray, perimeters: Sequence[PerimeterLike], v_max: Any
    ) -> list[tuple[str, ...]] | None:
        R, P = x.shape[0], len(perimeters)
        if R >= P or R == 0:
            return None  # nothing left uncovered: no patrol
        ids = [p.name for p in perimeters]
        col = {p: j for j, p in enumerate(ids)}
        first = [col[a] if a is not None else -1 for a in alloc.assignment]
        centre, radius = _centres(perimeters)
        if self.plan == "tour":
            return self._tour_plans(first, centre, radius, perimeters, x, ids)
        # the sequence: uncovered perimeters to the robot of highest C_e, decreasing C_e
        v = np.broadcast_to(np.asarray(v_max, dtype=float), (R,))
        L = np.array([float(p.polyline_length) for p in perimeters])
        own: list[list[int]] = [[f] if f >= 0 else [] for f in first]
        taken = {f for f in first if f >= 0}
        rest = [j for j in range(P) if j not in taken]
        if rest:
            near = cKDTree(x).query(centre[rest], k=min(R, 8))[1].reshape(len(rest), -1)
            for j, cands in zip(rest, near, strict=True):
                d = np.array([_distance(perimeters[j], x[r]) for r in cands])
                ce = v[cands] * (L[j] / (d + L[j]))
                own[int(cands[int(np.argmax(ce))])].append(j)
        plans = []
        for r in range(R):
            js = own[r]
            if len(js) > 1:
                d = np.array([_distance(perimeters[j], x[r]) for j in js])
                ce = v[r] * (L[js] / (d + L[js]))
                order = [js[0]] + [js[1:][i] for i in np.argsort(-ce[1:], kind="stable")]
                js = order
            plans.append(tuple(ids[j] for j in js))
        return plans

    def _tour_plans(
        self,
        first: list[int],
        centre: NDArray,
        radius: NDArray,
        perimeters: Sequence[PerimeterLike],
        x: NDArray,
        ids: list[str],
    ) -> list[tuple[str, ...]]:
        R, P = x.shape[0], len(perimeters)
        tour = patrol_tour(centre)
        L = np.array([float(p.polyline_length) for p in perimeters])
        nxt = np.roll(np.array(tour), -1)
        gap = np.maximum(
            np.hypot(*(centre[tour] - centre[nxt]).T) - radius[tour] - radius[nxt], 0.0
        )
        cost = self.lap_fraction * L[tour] + gap  # a tour stop: its lap share, then the gap
        cum = np.concatenate(([0.0], np.cumsum(cost)))[:-1]
        total = float(cost.sum())
        # start stops at equal shares of the tour, matched to the robots by distance
        starts = [int(np.searchsorted(cum, total * k / R, side="right") - 1) for k in range(R)]
        starts = sorted(set(starts))
        while len(starts) < R:  # (stops of long perimeters absorb several shares)
            starts = sorted(set(starts) | {next(i for i in range(P) if i not in starts)})
        dist = np.hypot(x[:, None, 0] - centre[tour][starts][None, :, 0],
                        x[:, None, 1] - centre[tour][starts][None, :, 1])  # fmt: skip
        rows, cols = linear_sum_assignment(dist)
        plans: list[tuple[str, ...]] = [()] * R
        for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
            s = starts[c]
            plans[r] = tuple(ids[tour[(s + i) % P]] for i in range(P))
        return plans

    def _with_plans(self, alloc: Allocation, plans: list[tuple[str, ...]] | None) -> Allocation:
        if plans is None:
            return alloc
        return _assigned(alloc, tuple(p[0] for p in plans))

    # ------------------------------------------------------------- the protocol

    def allocate(
        self,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        *,
        robot_ids: Sequence[str] | None = None,
        v_max: ArrayLike,
    ) -> Allocation:
        """Each robot's first perimeter and plan (the plan is kept for the runs).

        Returns
        -------
        Allocation
            The greedy allocation, with each robot's first plan entry as its perimeter.
        """
        pers = list(perimeters)
        alloc = self._greedy.allocate(positions, pers, robot_ids=robot_ids, v_max=v_max)
        x = check_positions(positions)
        plans = self._plans(alloc, x, pers, v_max)
        self._state["initial"] = self._state["plans"] = plans
        return self._with_plans(alloc, plans)

    def reallocate(
        self,
        previous: Allocation,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        events: Iterable[PerimeterEventLike] = (),
        *,
        v_max: ArrayLike,
    ) -> Reallocation:
        """After merges and splits: each robot keeps its successor perimeter, plans remade."""
        pers = list(perimeters)
        r = self._greedy.reallocate(previous, positions, pers, events, v_max=v_max)
        x = check_positions(positions)
        base = r.allocation
        keep = tuple(
            s if s is not None else a
            for s, a in zip(r.robot_successor, base.assignment, strict=True)
        )
        alloc = _assigned(base, keep)
        plans = self._plans(alloc, x, pers, v_max)
        if plans is not None:  # the plan starts from where each robot is going now
            plans = [_rotate(p, a) for p, a in zip(plans, keep, strict=True)]
        self._state["plans"] = plans
        return _outcomes(previous, alloc, dict(r.successors), r.robot_successor)

    def may_swap(
        self,
        perimeter: str,
        counts: Mapping[str, int],
        perimeters: Mapping[str, PerimeterLike] | Sequence[PerimeterLike],
    ) -> bool:
        """Whether robots may leave their perimeters (only while there is a plan)."""
        return self._state.get("plans") is not None

    def decide_swap(
        self,
        visited: VisitedSamples,
        position: ArrayLike,
        perimeters: Mapping[str, PerimeterLike] | Sequence[PerimeterLike],
        exits: ExitPointTable,
        counts: Mapping[str, int],
        *,
        v_max: float,
        robot: int | None = None,
    ) -> SwapDecision | None:
        """Leave for the next perimeter of the plan once ``lap_fraction`` of this one is done.

        ``robot``: the robot's team index (the simulator passes it). A swap as soon as the
        robot has covered ``lap_fraction`` of its perimeter (its visited knot samples,
        laps included); it then transits to the closest point of the next perimeter of its
        plan (``entry_index``: the exit point paired with it, for information). The
        simulator asks at every knot (:attr:`every_knot`).
        """
        plans = self._state.get("plans")
        if plans is None or robot is None:
            return None
        own = visited.perimeter
        plan = plans[robot]
        nxt = _next(plan, own)
        if nxt is None or nxt == own:
            return None
        covered = visited.laps + float(np.count_nonzero(visited.mask)) / visited.n_samples
        if covered < self.lap_fraction:
            return None
        names = perimeters if isinstance(perimeters, Mapping) else {p.name: p for p in perimeters}
        if nxt not in names:
            return None
        j = -1
        d = float(_distance(names[nxt], np.asarray(position, dtype=float)))
        if exits is not None and nxt in exits.perimeter_ids and own in exits.perimeter_ids:
            j = exits.between(own, nxt).index_on(nxt)
        return SwapDecision(
            swap=True, own_perimeter=own, other_perimeter=nxt, own_efficiency=0.0,
            other_efficiency=0.0, own_unvisited_length=None,
            other_length=float(names[nxt].polyline_length), other_distance=d,
            n_own=int(counts.get(own, 1)), n_other=int(counts.get(nxt, 0)), entry_index=j,
        )  # fmt: skip


def _assigned(alloc: Allocation, assignment: tuple[str | None, ...]) -> Allocation:
    """``alloc`` with another assignment (and the perimeters it leaves uncovered)."""
    on = set(assignment)
    return dataclasses.replace(
        alloc,
        assignment=assignment,
        uncovered=tuple(p for p in alloc.perimeter_ids if p not in on),
    )


def _next(plan: Sequence[str], own: str) -> str | None:
    """The perimeter after ``own`` in a cyclic plan (the first one if ``own`` is not in it)."""
    if not plan:
        return None
    try:
        return plan[(list(plan).index(own) + 1) % len(plan)]
    except ValueError:
        return plan[0]


def _rotate(plan: tuple[str, ...], first: str | None) -> tuple[str, ...]:
    """``plan`` starting at ``first`` (inserted in front if it is not in the plan)."""
    if first is None:
        return plan
    if first in plan:
        i = plan.index(first)
        return plan[i:] + plan[:i]
    return (first, *plan)


def _distance(perimeter: PerimeterLike, x: NDArray) -> float:
    """Distance of ``x`` to the perimeter (its closest point, Eq. 3.6)."""
    cp = perimeter.closest_point(np.asarray(x, dtype=float).reshape(1, 2))
    return float(np.asarray(cp.distance, dtype=float).reshape(-1)[0])
