"""Allocation policies: what the simulator asks to (re)allocate robots and swap perimeters.

The simulator (:class:`perimctl.World`) does not call the allocation functions itself; it
asks a *policy*, any object with the methods of :class:`AllocationPolicy` (and, for robots
that may change perimeter at exit points, those of :class:`SwapPolicy`). Both are
:class:`typing.Protocol` classes checked at run time: a policy needs no base class.

* ``allocate`` once at the start of a run (thesis Sec. 3.2, Eq. 3.3-3.7, Algorithm 5);
* ``reallocate`` after the merge and split events of a perimeter update (Sec. 3.2.4);
* ``decide_swap``, optional (:class:`SwapPolicy`), when a tracking robot reaches an exit
  point of its perimeter (Sec. 3.3.5, Eq. 3.27);
* ``reset()``, optional: the simulator calls it, if present, at the start of every run so
  the policy can drop what it memoised over the previous one.

Two reference policies implement both protocols: :class:`GreedyAllocation` (the thesis)
and :class:`OptimalAllocation` (the :func:`scipy.optimize.linear_sum_assignment`
baseline). Their configuration is keyword-only and frozen; what they memoise over a run
(the per-perimeter quantities of the swap decisions, the polynomial forms of the
perimeters for the batched closest-point search) is private, keyed by the perimeter
objects themselves, and never changes a result.

Examples
--------
>>> import numpy as np, perimctl as pc
>>> from perimctl.allocation.testing import AnalyticCircle as C
>>> policy = pc.GreedyAllocation()
>>> isinstance(policy, pc.AllocationPolicy), isinstance(policy, pc.SwapPolicy)
(True, True)
>>> L, R = C("L", (-1.2, 0), 1.0, n_knots=24), C("R", (1.6, 0), 1.5, n_knots=36)
>>> a = policy.allocate(np.array([[-2.5, 0.0], [3.5, 0.0]]), [L, R], robot_ids=("a", "b"),
...                     v_max=0.5)
>>> a.assignment
('L', 'R')
>>> v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
>>> d = policy.decide_swap(v, L.samples[0], {"L": L, "R": R}, pc.exit_points([L, R]),
...                        {"L": 3, "R": 1}, v_max=0.5)
>>> d.swap, d.other_perimeter
(True, 'R')
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import (
    TYPE_CHECKING,
    Any,
    ClassVar,
    Literal,
    Protocol,
    Self,
    cast,
    runtime_checkable,
)

import numpy as np
from numpy.typing import ArrayLike

from .._settings import setting
from ..registry import register
from ._cache import _AllocationCache
from .assign import Strategy, allocate_robots
from .efficiency import AllocationError, PerimeterLike, Team, TravelDistance, canonical_team
from .exit_table import ExitPointTable
from .greedy import Allocation, Method, PhaseTwo
from .reallocation import PerimeterEventLike, Reallocation, _reallocate
from .sparse import prefer_sparse, sparse_greedy, sparse_reallocate
from .swap import SwapDecision, Unvisited, _decide_swap, _reward, swap_ruled_out
from .visited import VisitedSamples

if TYPE_CHECKING:
    from ..perimeter.fasteval import SplineTables

__all__ = [
    "AllocationBase",
    "AllocationPolicy",
    "GreedyAllocation",
    "OptimalAllocation",
    "SwapPolicy",
]

Length = Literal["polyline", "spline"]


@runtime_checkable
class AllocationPolicy(Protocol):
    """What the simulator asks to allocate robots to perimeters (Sec. 3.2).

    Any object with these two methods is a policy (no base class needed). A policy that
    needs more (a reset per run, exit-point swaps, the asking robot's index) derives from
    :class:`AllocationBase`, which declares all of it.

    Methods
    -------
    allocate(positions, perimeters, *, robot_ids, v_max) -> Allocation
        The allocation at the start of a run. ``positions``: ``(R, 2)`` array of robot
        positions; ``perimeters``: sequence of :class:`~perimctl.allocation.PerimeterLike`
        (``perimctl.Perimeter``); ``robot_ids``: sequence of ``R`` unique names;
        ``v_max``: the robots' maximum speed (float or ``(R,)``). The result names every
        perimeter of ``perimeters`` and every robot, in that order.
    reallocate(previous, positions, perimeters, events, *, v_max) -> Reallocation
        The allocation after merge/split ``events`` (the tuple of
        :class:`perimctl.PerimeterEvent` returned by ``PerimeterSet.step``): ``previous``
        is the allocation before them (its assignment as the robots are now, after any
        swaps), ``perimeters`` the perimeters after them.

    Examples
    --------
    A policy written from scratch, sending every robot to the first perimeter:

    >>> import numpy as np, perimctl as pc
    >>> class AllOnFirst:
    ...     def allocate(self, positions, perimeters, *, robot_ids, v_max):
    ...         d = np.zeros((len(positions), len(perimeters)))
    ...         d[:, 1:] = 1e9
    ...         return pc.greedy_allocation([p.length for p in perimeters], d, v_max=v_max,
    ...             robot_ids=robot_ids, perimeter_ids=[p.name for p in perimeters])
    ...     def reallocate(self, previous, positions, perimeters, events, *, v_max):
    ...         raise NotImplementedError
    >>> isinstance(AllOnFirst(), pc.AllocationPolicy), isinstance(AllOnFirst(), pc.SwapPolicy)
    (True, False)
    """

    def allocate(
        self,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        *,
        robot_ids: Sequence[str],
        v_max: ArrayLike,
    ) -> Allocation: ...

    def reallocate(
        self,
        previous: Allocation,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        events: Iterable[PerimeterEventLike],
        *,
        v_max: ArrayLike,
    ) -> Reallocation: ...


@runtime_checkable
class SwapPolicy(Protocol):
    """Optional part of a policy: swapping perimeters at exit points (Sec. 3.3.5).

    Methods
    -------
    decide_swap(visited, position, perimeters, exits, counts, *, v_max) -> SwapDecision or None
        Asked when a tracking robot's reference reaches a new knot sample that is an exit
        point of its perimeter. ``visited``: the robot's
        :class:`~perimctl.VisitedSamples` (its ``last`` is the knot reached);
        ``position``: the robot's ``(2,)`` position; ``perimeters``: name -> perimeter
        mapping of the current perimeters; ``exits``: the current
        :class:`~perimctl.ExitPointTable`; ``counts``: robots per perimeter name, the
        asking robot counted on its own (a perimeter absent from it: none, the own one
        counts as 1); ``v_max``: the robot's maximum speed. ``None`` or a decision with
        ``swap=False``: the robot stays.

    A policy of this protocol alone is asked at exit points only, without the robot's
    index; :class:`AllocationBase` declares the rest (``robot``, ``every_knot``,
    ``may_swap``, ``exit_swaps``, ``reset``).
    """

    def decide_swap(
        self,
        visited: VisitedSamples,
        position: ArrayLike,
        perimeters: Mapping[str, PerimeterLike],
        exits: ExitPointTable,
        counts: Mapping[str, int],
        *,
        v_max: float,
    ) -> SwapDecision | None: ...


class AllocationBase(ABC):
    """Base of the allocation policies: the whole interface a world uses, with defaults.

    A subclass implements :meth:`allocate` and :meth:`reallocate` (as
    :class:`AllocationPolicy`) and overrides the hooks it needs:

    * :meth:`reset` -- called at the start of every run;
    * :attr:`exit_swaps` -- whether robots may leave their perimeter at exit points
      (Sec. 3.3.5); the simulator then asks :meth:`decide_swap` (default False);
    * :attr:`every_knot` -- ask at every new knot sample, not only at exit points;
    * :meth:`may_swap` -- ``False`` promises that no robot on a perimeter would swap with
      these team sizes (the simulator then skips the exit-point lookup and the question);
    * :meth:`decide_swap` -- the decision, with the asking robot's team index ``robot``.

    :meth:`of` turns an object with only the protocols' methods into one of these.

    Examples
    --------
    >>> import perimctl as pc
    >>> policy = pc.AllocationBase.of(pc.GreedyAllocation())
    >>> policy.exit_swaps, policy.every_knot
    (True, False)
    """

    # the hooks are declared no-ops on purpose (a policy overrides those it needs)
    def reset(self) -> None:  # noqa: B027
        """Forget the state of a previous run (called when a run starts). Default: none."""

    @property
    def exit_swaps(self) -> bool:
        """Whether robots may leave their perimeters at exit points (default False)."""
        return False

    @property
    def every_knot(self) -> bool:
        """Ask :meth:`decide_swap` at every new knot sample (default False: exit points)."""
        return False

    def may_swap(
        self,
        perimeter: str,
        counts: Mapping[str, int],
        perimeters: Mapping[str, PerimeterLike] | Sequence[PerimeterLike],
    ) -> bool:
        """Whether a robot on ``perimeter`` could swap at all (default True: ask)."""
        return True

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
        """The swap decision (see :class:`SwapPolicy`; ``robot``: the asking robot's team
        index). Default: None (the robot stays)."""
        return None

    @abstractmethod
    def allocate(
        self,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        *,
        robot_ids: Sequence[str],
        v_max: ArrayLike,
    ) -> Allocation:
        """The allocation at the start of a run (see :class:`AllocationPolicy`)."""

    @abstractmethod
    def reallocate(
        self,
        previous: Allocation,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        events: Iterable[PerimeterEventLike],
        *,
        v_max: ArrayLike,
    ) -> Reallocation:
        """The allocation after merge/split events (see :class:`AllocationPolicy`)."""

    @staticmethod
    def of(part: Any) -> AllocationBase:
        """``part`` as an :class:`AllocationBase` (itself, or a protocol object: a
        :class:`SwapPolicy` is asked at exit points, without the robot's index).

        Raises
        ------
        InputError
            When ``part`` has no ``allocate`` and ``reallocate`` methods.
        """
        from ..errors import InputError

        if isinstance(part, AllocationBase):
            return part
        if not isinstance(part, AllocationPolicy):
            raise InputError("allocation", "must have allocate() and reallocate() methods")
        return _ProtocolPolicy(part)


class _ProtocolPolicy(AllocationBase):
    """An :class:`AllocationPolicy` (and maybe :class:`SwapPolicy`) protocol object."""

    def __init__(self, part: Any) -> None:
        self.part = part
        self._swaps = isinstance(part, SwapPolicy)

    @property
    def exit_swaps(self) -> bool:
        return self._swaps

    def allocate(
        self,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        *,
        robot_ids: Sequence[str],
        v_max: ArrayLike,
    ) -> Allocation:
        return self.part.allocate(positions, perimeters, robot_ids=robot_ids, v_max=v_max)

    def reallocate(
        self,
        previous: Allocation,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        events: Iterable[PerimeterEventLike],
        *,
        v_max: ArrayLike,
    ) -> Reallocation:
        return self.part.reallocate(previous, positions, perimeters, events, v_max=v_max)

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
        if not self._swaps:
            return None
        return self.part.decide_swap(visited, position, perimeters, exits, counts, v_max=v_max)


class _RunMemo:
    """What a reference policy memoises over one run (never changes a result)."""

    __slots__ = ("_counts", "_tables", "swaps")

    def __init__(self) -> None:
        self.swaps = _AllocationCache()
        self._tables: SplineTables | None = None
        self._counts: tuple[object, tuple[int, int, int, int]] | None = None

    def count_stats(
        self, counts: Mapping[str, int], perimeters: Mapping[str, object] | Sequence[object]
    ) -> tuple[int, int, int, int]:
        """``(least positive, largest, how many at the largest, how many positive)`` counts
        of the perimeters in ``perimeters`` (once per ``counts`` object)."""
        memo = self._counts
        if memo is not None and memo[0] is counts:
            return memo[1]
        names = perimeters if isinstance(perimeters, Mapping) else None
        pos = [
            int(n) for k, n in counts.items() if n > 0 and (names is None or k in names)
        ]  # fmt: skip
        top = max(pos, default=0)
        stats = (min(pos, default=0), top, pos.count(top), len(pos))
        self._counts = (counts, stats)
        return stats

    @property
    def tables(self) -> SplineTables:
        """Polynomial forms of the perimeters, for one batched closest-point search."""
        if self._tables is None:
            from ..perimeter.fasteval import SplineTables

            self._tables = SplineTables()
        return self._tables

    def reset(self) -> None:
        self.swaps = _AllocationCache()
        self._tables = None
        self._counts = None

    def __reduce__(self) -> tuple[type[_RunMemo], tuple[()]]:
        """Copies and pickles of a policy start with an empty memo (it never travels)."""
        return (_RunMemo, ())


@dataclass(frozen=True, kw_only=True)
class _ReferencePolicy(AllocationBase):
    """Configuration and behaviour shared by the two reference policies."""

    length: Length = "polyline"
    team: Team = "divide"
    swap_team: Team = "divide"
    exit_swaps: bool = True
    phase_two: PhaseTwo = "frozen"
    unvisited: Unvisited = "everywhere"
    travel: TravelDistance | None = field(default=None, repr=False)
    _memo: _RunMemo = field(default_factory=_RunMemo, init=False, repr=False, compare=False)
    _strategy: ClassVar[Strategy] = "greedy"

    def __post_init__(self) -> None:
        object.__setattr__(self, "team", canonical_team(self.team, field="team"))
        object.__setattr__(self, "swap_team", canonical_team(self.swap_team, field="swap_team"))
        if self.length not in ("polyline", "spline"):
            raise AllocationError("length", f"must be 'polyline' or 'spline', got {self.length!r}")
        _reward(self.unvisited)
        if self.phase_two not in ("frozen", "sequential"):
            raise AllocationError(
                "phase_two", f"must be 'frozen' or 'sequential', got {self.phase_two!r}"
            )
        if not isinstance(self.exit_swaps, bool):
            raise AllocationError("exit_swaps", f"must be True or False, got {self.exit_swaps!r}")
        if self.travel is not None and not callable(self.travel):
            raise AllocationError("travel", f"must be callable or None, got {self.travel!r}")

    @property
    def _method(self) -> Method:
        return "rank"

    def _sparse(self, positions: ArrayLike, perimeters: Sequence[PerimeterLike]) -> bool:
        """Whether the rank rule runs on few pairs (:mod:`perimctl.allocation.sparse`)."""
        if self._strategy != "greedy":
            return False
        shape = np.shape(positions)
        return bool(shape) and prefer_sparse(int(shape[0]), perimeters, self._method)

    def reset(self) -> None:
        """Drop what was memoised over the previous run (the simulator calls it per run)."""
        self._memo.reset()

    def __copy__(self) -> Self:
        """The same configuration with an empty memo (so are deep copies and pickles)."""
        return dataclasses.replace(self)

    def __deepcopy__(self, memo: dict[int, object]) -> Self:
        return dataclasses.replace(self)

    def allocate(
        self,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        *,
        robot_ids: Sequence[str] | None = None,
        v_max: ArrayLike,
    ) -> Allocation:
        """The allocation at the start of a run (:func:`perimctl.allocate_robots`).

        Parameters
        ----------
        positions : array_like, shape (R, 2) or (R, 3)
        perimeters : sequence of PerimeterLike
        robot_ids : sequence of str, optional
        v_max : float or array_like, shape (R,)

        Returns
        -------
        Allocation
            For a large team under the rank rule (:func:`~perimctl.allocation.sparse.
            prefer_sparse`) the same assignment computed from few pairs, with a sparse
            ``efficiency`` (:mod:`perimctl.allocation.sparse`).
        """
        pers = list(perimeters)
        if self._sparse(positions, pers):
            return sparse_greedy(
                positions, pers, v_max=v_max, robot_ids=robot_ids, tables=None,
                length=self.length, team=self.team, phase_two=self.phase_two,
            )  # fmt: skip
        return allocate_robots(
            positions,
            list(perimeters),
            v_max=v_max,
            robot_ids=robot_ids,
            strategy=self._strategy,
            method=self._method,
            length=self.length,
            team=self.team,
            phase_two=self.phase_two,
            travel=self.travel,
        )

    def reallocate(
        self,
        previous: Allocation,
        positions: ArrayLike,
        perimeters: Sequence[PerimeterLike],
        events: Iterable[PerimeterEventLike] = (),
        *,
        v_max: ArrayLike,
    ) -> Reallocation:
        """The allocation after merge/split ``events`` (:func:`perimctl.reallocate`).

        The :math:`N` convention is the one of ``previous`` (the policy's ``team`` when
        the policy made it). The closest points of all robots on all perimeters come from
        one batched search over the policy's own polynomial forms of the perimeters (the
        algorithm of :meth:`perimctl.Perimeter.closest_point`, equal to rounding).

        Parameters
        ----------
        previous : Allocation
        positions : array_like, shape (R, 2) or (R, 3)
        perimeters : sequence of PerimeterLike
            The perimeters after the events.
        events : iterable of PerimeterEventLike
        v_max : float or array_like, shape (R,)

        Returns
        -------
        Reallocation
        """
        pers = list(perimeters)
        tables = self._memo.tables
        if self._sparse(positions, pers):
            return sparse_reallocate(
                previous, positions, pers, events, v_max=v_max, length=self.length,
                tables=tables,
            )  # fmt: skip
        r = _reallocate(
            previous,
            positions,
            pers,
            events,
            v_max=v_max,
            length=self.length,
            strategy=self._strategy,
            method=self._method,
            team=None,
            count_self=None,
            tables=tables,
            travel=self.travel,
        )
        from ..perimeter import Perimeter

        tables.prune(cast(list[Perimeter], [p for p in pers if isinstance(p, Perimeter)]))
        return r

    def may_swap(
        self,
        perimeter: str,
        counts: Mapping[str, int],
        perimeters: Mapping[str, PerimeterLike] | Sequence[PerimeterLike],
    ) -> bool:
        """Whether a robot on ``perimeter`` could swap at all with these team sizes.

        ``False`` exactly when :func:`perimctl.swap_ruled_out` holds against every other
        perimeter (:meth:`decide_swap` would then answer ``None`` at every exit point):
        with ``swap_team="divide"`` some other perimeter must have at most
        ``n_own - 2`` robots, with ``"multiply"`` at least ``n_own``. ``counts`` as in
        :meth:`decide_swap` (a perimeter absent from it has no robot); its statistics are
        computed once per mapping object: pass a new mapping when the counts change (the
        simulator does).

        Examples
        --------
        >>> import perimctl as pc
        >>> p, pers = pc.GreedyAllocation(), {"A": None, "B": None, "C": None}
        >>> p.may_swap("A", {"A": 2, "B": 1, "C": 1}, pers), p.may_swap("A", {"A": 2, "B": 1}, pers)
        (False, True)
        """
        if not self.exit_swaps:
            return False
        n_own = int(counts.get(perimeter, 1))
        if self.swap_team == "divide" and n_own < 2:
            return False  # 1 / (n + 1) <= 1 = 1 / n_own for every other perimeter
        low, top, n_top, n_pos = self._memo.count_stats(counts, perimeters)
        if self.swap_team == "divide":  # some other f(n + 1) = 1 / (n + 1) > 1 / n_own
            # (the least count is another perimeter's: the own one is n_own > n_own - 2)
            return n_pos < len(perimeters) or low + 2 <= n_own
        # multiply: some other f(n + 1) = n + 1 > n_own, i.e. another count >= n_own
        if perimeter not in counts or counts[perimeter] <= 0:
            return top >= n_own
        return top > n_own or (top == n_own and n_top > 1)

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
        """The exit-point swap decision (:func:`perimctl.decide_swap`, ``team=swap_team``;
        every robot decides by the same rule, ``robot`` is not used).

        ``None`` when ``exit_swaps`` is false, when the robot is not at an exit point, or
        when the team sizes alone rule every swap out (:func:`perimctl.swap_ruled_out`).
        Otherwise the decision of :func:`perimctl.decide_swap`, except that Eq. 3.27 is
        not computed (:attr:`SwapDecision.own_unvisited_length` is ``None``): with
        :math:`t_t = 0` it cannot change the decision (erratum ``ALC-3.27-MOOT``). The
        per-perimeter quantities are memoised over the run.

        Parameters
        ----------
        visited : VisitedSamples
        position : array_like, shape (2,)
        perimeters : mapping of name to PerimeterLike (or a sequence)
        exits : ExitPointTable
        counts : mapping of str to int
            Robots per perimeter, this one counted on its own (absent: none; the own
            perimeter then counts 1).
        v_max : float

        Returns
        -------
        SwapDecision or None
        """
        if not self.exit_swaps:
            return None
        own = visited.perimeter
        here = exits._pairs_at(own, visited.last)
        reward = _reward(self.unvisited)
        if here and not reward:
            others = [counts.get(e.other(own), 0) for e in here]
            if swap_ruled_out(counts.get(own, 1), others, team=self.swap_team):
                return None  # the team sizes alone rule the swap out
        return _decide_swap(
            visited,
            position,
            perimeters,
            exits,
            counts,
            v_max=v_max,
            team=self.swap_team,
            rule="arc",
            cache=self._memo.swaps,
            unvisited=reward,
            reward=reward,
        )


_TEAM_ALIASES = (("printed", "multiply"), ("shared", "divide"))


@dataclass(frozen=True)
class OptimalKeys:
    """``[allocation]`` keys of ``strategy = "optimal"`` (:class:`OptimalAllocation`). The
    default of ``team`` and ``swap_team`` is ``"shared"``, an alias of the class's
    ``"divide"``."""

    team: Team = setting(  # noqa: RUF009 (setting returns a dataclasses.Field)
        "shared",
        "N of Eq. 3.7 in (re)allocations: divide (C_e / N, the per-robot share) or multiply "
        "(C_e grows with N, as printed)",
        aliases=_TEAM_ALIASES,
    )
    swap_team: Team = setting(  # noqa: RUF009
        "shared", "N of Eq. 3.7 at exit-point swaps (the same default as team)",
        aliases=_TEAM_ALIASES,
    )  # fmt: skip
    phase_two: PhaseTwo = setting(  # noqa: RUF009
        "frozen",
        "Algorithm 5 phase two: N from phase one (frozen, as printed) or updated per robot",
    )
    unvisited: Unvisited = setting(  # noqa: RUF009
        "everywhere",
        "Eq. 3.27 at exit points: unvisited length in the reward only, or everywhere (cancels)",
    )
    length: Length = setting(  # noqa: RUF009
        "polyline", "length in C_e: polyline (Eq. 3.4) or spline (exact arc length)"
    )
    exit_swaps: bool = setting(True, "robots consider swapping perimeters at exit points")


@dataclass(frozen=True)
class GreedyKeys(OptimalKeys):
    """``[allocation]`` keys of ``strategy = "greedy"`` (:class:`GreedyAllocation`)."""

    method: Method = setting(  # noqa: RUF009
        "rank", "greedy rule: rank (Sec. 3.2.4 text) or list (Algorithm 5 as printed)"
    )


@register("allocation", "greedy", keys=GreedyKeys, context=("travel",),
          summary="the thesis's greedy allocation (Algorithm 5) with exit-point swaps")  # fmt: skip
@dataclass(frozen=True, kw_only=True)
class GreedyAllocation(_ReferencePolicy):
    """The thesis's allocation policy: greedy by coverage efficiency, swaps at exit points.

    Parameters
    ----------
    method : {"rank", "list"}, optional
        ``"rank"`` (default): the robot-perimeter pair with the highest :math:`C_e` is
        served first (the text of Sec. 3.2.4); ``"list"``: robots choose in list order
        (Algorithm 5 as printed). See :mod:`perimctl.allocation.greedy`.
    length : {"polyline", "spline"}, optional
        Length in :math:`C_e`: ``"polyline"`` (default), Eq. 3.4 over the calculated
        samples; ``"spline"``, the exact arc length.
    team : {"divide", "multiply"}, optional
        What the team size :math:`N` does to :math:`C_e` in (re)allocation: ``"divide"``
        (default; the per-robot share, alias ``"shared"``) or ``"multiply"`` (Eq. 3.7 as
        printed, alias ``"printed"``). See :func:`perimctl.canonical_team`.
    swap_team : {"divide", "multiply"}, optional
        The same at exit-point swaps (default ``"divide"``, as ``team``).
    phase_two : {"frozen", "sequential"}, optional
        Algorithm 5's phase two (default ``"frozen"``: the N of phase one, as printed); see
        :func:`perimctl.greedy_allocation`.
    unvisited : {"everywhere", "reward"}, optional
        How Eq. 3.27 enters the own :math:`C_e` at an exit point (default
        ``"everywhere"``, as printed); see :func:`perimctl.decide_swap`.
    exit_swaps : bool, optional
        Whether robots consider swapping perimeters at exit points (default true).
    travel : TravelDistance, optional
        Travel distances of :math:`t_t` in (re)allocation (default: straight, Eq. 3.6),
        e.g. :meth:`perimctl.HazardAwareTransit.travel_distances` (the planned paths).
        Exit-point swaps keep :math:`t_t = 0` (the robot is at the exit point).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.GreedyAllocation(team="printed")
    GreedyAllocation(length='polyline', team='multiply', swap_team='divide', exit_swaps=True, \
phase_two='frozen', unvisited='everywhere', method='rank')
    >>> pc.GreedyAllocation(method="best")
    Traceback (most recent call last):
    ...
    perimctl.allocation.efficiency.AllocationError: method: must be 'rank' or 'list', got 'best'
    """

    method: Method = "rank"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.method not in ("rank", "list"):
            raise AllocationError("method", f"must be 'rank' or 'list', got {self.method!r}")

    @property
    def _method(self) -> Method:
        return self.method


@register("allocation", "optimal", keys=OptimalKeys, context=("travel",),
          summary="the assignment of the largest summed coverage efficiency")  # fmt: skip
@dataclass(frozen=True, kw_only=True)
class OptimalAllocation(_ReferencePolicy):
    """Baseline policy: the assignment maximising the summed coverage efficiency.

    Allocates and reallocates with :func:`perimctl.optimal_allocation`
    (:func:`scipy.optimize.linear_sum_assignment`, every perimeter first); swaps at exit
    points as :class:`GreedyAllocation`.

    Parameters
    ----------
    length, team, swap_team, exit_swaps, travel : optional
        As in :class:`GreedyAllocation`.

    Examples
    --------
    >>> import numpy as np, perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> a, b = C("A", (0, 0), 5.0), C("B", (0, 20), 5.0)
    >>> x = np.array([[0.0, 6.0], [0.0, 14.0]])      # 1 m from A, 1 m from B
    >>> pc.OptimalAllocation().allocate(x, [a, b], robot_ids=("r", "s"), v_max=1.0).assignment
    ('A', 'B')
    >>> pc.OptimalAllocation(exit_swaps=False).decide_swap(None, None, {}, None, {}, v_max=1.0)
    """

    _strategy: ClassVar[Strategy] = "optimal"
