"""Reallocation at perimeter merge and split events (thesis Sec. 3.2.2, 3.2.4, Fig. 3.6).

At every merge or split the coverage efficiency of all robots for all perimeters
is recomputed and the allocation rerun. Before that, a robot whose perimeter
disappeared is mapped to its *successor*: the merged perimeter, or the split piece
nearest to the robot. The successor is the robot's "current" task: it wins exact
ties in the rerun and is what the outcome is judged against.

Outcomes (:class:`ReallocationOutcome`), per robot, in this precedence:

``DIFFERENT_TASK``
    The new perimeter is not the successor of the old one (also: a robot that had
    no perimeter gets one, or one that had loses it).
``VISITING_ORDER_CHANGED``
    Same (successor) perimeter, but the robot's visiting order changed: the old
    order, with every perimeter replaced by its successors (split pieces in the
    new order) and repeats dropped, differs from the new order.
``SAME_TASK``
    Same (successor) perimeter and the same visiting order. The thesis's case of a
    robot whose perimeter took part in the merge or split and still scores best is
    a same task (Sec. 3.2.4).

``Reallocation.keeps_task`` is true for both of the last two.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .assign import Strategy
from .efficiency import (
    AllocationError,
    PerimeterLike,
    Team,
    _check_distances,
    _efficiency_inputs,
)
from .greedy import Allocation, Method, _ids, greedy_allocation
from .optimal import optimal_allocation

__all__ = [
    "PerimeterEventLike",
    "Reallocation",
    "ReallocationOutcome",
    "perimeter_successors",
    "reallocate",
    "reallocate_arrays",
]


class PerimeterEventLike(Protocol):
    """A merge or split event (``perimctl.PerimeterEvent`` satisfies it)."""

    kind: str
    before: tuple[str, ...]
    after: tuple[str, ...]


class ReallocationOutcome(enum.Enum):
    """What a reallocation did to one robot (Sec. 3.2.4, the three scenarios)."""

    VISITING_ORDER_CHANGED = "visiting order changed"
    DIFFERENT_TASK = "different task"
    SAME_TASK = "same task"


@dataclass(frozen=True, eq=False)
class Reallocation:
    """Result of :func:`reallocate` / :func:`reallocate_arrays`.

    Attributes
    ----------
    previous, allocation : Allocation
        Before and after.
    successors : tuple of (str, tuple of str)
        Every previous perimeter and its successors among the new perimeters
        (itself if unchanged; empty if it vanished without successor).
    robot_successor : tuple of (str or None)
        The successor each robot was mapped to before the rerun.
    outcomes : tuple of ReallocationOutcome
    """

    previous: Allocation
    allocation: Allocation
    successors: tuple[tuple[str, tuple[str, ...]], ...]
    robot_successor: tuple[str | None, ...]
    outcomes: tuple[ReallocationOutcome, ...]

    def outcome_of(self, robot: str | int) -> ReallocationOutcome:
        """Outcome for one robot (id or index)."""
        return self.outcomes[self.allocation._robot_index(robot)]

    @property
    def keeps_task(self) -> tuple[bool, ...]:
        """Per robot: kept its (successor) perimeter."""
        return tuple(o is not ReallocationOutcome.DIFFERENT_TASK for o in self.outcomes)

    @property
    def moved(self) -> tuple[str, ...]:
        """Robots given a different task."""
        return tuple(
            r
            for r, o in zip(self.allocation.robot_ids, self.outcomes, strict=True)
            if o is ReallocationOutcome.DIFFERENT_TASK
        )


def perimeter_successors(
    previous_ids: Sequence[str],
    new_ids: Sequence[str],
    events: Iterable[PerimeterEventLike] = (),
) -> dict[str, tuple[str, ...]]:
    """Successors of every previous perimeter through a sequence of merge/split events.

    Parameters
    ----------
    previous_ids, new_ids : sequence of str
        Perimeter ids before the first and after the last event.
    events : iterable of PerimeterEventLike
        In time order; ``kind`` is ``"merge"`` (``before`` -> one ``after``) or
        ``"split"`` (one ``before`` -> several ``after``).

    Returns
    -------
    dict
        ``previous id -> tuple of new ids`` (order of ``new_ids``).

    Examples
    --------
    >>> import perimctl as pc
    >>> from types import SimpleNamespace as E
    >>> ev = [E(kind="merge", before=("A", "C"), after=("AC",)),
    ...       E(kind="split", before=("B",), after=("B1", "B2"))]
    >>> pc.perimeter_successors(["A", "B", "C"], ["AC", "B1", "B2"], ev)
    {'A': ('AC',), 'B': ('B1', 'B2'), 'C': ('AC',)}
    """
    new_pos = {p: j for j, p in enumerate(new_ids)}
    current: dict[str, set[str]] = {p: {p} for p in previous_ids}
    alive = set(previous_ids)
    for k, ev in enumerate(events):
        kind = getattr(ev, "kind", None)
        before = tuple(getattr(ev, "before", ()))
        after = tuple(getattr(ev, "after", ()))
        if kind not in ("merge", "split"):
            raise AllocationError(f"events[{k}]", f"kind must be 'merge' or 'split', got {kind!r}")
        if kind == "merge" and len(after) != 1:
            raise AllocationError(f"events[{k}]", f"a merge has one result, got {after!r}")
        if kind == "split" and len(before) != 1:
            raise AllocationError(f"events[{k}]", f"a split has one source, got {before!r}")
        for b in before:
            if b not in alive:
                raise AllocationError(f"perimeter {b!r}", f"(events[{k}]) is unknown at that time")
        alive -= set(before)
        alive |= set(after)
        for s in current.values():
            if s & set(before):
                s -= set(before)
                s |= set(after)
    unknown = [p for p in new_ids if p not in alive]
    if unknown:
        raise AllocationError(
            f"perimeter {unknown[0]!r}", "is neither a previous perimeter nor made by an event"
        )
    return {
        p: tuple(sorted((q for q in s if q in new_pos), key=new_pos.__getitem__))
        for p, s in current.items()
    }


def _mapped_order(
    order: Sequence[str], succ: Mapping[str, tuple[str, ...]], new_order: Sequence[str]
) -> tuple[str, ...]:
    rank = {p: i for i, p in enumerate(new_order)}
    out: list[str] = []
    for p in order:
        for q in sorted(succ.get(p, ()), key=lambda x: rank.get(x, len(rank))):
            if q not in out:
                out.append(q)
    return tuple(out)


def _order_changed(
    order: Sequence[str],
    succ: Mapping[str, tuple[str, ...]],
    new_order: Sequence[str],
    split: Sequence[str] = (),
) -> bool:
    """``_mapped_order(order, succ, new_order) != tuple(new_order)``, in C-level loops.

    ``succ`` must map every id of ``order`` (use ``()`` for none); ``split`` lists the
    ids with more than one successor (ordered per robot by its new visiting order).
    """
    if split:
        rank = {q: i for i, q in enumerate(new_order)}
        succ = {
            **succ,
            **{p: tuple(sorted(succ[p], key=lambda x: rank.get(x, len(rank)))) for p in split},
        }
    mapped = dict.fromkeys(chain.from_iterable(map(succ.__getitem__, order)))
    return tuple(mapped) != tuple(new_order)


def reallocate_arrays(
    previous: Allocation,
    lengths: ArrayLike,
    distances: ArrayLike,
    *,
    v_max: ArrayLike,
    perimeter_ids: Sequence[str],
    successors: Mapping[str, Sequence[str]] | None = None,
    strategy: Strategy = "greedy",
    method: Method = "rank",
    team: Team | None = None,
    count_self: bool | None = None,
    entry_points: Any = None,
) -> Reallocation:
    """Rerun the allocation after a merge or split (Sec. 3.2.4) on arrays.

    Parameters
    ----------
    previous : Allocation
        The allocation before the event(s); same robots, same order.
    lengths : array_like, shape (P,)
        Lengths of the *new* perimeters.
    distances : array_like, shape (R, P)
        Robot to new-perimeter distances.
    v_max : float or array_like, shape (R,)
    perimeter_ids : sequence of str
        Ids of the new perimeters.
    successors : mapping, optional
        Previous id -> new ids (see :func:`perimeter_successors`). A previous id
        not in it is its own successor if still present, else it vanished.
    strategy : {"greedy", "optimal"}, optional
        How the allocation is rerun: ``"greedy"`` (default), the thesis's greedy rule
        (:func:`perimctl.greedy_allocation`); ``"optimal"``, the assignment that maximises
        the summed coverage efficiency (:func:`perimctl.optimal_allocation`, a baseline).
    method : {"rank", "list"}, optional
        Greedy only: ``"rank"`` (default) serves first the robot-perimeter pair with the
        highest :math:`C_e` (the thesis's text); ``"list"`` lets the robots choose in list
        order (Algorithm 5 as printed). See :mod:`perimctl.allocation.greedy`.
    team, count_self : optional
        Default: those of ``previous``.
    entry_points : ndarray, shape (R, P, 2), optional
        Stored in the new allocation.

    Returns
    -------
    Reallocation

    Examples
    --------
    Perimeters A and C merge into AC (cf. Fig. 3.6); robot 1 was on C:

    >>> import perimctl as pc
    >>> prev = pc.greedy_allocation([6.0, 4.0, 5.0], [[0, 5, 6], [6, 5, 0], [5, 0, 6]],
    ...                             v_max=1.0, perimeter_ids=["A", "B", "C"])
    >>> prev.assignment
    ('A', 'C', 'B')
    >>> r = pc.reallocate_arrays(prev, [14.0, 4.0], [[0, 5], [0, 5], [4, 0]], v_max=1.0,
    ...                          perimeter_ids=["AC", "B"], successors={"A": ["AC"],
    ...                          "B": ["B"], "C": ["AC"]})
    >>> r.allocation.assignment, [o.value for o in r.outcomes]
    (('AC', 'AC', 'B'), ['same task', 'same task', 'same task'])
    """
    pids = _ids(perimeter_ids, len(perimeter_ids), "P", "perimeter_ids")
    R = len(previous.robot_ids)
    d = _check_distances(distances, len(pids))
    if d.shape[0] != R:
        raise AllocationError(
            "distances", f"has {d.shape[0]} robot rows, the previous allocation has {R} robots"
        )
    succ: dict[str, tuple[str, ...]]
    if successors is None:
        succ = {p: ((p,) if p in pids else ()) for p in previous.perimeter_ids}
    else:
        succ = {}
        for p in previous.perimeter_ids:
            qs = tuple(successors.get(p, (p,) if p in pids else ()))
            for q in qs:
                if q not in pids:
                    raise AllocationError(f"perimeter {q!r}", f"is unknown (successor of {p!r})")
            succ[p] = qs
    col = {p: j for j, p in enumerate(pids)}
    robot_succ: list[str | None] = []
    for i, a in enumerate(previous.assignment):
        qs = succ.get(a, ()) if a is not None else ()
        if not qs:
            robot_succ.append(None)
        elif len(qs) == 1:
            robot_succ.append(qs[0])
        else:  # split: the piece nearest to the robot (first listed on a tie)
            j = [col[q] for q in qs]
            robot_succ.append(qs[int(np.argmin(d[i, j]))])
    kw: dict[str, Any] = dict(
        v_max=v_max,
        robot_ids=previous.robot_ids,
        perimeter_ids=pids,
        team=previous.team if team is None else team,
        count_self=previous.count_self if count_self is None else count_self,
    )
    if strategy == "greedy":
        new = greedy_allocation(
            lengths, d, method=method, current=robot_succ,
            phase_two=getattr(previous, "phase_two", "frozen"), **kw,
        )  # fmt: skip
    elif strategy == "optimal":
        new = optimal_allocation(lengths, d, **kw)
    else:
        raise AllocationError("strategy", f"must be 'greedy' or 'optimal', got {strategy!r}")
    if entry_points is not None:
        new = dataclasses.replace(new, entry_points=np.asarray(entry_points, dtype=float))
    return _outcomes(previous, new, succ, robot_succ)


def _outcomes(
    previous: Allocation,
    new: Allocation,
    succ: Mapping[str, tuple[str, ...]],
    robot_succ: Sequence[str | None],
) -> Reallocation:
    """The :class:`Reallocation` of ``new`` after ``previous`` (successors known)."""
    R = len(previous.robot_ids)
    full_succ: dict[str, tuple[str, ...]] = dict.fromkeys(
        chain.from_iterable(previous.visiting_order), ()
    )
    full_succ.update(succ)
    split = [p for p, qs in full_succ.items() if len(qs) > 1]
    outcomes = []
    for i in range(R):
        lost = new.assignment[i] is None and previous.assignment[i] is not None
        if lost or new.assignment[i] != robot_succ[i]:
            outcomes.append(ReallocationOutcome.DIFFERENT_TASK)
        elif _order_changed(previous.visiting_order[i], full_succ, new.visiting_order[i], split):
            outcomes.append(ReallocationOutcome.VISITING_ORDER_CHANGED)
        else:
            outcomes.append(ReallocationOutcome.SAME_TASK)
    return Reallocation(
        previous=previous,
        allocation=new,
        successors=tuple((p, succ[p]) for p in previous.perimeter_ids),
        robot_successor=tuple(robot_succ),
        outcomes=tuple(outcomes),
    )


def reallocate(
    previous: Allocation,
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    events: Iterable[PerimeterEventLike] = (),
    *,
    v_max: ArrayLike,
    length: Literal["polyline", "spline"] = "polyline",
    strategy: Strategy = "greedy",
    method: Method = "rank",
    team: Team | None = None,
    count_self: bool | None = None,
) -> Reallocation:
    """Rerun the allocation after merge/split ``events`` (Sec. 3.2.4, Fig. 3.6).

    Recomputes the coverage efficiency of every robot (at ``positions``) for every
    current perimeter, maps each robot whose perimeter vanished to its successor
    (merged perimeter or nearest split piece) and reruns the allocation.

    Parameters
    ----------
    previous : Allocation
    positions : array_like, shape (R, 2) or (R, 3)
    perimeters : sequence of PerimeterLike
        The perimeters after the events.
    events : iterable of PerimeterEventLike
        The merge/split events since ``previous`` (``perimctl.PerimeterEvent``).
    v_max, length, strategy, method, team, count_self : optional
        See :func:`reallocate_arrays` and :func:`perimctl.efficiency_inputs`.

    A run with many events should ask an allocation policy
    (:meth:`perimctl.GreedyAllocation.reallocate`): it keeps the polynomial forms of the
    perimeters for one batched closest-point search and reallocates exactly as this.

    Returns
    -------
    Reallocation

    Examples
    --------
    A circle splits into a left and a right piece; the robot on it follows the
    nearest piece; with two robots for three perimeters the other piece stays
    uncovered (the robot on Q keeps it, being on its curve):

    >>> import perimctl as pc
    >>> from types import SimpleNamespace as E
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> prev = pc.allocate_robots([[0, 2], [9, 0]], [C("O", radius=2.0), C("Q", (9, 1))],
    ...                           v_max=0.5)
    >>> pieces = [C("L", (-1.5, 1), 1.0), C("R", (1.5, 1), 1.0), C("Q", (9, 1))]
    >>> ev = [E(kind="split", before=("O",), after=("L", "R"))]
    >>> r = pc.reallocate(prev, [[-0.5, 2.0], [9, 0]], pieces, ev, v_max=0.5)
    >>> r.robot_successor, r.allocation.assignment
    (('L', 'Q'), ('L', 'Q'))
    >>> r.allocation.uncovered, r.outcome_of(0).value
    (('R',), 'same task')
    """
    return _reallocate(
        previous,
        positions,
        perimeters,
        events,
        v_max=v_max,
        length=length,
        strategy=strategy,
        method=method,
        team=team,
        count_self=count_self,
        tables=None,
    )


def _reallocate(
    previous: Allocation,
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    events: Iterable[PerimeterEventLike],
    *,
    v_max: ArrayLike,
    length: Literal["polyline", "spline"],
    strategy: Strategy,
    method: Method,
    team: Team | None,
    count_self: bool | None,
    tables: Any,
    travel: Any = None,
) -> Reallocation:
    """:func:`reallocate`; ``tables``: a :class:`~perimctl.perimeter.fasteval.SplineTables`
    for one batched closest-point search (the policies pass theirs), or ``None``;
    ``travel``: a :class:`~perimctl.allocation.efficiency.TravelDistance` or ``None``."""
    inp = _efficiency_inputs(positions, perimeters, length=length, tables=tables, travel=travel)
    succ = perimeter_successors(previous.perimeter_ids, inp.perimeter_ids, events)
    return reallocate_arrays(
        previous,
        inp.lengths,
        inp.distances,
        v_max=v_max,
        perimeter_ids=inp.perimeter_ids,
        successors=succ,
        strategy=strategy,
        method=method,
        team=team,
        count_self=count_self,
        entry_points=inp.entry_points,
    )
