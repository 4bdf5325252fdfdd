"""Exit points, visited samples and perimeter swapping (thesis Sec. 3.3.5, Eq. 3.27).

*Exit points.* For every pair of perimeters the closest pair of knot samples, one on
each (found with :class:`scipy.spatial.cKDTree`). They are stored as knot-sample
*indices*, so they follow the deformation of the perimeters without recomputation
(the coordinates are looked up in the current perimeters); after a merge or split
the knot vectors change and the table must be recomputed (:meth:`ExitPointTable.coordinates`
refuses perimeters whose sample count changed).

*Visited samples* (:class:`VisitedSamples`) are tracked per robot by knot index; a
full lap resets them. The unvisited length replaces :math:`L` in the robot's own
coverage efficiency (Eq. 3.27). Here it is the accurate spline arc length minus the
arc length of every knot interval whose both ends were visited (``rule="arc"``);
the printed Eq. 3.27 (``rule="printed"``) subtracts the chords between consecutive
visited samples, which also counts the jump between non-adjacent visited samples
when the visited set is not contiguous (erratum ``ALC-3.27-GAP``).

*Swap decision* (:func:`swap_decision`). At an exit point of its perimeter a robot
compares :math:`C_e` of its own perimeter (unvisited length, :math:`t_t = 0`,
:math:`N` = robots on it, itself included) with :math:`C_e` of the perimeter on the
other side (:math:`t_t` = distance to the paired exit point / :math:`v_{max}`,
:math:`N` = robots there + 1, the team it would join) and swaps when the other is
higher. With :math:`t_t = 0` the own value is :math:`f(N) v_{max}` whatever the
unvisited length (erratum ``ALC-3.27-MOOT``), so the decision is decided by the team
sizes and by :math:`L_o / (d + L_o)`. Only the per-robot share
(``team="shared"``, default here) reproduces Experiment 3, robots ending two per
piece; the printed Eq. 3.7 (:math:`C_e \\propto N`) makes every robot join the
crowded piece (erratum ``ALC-3.7-N``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from .efficiency import (
    AllocationError,
    PerimeterLike,
    Team,
    check_perimeters,
    check_positions,
    coverage_efficiency,
)

__all__ = [
    "ExitPoint",
    "ExitPointTable",
    "SwapDecision",
    "VisitedSamples",
    "closest_sample_pair",
    "decide_swap",
    "exit_points",
    "knot_index_at",
    "knot_segment_lengths",
    "swap_decision",
    "unvisited_length",
]


def _samples(p: PerimeterLike, name: str) -> NDArray[np.float64]:
    s = np.asarray(p.samples, dtype=float)
    if s.ndim != 2 or s.shape[1] != 2 or s.shape[0] < 1:
        raise AllocationError(f"perimeter {name!r}", f"samples must be (n, 2), got {s.shape}")
    if not np.isfinite(s).all():
        raise AllocationError(f"perimeter {name!r}", "has non-finite samples")
    return s


def closest_sample_pair(samples_a: ArrayLike, samples_b: ArrayLike) -> tuple[int, int, float]:
    """Indices ``(i, j)`` and distance of the closest pair ``samples_a[i]``, ``samples_b[j]``.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.closest_sample_pair([[0, 0], [1, 0]], [[5, 0], [3, 1], [3, -1]])
    (1, 1, 2.23606797749979)
    """
    a = np.asarray(samples_a, dtype=float)
    b = np.asarray(samples_b, dtype=float)
    dist, j = cKDTree(b).query(a)
    i = int(np.argmin(dist))  # first minimum: lowest index of a on ties
    return i, int(j[i]), float(dist[i])


@dataclass(frozen=True)
class ExitPoint:
    """Pair of exit points between two perimeters, as knot-sample indices (Sec. 3.3.5).

    Attributes
    ----------
    perimeter_a, perimeter_b : str
    index_a, index_b : int
        Knot-sample index on each perimeter.
    distance : float
        Distance between the two samples when the pair was computed.
    """

    perimeter_a: str
    index_a: int
    perimeter_b: str
    index_b: int
    distance: float

    def index_on(self, perimeter: str) -> int:
        """Knot index of this pair's exit point on ``perimeter``."""
        if perimeter == self.perimeter_a:
            return self.index_a
        if perimeter == self.perimeter_b:
            return self.index_b
        raise AllocationError(f"perimeter {perimeter!r}", "is not part of this exit pair")

    def other(self, perimeter: str) -> str:
        """The perimeter on the other side of ``perimeter``."""
        self.index_on(perimeter)
        return self.perimeter_b if perimeter == self.perimeter_a else self.perimeter_a


@dataclass(frozen=True, eq=False)
class ExitPointTable:
    """All exit-point pairs of a set of perimeters (:func:`exit_points`).

    Attributes
    ----------
    pairs : tuple of ExitPoint
        One per unordered pair of perimeters, in input order.
    sample_counts : tuple of (str, int)
        Knot-sample count of every perimeter when computed: the indices are only
        valid while these are unchanged (recompute after a merge or split).
    """

    pairs: tuple[ExitPoint, ...]
    sample_counts: tuple[tuple[str, int], ...]

    @property
    def perimeter_ids(self) -> tuple[str, ...]:
        return tuple(p for p, _ in self.sample_counts)

    def between(self, a: str, b: str) -> ExitPoint:
        """The pair between perimeters ``a`` and ``b``."""
        for e in self.pairs:
            if {e.perimeter_a, e.perimeter_b} == {a, b} and a != b:
                return e
        bad = a if a not in self.perimeter_ids else b
        raise AllocationError(
            f"perimeter {bad!r}", f"has no exit pair with {a if bad == b else b!r}"
        )

    def of(self, perimeter: str) -> tuple[ExitPoint, ...]:
        """Every pair with an exit point on ``perimeter``."""
        if perimeter not in self.perimeter_ids:
            raise AllocationError(f"perimeter {perimeter!r}", "is not in this exit-point table")
        return tuple(e for e in self.pairs if perimeter in (e.perimeter_a, e.perimeter_b))

    def exits_at(self, perimeter: str, index: int) -> tuple[ExitPoint, ...]:
        """Pairs whose exit point on ``perimeter`` is knot sample ``index``."""
        return tuple(e for e in self.of(perimeter) if e.index_on(perimeter) == int(index))

    def check(self, perimeters: Sequence[PerimeterLike]) -> dict[str, PerimeterLike]:
        """Perimeters by id, after checking the stored indices are still valid for them."""
        by_id = dict(zip(check_perimeters(perimeters), perimeters, strict=True))
        for name, n in self.sample_counts:
            if name not in by_id:
                raise AllocationError(
                    f"perimeter {name!r}", "is gone; recompute the exit points (merge/split)"
                )
            m = len(_samples(by_id[name], name))
            if m != n:
                raise AllocationError(
                    f"perimeter {name!r}",
                    f"has {m} knot samples, the exit points were computed for {n}; "
                    "recompute them (merge/split)",
                )
        return by_id

    def is_valid_for(self, perimeters: Sequence[PerimeterLike]) -> bool:
        """Same perimeter ids and knot-sample counts as when computed."""
        ids = check_perimeters(perimeters)
        now = tuple((n, len(_samples(p, n))) for n, p in zip(ids, perimeters, strict=True))
        return now == self.sample_counts

    def updated(self, perimeters: Sequence[PerimeterLike]) -> ExitPointTable:
        """This table if still valid for ``perimeters``, else a recomputed one (merge/split).

        Examples
        --------
        >>> import perimctl as pc
        >>> from perimctl.allocation.testing import AnalyticCircle as C
        >>> a, b = C("a", (0, 0), 1.0), C("b", (3, 0), 1.0)
        >>> t = pc.exit_points([a, b])
        >>> t.updated([a, C("b", (3.2, 0), 1.0)]) is t, t.updated([a, C("ab", (2, 0))]) is t
        (True, False)
        """
        return self if self.is_valid_for(perimeters) else exit_points(perimeters)

    def coordinates(self, perimeters: Sequence[PerimeterLike]) -> NDArray[np.float64]:
        """Current coordinates of every pair, shape ``(K, 2, 2)`` (``[k, 0]`` on side a).

        Looked up by knot index in the *current* perimeters, so they follow the
        deformation (Sec. 3.3.5).
        """
        by_id = self.check(perimeters)
        out = np.zeros((len(self.pairs), 2, 2))
        for k, e in enumerate(self.pairs):
            out[k, 0] = _samples(by_id[e.perimeter_a], e.perimeter_a)[e.index_a]
            out[k, 1] = _samples(by_id[e.perimeter_b], e.perimeter_b)[e.index_b]
        return out

    def plot(self, perimeters: Sequence[PerimeterLike], ax=None):
        """Exit-point pairs on top of the perimeters' knot samples; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for p in perimeters:
            s = _samples(p, p.name)
            ax.plot(*np.vstack([s, s[:1]]).T, ".-", lw=0.8, label=p.name)
        for c in self.coordinates(perimeters):
            ax.plot(c[:, 0], c[:, 1], "o-", color="k", ms=5)
        ax.set_aspect("equal")
        ax.legend()
        ax.set_title("exit points")
        return ax


def exit_points(perimeters: Sequence[PerimeterLike]) -> ExitPointTable:
    """Exit-point pairs: the closest pair of knot samples of every two perimeters (Sec. 3.3.5).

    Parameters
    ----------
    perimeters : sequence of PerimeterLike

    Returns
    -------
    ExitPointTable

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> t = pc.exit_points([C("L", (-1.2, 0), 1.0, n_knots=24), C("R", (1.6, 0), 1.5, n_knots=36)])
    >>> e = t.between("L", "R")
    >>> e.index_on("L"), e.index_on("R"), round(e.distance, 6)
    (0, 18, 0.3)
    """
    ids = check_perimeters(perimeters)
    samples = [_samples(p, n) for p, n in zip(perimeters, ids, strict=True)]
    trees = [cKDTree(s) for s in samples]
    pairs = []
    for a in range(len(ids)):
        for b in range(a + 1, len(ids)):
            dist, j = trees[b].query(samples[a])
            i = int(np.argmin(dist))
            pairs.append(ExitPoint(ids[a], i, ids[b], int(j[i]), float(dist[i])))
    return ExitPointTable(
        tuple(pairs), tuple((n, len(s)) for n, s in zip(ids, samples, strict=True))
    )


def knot_index_at(perimeter: PerimeterLike, points: ArrayLike) -> NDArray[np.int64]:
    """Index of the knot sample nearest to each point (shape ``(k, 2)`` -> ``(k,)``).

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> pc.knot_index_at(C("A", n_knots=4), [[0.1, 1.0], [-1.0, 0.0]]).tolist()
    [1, 2]
    """
    x = check_positions(np.atleast_2d(np.asarray(points, dtype=float)))
    _, j = cKDTree(_samples(perimeter, perimeter.name)).query(x)
    return np.asarray(j, dtype=np.int64)


def knot_segment_lengths(perimeter: PerimeterLike) -> NDArray[np.float64]:
    """Spline arc length of every knot interval ``[u_i, u_{i+1}]`` (last one wraps), ``(n,)``.

    Examples
    --------
    >>> import numpy as np, perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> np.round(pc.knot_segment_lengths(C("A", radius=2.0, n_knots=4)), 6).tolist()
    [3.141593, 3.141593, 3.141593, 3.141593]
    """
    u = np.asarray(perimeter.knot_params, dtype=float)
    s = np.asarray(perimeter.arclength(u), dtype=float)
    total = float(perimeter.length)
    seg = np.diff(np.append(s, s[0] + total))
    return np.maximum(seg, 0.0)


@dataclass(frozen=True, eq=False)
class VisitedSamples:
    """Knot samples of one perimeter visited by one robot (Sec. 3.3.5). Immutable.

    Create with :meth:`start`; :meth:`advance` returns an updated copy.

    Attributes
    ----------
    perimeter : str
    mask : ndarray of bool, shape (n,)
        Visited knot samples (read-only).
    last : int
        Last knot index reached (-1 before the first).
    laps : int
        Completed laps (each one reset the visited set).
    max_jump : int or None
        A forward step longer than this is taken as a jump or a step backwards and
        marks only the new index (default ``None``: half the knot count).

    Examples
    --------
    >>> import perimctl as pc
    >>> v = pc.VisitedSamples.start("A", 6, index=4)
    >>> v = v.advance(1)          # 4 -> 5 -> 0 -> 1 counter-clockwise
    >>> v.visited_indices, v.laps
    ((0, 1, 4, 5), 0)
    >>> v.advance(3).laps         # 2, 3 complete the lap: reset to {3}
    1
    """

    perimeter: str
    mask: NDArray[np.bool_]
    last: int = -1
    laps: int = 0
    max_jump: int | None = None

    @classmethod
    def start(
        cls,
        perimeter: str,
        n_samples: int,
        *,
        index: int | None = None,
        max_jump: int | None = None,
    ) -> VisitedSamples:
        """Empty visited set (or just ``index``) for a perimeter with ``n_samples`` knots."""
        if int(n_samples) < 1:
            raise AllocationError(f"perimeter {perimeter!r}", "needs at least one knot sample")
        mask = np.zeros(int(n_samples), dtype=bool)
        last = -1
        if index is not None:
            last = cls._check_index(perimeter, index, mask.size)
            mask[last] = True
        mask.setflags(write=False)
        return cls(perimeter, mask, last, 0, max_jump)

    @staticmethod
    def _check_index(perimeter: str, index: int, n: int) -> int:
        i = int(index)
        if not 0 <= i < n:
            raise AllocationError(f"perimeter {perimeter!r}", f"has no knot sample {index!r}")
        return i

    @property
    def n_samples(self) -> int:
        return int(self.mask.size)

    @property
    def visited_indices(self) -> tuple[int, ...]:
        return tuple(int(i) for i in np.flatnonzero(self.mask))

    def advance(self, index: int, *, direction: Literal[1, -1] = 1) -> VisitedSamples:
        """Mark every knot from :attr:`last` to ``index`` travelling in ``direction``.

        ``direction=1`` is increasing index (counter-clockwise). When all samples are
        visited the lap is complete: :attr:`laps` increases and the set restarts
        with ``index`` only.
        """
        n = self.n_samples
        i = self._check_index(self.perimeter, index, n)
        if direction not in (1, -1):
            raise AllocationError("direction", f"must be 1 or -1, got {direction!r}")
        mask = self.mask.copy()
        if self.last < 0:
            mask[i] = True
        else:
            steps = (direction * (i - self.last)) % n
            if steps > (n // 2 if self.max_jump is None else self.max_jump):
                steps = 0
                mask[i] = True
            mask[(self.last + direction * np.arange(steps + 1)) % n] = True
        laps = self.laps
        if mask.all():
            laps += 1
            mask[:] = False
            mask[i] = True
        mask.setflags(write=False)
        return VisitedSamples(self.perimeter, mask, i, laps, self.max_jump)

    def unvisited_length(
        self, perimeter: PerimeterLike, *, rule: Literal["arc", "printed"] = "arc"
    ) -> float:
        """Eq. 3.27 for ``perimeter`` (must be the tracked one); see :func:`unvisited_length`."""
        if perimeter.name != self.perimeter:
            raise AllocationError(
                f"perimeter {perimeter.name!r}", f"is not the tracked {self.perimeter!r}"
            )
        n = len(_samples(perimeter, perimeter.name))
        if n != self.n_samples:
            raise AllocationError(
                f"perimeter {perimeter.name!r}",
                f"has {n} knot samples, the visited set has {self.n_samples}; restart it",
            )
        if rule == "arc":
            return unvisited_length(
                knot_segment_lengths(perimeter), self.mask, total=float(perimeter.length)
            )
        if rule == "printed":
            s = _samples(perimeter, perimeter.name)[self.mask]
            chords = (
                float(np.sum(np.linalg.norm(np.diff(s, axis=0), axis=1))) if len(s) > 1 else 0.0
            )
            return float(perimeter.polyline_length) - chords
        raise AllocationError("rule", f"must be 'arc' or 'printed', got {rule!r}")


def unvisited_length(
    segment_lengths: ArrayLike, visited: ArrayLike, *, total: float | None = None
) -> float:
    """Unvisited length of a perimeter (Eq. 3.27, arc-length form).

    Parameters
    ----------
    segment_lengths : array_like, shape (n,)
        Length of knot interval ``i`` -> ``i + 1`` (last wraps to 0), e.g.
        :func:`knot_segment_lengths`.
    visited : array_like of bool, shape (n,)
        Visited knot samples.
    total : float, optional
        Perimeter length (default: the sum of the segments).

    Returns
    -------
    float
        ``total`` minus the intervals whose both ends are visited, at least 0.

    Examples
    --------
    Knots 0, 1, 2 and 4 of six unit intervals visited: intervals 0-1 and 1-2 count,
    the gap 2-4 does not (the printed Eq. 3.27 would subtract the chord 2-4 too):

    >>> import perimctl as pc
    >>> pc.unvisited_length([1.0] * 6, [1, 1, 1, 0, 1, 0])
    4.0
    """
    seg = np.asarray(segment_lengths, dtype=float)
    v = np.asarray(visited, dtype=bool)
    if seg.ndim != 1 or v.shape != seg.shape:
        raise AllocationError(
            "visited", f"must have the shape of segment_lengths {seg.shape}, got {v.shape}"
        )
    if not (np.isfinite(seg).all() and (seg >= 0).all()):
        raise AllocationError("segment_lengths", "must be finite and non-negative")
    L = float(seg.sum()) if total is None else float(total)
    done = float(seg[v & np.roll(v, -1)].sum()) if seg.size > 1 else 0.0
    return max(L - done, 0.0)


@dataclass(frozen=True)
class SwapDecision:
    """Outcome of the exit-point comparison (:func:`swap_decision`).

    Attributes
    ----------
    swap : bool
        Leave the own perimeter for the other one.
    own_perimeter, other_perimeter : str
    own_efficiency, other_efficiency : float
        :math:`C_e` compared.
    own_unvisited_length, other_length, other_distance : float
    n_own, n_other : int
        Robots on the own perimeter (this one included) and on the other.
    entry_index : int
        Knot index of the entry sample on the other perimeter (-1 if not known).
    """

    swap: bool
    own_perimeter: str
    other_perimeter: str
    own_efficiency: float
    other_efficiency: float
    own_unvisited_length: float
    other_length: float
    other_distance: float
    n_own: int
    n_other: int
    entry_index: int = -1


def swap_decision(
    own_unvisited_length: float,
    other_length: float,
    other_distance: float,
    *,
    n_own: int,
    n_other: int,
    v_max: float,
    team: Team = "shared",
    own_perimeter: str = "own",
    other_perimeter: str = "other",
    entry_index: int = -1,
) -> SwapDecision:
    """Decide at an exit point whether to swap perimeters (Sec. 3.3.5, Eq. 3.27).

    Own: :math:`C_e(L_{unvisited}, t_t = 0, N = n_{own})`; other:
    :math:`C_e(L_o, t_t = d / v_{max}, N = n_{other} + 1)`; swap when the other is
    strictly higher.

    Parameters
    ----------
    own_unvisited_length : float
        Eq. 3.27 (>= 0; with :math:`t_t = 0` it does not change the value).
    other_length, other_distance : float
        Length of the other perimeter and distance to its paired exit point.
    n_own : int
        Robots on the own perimeter, this one included (>= 1).
    n_other : int
        Robots on the other perimeter (>= 0).
    v_max : float
    team : {"shared", "printed"}, optional
        ``"shared"`` (default): :math:`C_e \\propto 1/N`, reproduces Experiment 3.
        ``"printed"``: Eq. 3.7 as printed, :math:`C_e \\propto N`.

    Returns
    -------
    SwapDecision

    Examples
    --------
    Three robots on the left piece, one on the right, 0.3 m between the exit points:

    >>> import numpy as np, perimctl as pc
    >>> d = pc.swap_decision(2.0, 3 * np.pi, 0.3, n_own=3, n_other=1, v_max=0.5)
    >>> d.swap, round(d.own_efficiency, 4), round(d.other_efficiency, 4)
    (True, 0.1667, 0.2423)
    >>> pc.swap_decision(2.0, 3 * np.pi, 0.3, n_own=2, n_other=2, v_max=0.5).swap
    False
    """
    if isinstance(n_own, bool) or int(n_own) != n_own or n_own < 1:
        raise AllocationError("n_own", f"must be an integer >= 1 (this robot), got {n_own!r}")
    if isinstance(n_other, bool) or int(n_other) != n_other or n_other < 0:
        raise AllocationError("n_other", f"must be an integer >= 0, got {n_other!r}")
    Lu = float(own_unvisited_length)
    if not (np.isfinite(Lu) and Lu >= 0):
        raise AllocationError("own_unvisited_length", f"must be finite and >= 0, got {Lu!r}")
    own_L = Lu if Lu > 0 else 1.0  # t_t = 0: C_e = f(N) v_max for every L (the limit at 0)
    own = coverage_efficiency(
        [own_L], [[0.0]], [int(n_own) - 1], v_max=v_max, count_self=True, team=team
    )[0, 0]
    other = coverage_efficiency(
        [other_length], [[other_distance]], [int(n_other)], v_max=v_max, count_self=True, team=team
    )[0, 0]
    return SwapDecision(
        swap=bool(other > own),
        own_perimeter=own_perimeter,
        other_perimeter=other_perimeter,
        own_efficiency=float(own),
        other_efficiency=float(other),
        own_unvisited_length=Lu,
        other_length=float(other_length),
        other_distance=float(other_distance),
        n_own=int(n_own),
        n_other=int(n_other),
        entry_index=int(entry_index),
    )


def decide_swap(
    visited: VisitedSamples,
    position: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    exits: ExitPointTable,
    counts: dict[str, int],
    *,
    v_max: float,
    team: Team = "shared",
    rule: Literal["arc", "printed"] = "arc",
) -> SwapDecision | None:
    """Swap decision for a robot on ``visited.perimeter`` at knot ``visited.last``.

    Returns ``None`` when that knot is not an exit point of the robot's perimeter.
    With several pairs at that knot, the best other perimeter is considered.

    Parameters
    ----------
    visited : VisitedSamples
        The robot's visited set; its :attr:`~VisitedSamples.last` is where it is.
    position : array_like, shape (2,)
        Robot position (the distance to the paired exit point gives :math:`t_t`).
    perimeters : sequence of PerimeterLike
        Current perimeters (lengths: ``polyline_length``, Eq. 3.4).
    exits : ExitPointTable
    counts : dict
        Robots on each perimeter (this robot counted on its own).
    v_max, team, rule : optional
        See :func:`swap_decision` and :meth:`VisitedSamples.unvisited_length`.

    Returns
    -------
    SwapDecision or None
    """
    by_id = exits.check(perimeters)
    own = visited.perimeter
    if own not in by_id:
        raise AllocationError(f"perimeter {own!r}", "is not among the current perimeters")
    here = exits.exits_at(own, visited.last) if visited.last >= 0 else ()
    if not here:
        return None
    x = check_positions(np.reshape(np.asarray(position, dtype=float), (1, -1)))[0]
    Lu = visited.unvisited_length(by_id[own], rule=rule)
    best: SwapDecision | None = None
    for e in here:
        other = e.other(own)
        j = e.index_on(other)
        entry = _samples(by_id[other], other)[j]
        dec = swap_decision(
            Lu,
            float(by_id[other].polyline_length),
            float(np.hypot(*(entry - x))),
            n_own=int(counts.get(own, 1)),
            n_other=int(counts.get(other, 0)),
            v_max=v_max,
            team=team,
            own_perimeter=own,
            other_perimeter=other,
            entry_index=j,
        )
        if best is None or dec.other_efficiency > best.other_efficiency:
            best = dec
    return best
