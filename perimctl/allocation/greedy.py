"""Greedy task assignment by coverage efficiency (thesis Sec. 3.2.4, Algorithm 5).

Two phases. Phase one gives every perimeter one robot while robots remain (so with
fewer robots than perimeters some perimeters stay *uncovered*, listed explicitly in
the result). Phase two lets the remaining robots choose by coverage efficiency, with
:math:`N` counting the robots already allocated (Eq. 3.7). Ties are first come,
first served: the lower robot index wins (then the robot's current perimeter, then
the lower perimeter index).

Two readings of the thesis are implemented (erratum ``ALC-ALG5-ORDER``):

``method="rank"`` (default, the text of Sec. 3.2.4)
    For each perimeter the robots are ranked by :math:`C_e`; the greedy step takes
    the best (robot, perimeter) pair still open, i.e. the perimeter whose best free
    robot is best is served first. Independent of the robot list order except for
    ties; robots already on a curve (:math:`t_t = 0`) keep it, which is the
    Experiment 7 behaviour (only the robot nearest the new piece moves).
``method="list"`` (Algorithm 5 as printed)
    Robots in list order each take their best perimeter not yet assigned. The
    result depends on the order of the robot list: an early robot can take a
    perimeter another robot is already tracking.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .efficiency import (
    AllocationError,
    Team,
    _check_distances,
    _check_lengths,
    _check_v_max,
    _team_factor,
    canonical_team,
    coverage_efficiency,
)

__all__ = ["Allocation", "greedy_allocation"]

Method = Literal["rank", "list"]
PhaseTwo = Literal["frozen", "sequential"]
"""How phase two of Algorithm 5 counts :math:`N`: once from phase one, or after every robot."""
"""The greedy rule's order: best pair first (``"rank"``) or robot list order (``"list"``)."""


@dataclass(frozen=True, eq=False)
class Allocation:
    """Result of a task assignment (greedy or optimal).

    Attributes
    ----------
    robot_ids, perimeter_ids : tuple of str
    assignment : tuple of (str or None)
        Perimeter of each robot (``None``: no perimeter, only when there are none).
    efficiency : ndarray, shape (R, P)
        Coverage efficiency with nobody allocated (:math:`N = 1`): the matrix of
        phase one and of the visiting orders. For a large team a reference policy
        allocates from few pairs (:mod:`perimctl.allocation.sparse`): then a
        :class:`scipy.sparse.csr_array` of the pairs evaluated, and each
        :attr:`visiting_order` is the leading part that is certain.
    utility : ndarray, shape (R,)
        :math:`C_e` each robot obtained for its perimeter at the slot it took
        (0.0 for an unassigned robot); :attr:`objective` is their sum.
    slot : tuple of int
        How many robots were already on the perimeter when the robot joined
        (0 = phase one; -1 = unassigned).
    uncovered : tuple of str
        Perimeters nobody was assigned to (only when robots < perimeters).
    visiting_order : tuple of tuple of str
        For each robot all perimeters by decreasing :attr:`efficiency` (ties: lower
        perimeter index first; values within a relative ``1e-12`` of the next higher
        one count as tied, so the order does not depend on rounding).
    strategy : str
        ``"greedy-rank"``, ``"greedy-list"`` or ``"optimal"``.
    team : {"multiply", "divide"}
    count_self : bool
        The :math:`N` convention used (see :func:`perimctl.coverage_efficiency`);
        ``team`` is the canonical name (:func:`perimctl.canonical_team`).
    phase_two : {"frozen", "sequential"}
        How phase two counted :math:`N` (see :func:`perimctl.greedy_allocation`).
    entry_points : ndarray, shape (R, P, 2), optional
        Entry point (closest curve point) of each perimeter for each robot, when the
        allocation was made from positions (:func:`perimctl.allocate_robots`).

    Examples
    --------
    >>> import perimctl as pc
    >>> a = pc.greedy_allocation([10.0, 5.0], [[0.0, 4.0], [1.0, 0.0], [2.0, 3.0]], v_max=1.0,
    ...                          robot_ids=["red", "green", "blue"], perimeter_ids=["A", "B"])
    >>> a.assignment, a.perimeter_of("blue"), a.robots_on("A"), a.uncovered
    (('A', 'B', 'A'), 'A', ('red', 'blue'), ())
    """

    robot_ids: tuple[str, ...]
    perimeter_ids: tuple[str, ...]
    assignment: tuple[str | None, ...]
    efficiency: NDArray[np.float64]
    utility: NDArray[np.float64]
    slot: tuple[int, ...]
    uncovered: tuple[str, ...]
    visiting_order: tuple[tuple[str, ...], ...]
    strategy: str
    team: str = "multiply"
    count_self: bool = False
    entry_points: NDArray[np.float64] | None = None
    phase_two: str = "frozen"

    def _robot_index(self, robot: str | int) -> int:
        if isinstance(robot, (int, np.integer)) and not isinstance(robot, bool):
            if not 0 <= int(robot) < len(self.robot_ids):
                raise AllocationError(f"robots[{robot}]", "no such robot")
            return int(robot)
        try:
            return self.robot_ids.index(robot)
        except ValueError:
            raise AllocationError(f"robot {robot!r}", "is not in this allocation") from None

    def perimeter_of(self, robot: str | int) -> str | None:
        """Perimeter id assigned to ``robot`` (id or index)."""
        return self.assignment[self._robot_index(robot)]

    def robots_on(self, perimeter: str) -> tuple[str, ...]:
        """Robots assigned to ``perimeter``, in the order they joined it."""
        if perimeter not in self.perimeter_ids:
            raise AllocationError(f"perimeter {perimeter!r}", "is not in this allocation")
        on = [i for i, p in enumerate(self.assignment) if p == perimeter]
        on.sort(key=lambda i: (self.slot[i], i))
        return tuple(self.robot_ids[i] for i in on)

    @property
    def assignment_index(self) -> NDArray[np.int64]:
        """Perimeter index of each robot, -1 for none."""
        pos = {p: j for j, p in enumerate(self.perimeter_ids)}
        return np.array([pos.get(p, -1) for p in self.assignment], dtype=np.int64)  # type: ignore[arg-type]

    @property
    def counts(self) -> NDArray[np.int64]:
        """Number of robots on each perimeter, shape (P,)."""
        idx = self.assignment_index
        return np.bincount(idx[idx >= 0], minlength=len(self.perimeter_ids)).astype(np.int64)

    def target(self, robot: str | int) -> NDArray[np.float64] | None:
        """Entry point of the robot's assigned perimeter (``None`` if unknown or unassigned)."""
        i = self._robot_index(robot)
        j = int(self.assignment_index[i])
        if self.entry_points is None or j < 0:
            return None
        return self.entry_points[i, j].copy()

    @property
    def objective(self) -> float:
        """Sum of the :attr:`utility` of all robots (what the optimal baseline maximises)."""
        return float(np.sum(self.utility))

    def plot(self, ax=None):
        """Heat map of :attr:`efficiency` with the assignment marked; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        R, P = self.efficiency.shape
        im = ax.imshow(self.efficiency.reshape(R, P), aspect="auto", cmap="viridis")
        idx = self.assignment_index
        rows = np.flatnonzero(idx >= 0)
        ax.scatter(idx[rows], rows, marker="o", facecolors="none", edgecolors="red", s=200)
        ax.set_xticks(range(P), self.perimeter_ids)
        ax.set_yticks(range(R), self.robot_ids)
        ax.set_xlabel("perimeter")
        ax.set_ylabel("robot")
        ax.set_title(f"coverage efficiency ({self.strategy})")
        ax.figure.colorbar(im, ax=ax, label="$C_e$")
        return ax


def _ids(ids: Sequence[str] | None, n: int, prefix: str, what: str) -> tuple[str, ...]:
    if ids is None:
        return tuple(f"{prefix}{i}" for i in range(n))
    out = tuple(ids)
    if len(out) != n:
        raise AllocationError(what, f"has {len(out)} ids for {n} items")
    for i, x in enumerate(out):
        if not isinstance(x, str):
            raise AllocationError(f"{what}[{i}]", f"must be a str, got {x!r}")
    if len(set(out)) != n:
        dup = next(x for x in out if out.count(x) > 1)
        raise AllocationError(f"{what} {dup!r}", "appears twice")
    return out


def _current_index(
    current: Sequence[str | None] | None, n_robots: int, perimeter_ids: tuple[str, ...]
) -> NDArray[np.int64]:
    cur = np.full(n_robots, -1, dtype=np.int64)
    if current is None:
        return cur
    cur_list = list(current)
    if len(cur_list) != n_robots:
        raise AllocationError("current", f"has {len(cur_list)} entries for {n_robots} robots")
    pos = {p: j for j, p in enumerate(perimeter_ids)}
    for i, p in enumerate(cur_list):
        if p is None:
            continue
        if p not in pos:
            raise AllocationError(f"perimeter {p!r}", f"is unknown (current[{i}])")
        cur[i] = pos[p]
    return cur


def _pick(
    values: NDArray[np.float64], incumbent: NDArray[np.bool_], tie_rtol: float
) -> tuple[int, int]:
    """Best (row, column) of ``values``; near-ties: incumbent, lower row, lower column."""
    m = values.max()
    cand = values >= m - tie_rtol * abs(m)
    rr, cc = np.nonzero(cand)
    order = np.lexsort((cc, ~incumbent[rr, cc], rr))  # row first, then incumbent, then column
    k = order[0]
    return int(rr[k]), int(cc[k])


class _RankTable:
    """The masked value matrix of the rank rule with per-row maxima kept up to date.

    :func:`_pick` on the whole matrix costs O(R P) per pick; here a pick costs O(R + P)
    plus the rows whose maximum was in the changed column (the same picks: a row has a
    candidate exactly when its maximum is within the tie tolerance of the global one).
    """

    def __init__(self, vals: NDArray[np.float64]) -> None:
        self.vals = vals
        self.rowmax = vals.max(axis=1) if vals.shape[1] else np.full(vals.shape[0], -np.inf)

    def pick(self, incumbent: NDArray[np.bool_], tie_rtol: float) -> tuple[int, int]:
        m = self.rowmax.max()
        thr = m - tie_rtol * abs(m)
        r = int(np.argmax(self.rowmax >= thr))  # lowest row with a candidate
        cols = np.flatnonzero(self.vals[r] >= thr)
        inc = cols[incumbent[r, cols]]
        return r, int(inc[0] if inc.size else cols[0])  # incumbent, then lowest column

    def remove_row(self, r: int) -> None:
        self.vals[r, :] = -np.inf
        self.rowmax[r] = -np.inf

    def set_column(self, p: int, col: NDArray[np.float64]) -> None:
        old = self.vals[:, p].copy()
        self.vals[:, p] = col
        grow = col > self.rowmax
        self.rowmax[grow] = col[grow]
        stale = (old == self.rowmax) & (col < old)  # the row's maximum may have left
        if stale.any():
            self.rowmax[stale] = self.vals[stale].max(axis=1)


def greedy_allocation(
    lengths: ArrayLike,
    distances: ArrayLike,
    *,
    v_max: ArrayLike,
    robot_ids: Sequence[str] | None = None,
    perimeter_ids: Sequence[str] | None = None,
    method: Method = "rank",
    team: Team = "multiply",
    count_self: bool = False,
    current: Sequence[str | None] | None = None,
    tie_rtol: float = 1e-12,
    phase_two: PhaseTwo = "frozen",
) -> Allocation:
    """Assign robots to perimeters greedily by coverage efficiency (Sec. 3.2.4, Alg. 5).

    Parameters
    ----------
    lengths : array_like, shape (P,)
        Perimeter lengths (Eq. 3.4).
    distances : array_like, shape (R, P)
        Robot to entry-point distances (Eq. 3.6).
    v_max : float or array_like, shape (R,)
    robot_ids, perimeter_ids : sequence of str, optional
        Default ``"R0", "R1", ...`` and ``"P0", "P1", ...``.
    method : {"rank", "list"}, optional
        ``"rank"`` (default): the free robot-perimeter pair with the highest :math:`C_e` is
        served first (the text of Sec. 3.2.4). ``"list"``: the robots choose one after
        the other in list order (Algorithm 5 as printed). See the module docs.
    team : {"multiply", "divide"}, optional
        What the team size :math:`N` does to :math:`C_e` in phase two: ``"multiply"``
        (default; Eq. 3.7 as printed, thesis alias ``"printed"``) or ``"divide"`` (the
        robots share the work, alias ``"shared"``); see :func:`perimctl.canonical_team`.
    count_self : bool, optional
        How :math:`N` is counted (:func:`perimctl.team_size`).
    current : sequence of (str or None), optional
        Each robot's current perimeter; only breaks exact ties (a robot keeps its
        perimeter rather than move to an equally good one).
    tie_rtol : float, optional
        Relative tolerance under which two efficiencies count as tied.
    phase_two : {"frozen", "sequential"}, optional
        ``"frozen"`` (default; Algorithm 5 as printed, where ``allocatedVehicles`` is never
        incremented, and the text's "the remaining vehicles will recalculate their
        Coverage Efficiency"): the remaining robots choose with the :math:`N` left by
        phase one, not updated while they are assigned, so they do not influence each
        other. ``"sequential"``: :math:`N` is updated after every robot (the printed
        Eq. 3.7 then snowballs: every extra robot joins the same perimeter).

    Returns
    -------
    Allocation

    Examples
    --------
    Two circles (radius 1 and 2), three robots; the extra robot joins the larger one:

    >>> import numpy as np, perimctl as pc
    >>> L = 2 * np.pi * np.array([1.0, 2.0])
    >>> d = np.array([[0.5, 2.0], [2.0, 0.5], [1.0, 1.0]])
    >>> a = pc.greedy_allocation(L, d, v_max=0.5)
    >>> a.assignment, a.slot
    (('P0', 'P1', 'P1'), (0, 0, 1))

    More perimeters than robots: the uncovered one is named.

    >>> pc.greedy_allocation(L, d[:1], v_max=0.5).uncovered
    ('P1',)
    """
    L = _check_lengths(lengths)
    d = _check_distances(distances, L.size)
    R, P = d.shape
    v = _check_v_max(v_max, R)
    rids = _ids(robot_ids, R, "R", "robot_ids")
    pids = _ids(perimeter_ids, P, "P", "perimeter_ids")
    if method not in ("rank", "list"):
        raise AllocationError("method", f"must be 'rank' or 'list', got {method!r}")
    if phase_two not in ("frozen", "sequential"):
        raise AllocationError("phase_two", f"must be 'frozen' or 'sequential', got {phase_two!r}")
    team = canonical_team(team)
    if not (np.isfinite(tie_rtol) and 0 <= tie_rtol < 1):
        raise AllocationError("tie_rtol", f"must be in [0, 1), got {tie_rtol!r}")
    cur = _current_index(current, R, pids)

    ce1 = coverage_efficiency(L, d, v_max=v)  # N = 1 for everybody (phase one)
    base = v[:, None] * (L[None, :] / (d + L[None, :]))  # C_e per unit team factor
    incumbent = cur[:, None] == np.arange(P)[None, :]

    assigned = np.full(R, -1, dtype=np.int64)
    slot = np.full(R, -1, dtype=np.int64)
    utility = np.zeros(R)
    counts = np.zeros(P, dtype=np.int64)

    # Phase one: every perimeter gets one robot while robots remain.
    if P and R:
        if method == "rank":
            table = _RankTable(ce1.copy())  # free robots x empty perimeters
            gone = np.full(R, -np.inf)
            for _ in range(min(R, P)):
                r, p = table.pick(incumbent, tie_rtol)
                assigned[r], slot[r], utility[r] = p, 0, ce1[r, p]
                counts[p] += 1
                table.remove_row(r)
                table.set_column(p, gone)
        else:
            for r in range(R):
                if (counts > 0).all():
                    break
                vals = np.where(counts == 0, ce1[r], -np.inf)[None, :]
                _, p = _pick(vals, incumbent[r : r + 1], tie_rtol)
                assigned[r], slot[r], utility[r] = p, 0, ce1[r, p]
                counts[p] += 1

    # Phase two: remaining robots choose with N counting the robots already there.
    rest = np.flatnonzero(assigned < 0) if P else np.zeros(0, dtype=np.int64)
    if rest.size and phase_two == "frozen":
        # every remaining robot chooses with the N of phase one (robot order: slots only)
        # (slots in the order the rank rule serves them: the best value first)
        vals = _team_factor(counts.copy(), team, count_self)[None, :] * base
        picks = []
        for r in rest.tolist():
            _, p = _pick(vals[r : r + 1], incumbent[r : r + 1], tie_rtol)
            picks.append((r, p))
        if method == "rank":
            picks.sort(key=lambda rp: (-vals[rp[0], rp[1]], rp[0]))
        for r, p in picks:
            assigned[r], slot[r], utility[r] = p, counts[p], vals[r, p]
            counts[p] += 1
    elif rest.size:
        if method == "rank":
            free = np.zeros(R, dtype=bool)
            free[rest] = True
            table = _RankTable(
                np.where(free[:, None], _team_factor(counts, team, count_self) * base, -np.inf)
            )
            for _ in range(rest.size):
                r, p = table.pick(incumbent, tie_rtol)
                assigned[r], slot[r], utility[r] = p, counts[p], table.vals[r, p]
                counts[p] += 1
                free[r] = False
                table.remove_row(r)
                factor = _team_factor(counts[p : p + 1], team, count_self)[0]
                table.set_column(p, np.where(free, factor * base[:, p], -np.inf))
        else:
            for r in rest.tolist():
                vals = (_team_factor(counts, team, count_self) * base[r])[None, :]
                _, p = _pick(vals, incumbent[r : r + 1], tie_rtol)
                assigned[r], slot[r], utility[r] = p, counts[p], vals[0, p]
                counts[p] += 1

    alloc = _make_allocation(
        rids, pids, assigned, slot, utility, ce1, f"greedy-{method}", team, count_self
    )
    return dataclasses.replace(alloc, phase_two=phase_two)


def _visiting_order(ce1: NDArray[np.float64], tie_rtol: float = 1e-12) -> NDArray[np.intp]:
    """Perimeter indices of every row by decreasing value; near-ties by lower index.

    Sorted by value, a value less than ``tie_rtol`` (relative) below its predecessor
    joins the predecessor's group, and each group is ordered by index: mathematically
    equal efficiencies (symmetric layouts) that differ by rounding keep a fixed order.
    """
    R, P = ce1.shape
    if P == 0:
        return np.zeros((R, 0), dtype=np.intp)
    order = np.argsort(-ce1, axis=1, kind="stable")
    v = np.take_along_axis(ce1, order, axis=1)
    brk = v[:, 1:] < v[:, :-1] - tie_rtol * np.abs(v[:, :-1])
    group = np.concatenate((np.zeros((R, 1), dtype=np.intp), np.cumsum(brk, axis=1)), axis=1)
    rows = np.repeat(np.arange(R), P)
    k = np.lexsort((order.ravel(), group.ravel(), rows))
    return order.ravel()[k].reshape(R, P)


def _make_allocation(
    rids: tuple[str, ...],
    pids: tuple[str, ...],
    assigned: NDArray[np.int64],
    slot: NDArray[np.int64],
    utility: NDArray[np.float64],
    ce1: NDArray[np.float64],
    strategy: str,
    team: str,
    count_self: bool,
) -> Allocation:
    R, P = len(rids), len(pids)
    order = _visiting_order(ce1.reshape(R, P))
    covered = np.zeros(P, dtype=bool)
    covered[assigned[assigned >= 0]] = True
    return Allocation(
        robot_ids=rids,
        perimeter_ids=pids,
        assignment=tuple(pids[p] if p >= 0 else None for p in assigned),
        efficiency=ce1.reshape(R, P),
        utility=np.asarray(utility, dtype=float),
        slot=tuple(int(s) for s in slot),
        uncovered=tuple(pids[j] for j in np.flatnonzero(~covered)),
        visiting_order=tuple(tuple(pids[j] for j in row) for row in order),
        strategy=strategy,
        team=team,
        count_self=count_self,
    )
