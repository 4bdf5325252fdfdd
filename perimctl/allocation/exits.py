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
(``team="divide"``, thesis alias ``"shared"``, default here) reproduces Experiment 3,
robots ending two per piece; the printed Eq. 3.7 (``team="multiply"``, alias
``"printed"``, :math:`C_e \\propto N`) makes every robot join the crowded piece
(erratum ``ALC-3.7-N``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from .._jit import njit
from .efficiency import (
    TEAM_ALIASES,
    AllocationError,
    PerimeterLike,
    Team,
    _team_factor,
    check_perimeters,
    check_positions,
    coverage_efficiency,
)

__all__ = [
    "AllocationCache",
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
    "swap_ruled_out",
    "unvisited_length",
]


def _samples(p: PerimeterLike, name: str) -> NDArray[np.float64]:
    s = np.asarray(p.samples, dtype=float)
    if s.ndim != 2 or s.shape[1] != 2 or s.shape[0] < 1:
        raise AllocationError(f"perimeter {name!r}", f"samples must be (n, 2), got {s.shape}")
    if not np.isfinite(s).all():
        raise AllocationError(f"perimeter {name!r}", "has non-finite samples")
    return s


class AllocationCache:
    """Memo of what the swap decision derives from (immutable) perimeter objects.

    :func:`decide_swap` needs, for every call, the validated knot samples of the
    perimeters, the knot-interval arc lengths of the robot's own perimeter
    (:func:`knot_segment_lengths`, a quadrature) and the check that the exit table
    still fits the current perimeters. All depend only on the perimeter objects,
    which never change (a refit, merge or split makes *new* objects, even under the
    same name), so they are computed once per object and reused. Entries are keyed by
    object identity and hold a reference to the object, so an id cannot be reused by
    another object while its entry exists.

    Hold one per simulation run and pass it to every :func:`decide_swap` call
    (``cache=``). It stays small by itself: whenever the table check sees a new set of
    perimeter objects, entries of objects not in that set are dropped
    (:meth:`prune` does the same explicitly). No results are ever stale: a new
    object is a new key.

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> a, b = C("a", (0, 0), 1.0, n_knots=8), C("b", (3, 0), 1.0, n_knots=8)
    >>> cache = pc.AllocationCache()
    >>> seg = cache.knot_segment_lengths(a)
    >>> seg is cache.knot_segment_lengths(a), len(cache)
    (True, 1)
    >>> t = pc.exit_points([a, b])
    >>> v = pc.VisitedSamples.start("a", 8, index=0)
    >>> pc.decide_swap(v, a.samples[0], {"a": a, "b": b}, t, {"a": 2}, v_max=0.5,
    ...                cache=cache).swap
    True
    >>> len(cache), cache.prune([b]), len(cache)
    (1, None, 0)
    """

    def __init__(self) -> None:
        self._entries: dict[int, tuple[PerimeterLike, dict[str, Any]]] = {}
        self._check_key: tuple[Any, ...] | None = None
        self._check_keep: tuple[Any, ...] = ()
        self._check_result: dict[str, PerimeterLike] | None = None

    def __len__(self) -> int:
        """Number of perimeter objects with memoised quantities."""
        return len(self._entries)

    def _entry(self, perimeter: PerimeterLike) -> dict[str, Any]:
        hit = self._entries.get(id(perimeter))
        if hit is None or hit[0] is not perimeter:
            hit = self._entries[id(perimeter)] = (perimeter, {})
        return hit[1]

    def samples(self, perimeter: PerimeterLike) -> NDArray[np.float64]:
        """The perimeter's knot samples as a checked ``(n, 2)`` float array."""
        e = self._entry(perimeter)
        s = e.get("samples")
        if s is None:
            s = e["samples"] = _samples(perimeter, perimeter.name)
        return s

    def knot_segment_lengths(self, perimeter: PerimeterLike) -> NDArray[np.float64]:
        """:func:`knot_segment_lengths` of the perimeter (computed once per object)."""
        e = self._entry(perimeter)
        s = e.get("segments")
        if s is None:
            s = knot_segment_lengths(perimeter)
            s.setflags(write=False)
            e["segments"] = s
        return s

    def prune(self, keep: Iterable[PerimeterLike]) -> None:
        """Forget every perimeter object not in ``keep``."""
        ids = {id(p) for p in keep}
        self._entries = {i: v for i, v in self._entries.items() if i in ids}
        if self._check_key is not None and not set(self._check_key[1]) <= ids:
            self.clear_check()

    def clear_check(self) -> None:
        """Forget the last exit-table check (the next one is done in full)."""
        self._check_key, self._check_keep, self._check_result = None, (), None

    def clear(self) -> None:
        """Forget everything."""
        self._entries = {}
        self.clear_check()


def _as_objects(
    perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike],
) -> tuple[tuple[PerimeterLike, ...], tuple[str, ...] | None]:
    """The perimeter objects and, for a mapping, its keys."""
    if isinstance(perimeters, Mapping):
        return tuple(perimeters.values()), tuple(perimeters.keys())
    return tuple(perimeters), None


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

    @classmethod
    def _make(cls, a: str, i: int, b: str, j: int, d: float) -> ExitPoint:
        """Unchecked constructor for the table builder (the frozen ``__init__`` is slow)."""
        e = object.__new__(cls)
        e.__dict__.update(perimeter_a=a, index_a=i, perimeter_b=b, index_b=j, distance=d)
        return e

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
class _ExitIndex:
    """Dictionaries over the pairs of an :class:`ExitPointTable` (same order as its pairs)."""

    ids: tuple[str, ...]
    id_set: frozenset[str]
    by_perimeter: dict[str, tuple[ExitPoint, ...]]
    at: dict[tuple[str, int], tuple[ExitPoint, ...]]

    @classmethod
    def build(cls, table: ExitPointTable) -> _ExitIndex:
        """Group the pairs with numpy sorts (~15 ms for the 18 336 pairs of 192 perimeters).

        The same dictionaries as one pass over the pairs appending each pair to its lists
        (pair order kept within every group) and keeping the first pair of every
        ``(a, b)``; a pair of a perimeter with itself counts once, as ``index_on`` does.
        """
        ids = tuple(p for p, _ in table.sample_counts)
        pairs = table.pairs
        n = len(pairs)
        if n == 0:
            return cls(ids, frozenset(ids), {}, {})
        names_a = [e.perimeter_a for e in pairs]
        names_b = [e.perimeter_b for e in pairs]
        names = list(dict.fromkeys([*names_a, *names_b]))
        code = {name: k for k, name in enumerate(names)}
        ca = np.fromiter(map(code.__getitem__, names_a), dtype=np.intp, count=n)
        cb = np.fromiter(map(code.__getitem__, names_b), dtype=np.intp, count=n)
        ia = np.fromiter((e.index_a for e in pairs), dtype=np.int64, count=n)
        ib = np.fromiter((e.index_b for e in pairs), dtype=np.int64, count=n)
        two = ca != cb
        k_all = np.arange(n)
        side_p = np.concatenate((ca, cb[two]))  # one entry per (pair, side)
        side_i = np.concatenate((ia, ib[two]))
        side_k = np.concatenate((k_all, k_all[two]))
        objs = np.empty(n, dtype=object)
        objs[:] = pairs

        def groups(*keys: NDArray) -> tuple[NDArray, NDArray, NDArray]:
            order = np.lexsort((side_k, *keys[::-1]))  # by keys, pair order within
            srt = [k[order] for k in keys]
            brk = np.zeros(order.size, dtype=bool)
            brk[0] = True
            for k in srt:
                brk[1:] |= k[1:] != k[:-1]
            starts = np.flatnonzero(brk)
            return order, starts, np.append(starts[1:], order.size)

        order, st, en = groups(side_p)
        members = objs[side_k[order]].tolist()
        first_p = side_p[order[st]].tolist()
        by_perimeter = {
            names[c]: tuple(members[s0:e0])
            for c, s0, e0 in zip(first_p, st.tolist(), en.tolist(), strict=True)
        }
        order, st, en = groups(side_p, side_i)
        members = objs[side_k[order]].tolist()
        first_p, first_i = side_p[order[st]].tolist(), side_i[order[st]].tolist()
        at = {
            (names[c], i): tuple(members[s0:e0])
            for c, i, s0, e0 in zip(first_p, first_i, st.tolist(), en.tolist(), strict=True)
        }
        return cls(ids, frozenset(ids), by_perimeter, at)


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

    @cached_property
    def _index(self) -> _ExitIndex:
        """Lookups by perimeter and by (perimeter, knot), built once per table."""
        return _ExitIndex.build(self)

    @cached_property
    def _pair_index(self) -> dict[tuple[str, str], ExitPoint]:
        """``(a, b)`` and ``(b, a)`` -> the first pair between ``a`` and ``b`` (built once)."""
        pair: dict[tuple[str, str], ExitPoint] = {}
        for e in self.pairs:
            a, b = e.perimeter_a, e.perimeter_b
            if a != b:
                pair.setdefault((a, b), e)
                pair.setdefault((b, a), e)
        return pair

    @property
    def perimeter_ids(self) -> tuple[str, ...]:
        return self._index.ids

    def between(self, a: str, b: str) -> ExitPoint:
        """The pair between perimeters ``a`` and ``b``."""
        e = self._pair_index.get((a, b)) if a != b else None
        if e is not None:
            return e
        bad = a if a not in self._index.id_set else b
        raise AllocationError(
            f"perimeter {bad!r}", f"has no exit pair with {a if bad == b else b!r}"
        )

    def of(self, perimeter: str) -> tuple[ExitPoint, ...]:
        """Every pair with an exit point on ``perimeter``."""
        if perimeter not in self._index.id_set:
            raise AllocationError(f"perimeter {perimeter!r}", "is not in this exit-point table")
        return self._index.by_perimeter.get(perimeter, ())

    def exits_at(self, perimeter: str, index: int) -> tuple[ExitPoint, ...]:
        """Pairs whose exit point on ``perimeter`` is knot sample ``index``."""
        if perimeter not in self._index.id_set:
            raise AllocationError(f"perimeter {perimeter!r}", "is not in this exit-point table")
        return self._index.at.get((perimeter, int(index)), ())

    def is_exit(self, perimeter: str, index: int) -> bool:
        """Whether knot sample ``index`` of ``perimeter`` is an exit point (O(1)).

        Examples
        --------
        >>> import perimctl as pc
        >>> from perimctl.allocation.testing import AnalyticCircle as C
        >>> t = pc.exit_points([C("a", (0, 0), 1.0, n_knots=8), C("b", (3, 0), 1.0, n_knots=8)])
        >>> t.is_exit("a", 0), t.is_exit("a", 1), t.is_exit("b", 4), t.is_exit("c", 0)
        (True, False, True, False)
        """
        return (perimeter, int(index)) in self._index.at

    def check(
        self,
        perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike],
        *,
        cache: AllocationCache | None = None,
    ) -> dict[str, PerimeterLike]:
        """Perimeters by id, after checking the stored indices are still valid for them.

        Parameters
        ----------
        perimeters : sequence of PerimeterLike, or mapping of name to PerimeterLike
            The current perimeters (a mapping's keys must be the perimeters' names).
        cache : AllocationCache, optional
            With the same table and the same perimeter objects as the last check made
            with this cache, the check is not repeated.
        """
        return dict(self._checked(perimeters, cache))

    def _checked(
        self,
        perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike],
        cache: AllocationCache | None,
    ) -> dict[str, PerimeterLike]:
        objs, keys = _as_objects(perimeters)
        if cache is None:
            return self._check_full(objs, keys, None)
        key = (id(self), tuple(map(id, objs)), keys)
        if key == cache._check_key and cache._check_result is not None:
            return cache._check_result
        by_id = self._check_fast(objs, keys)
        if by_id is None:
            by_id = self._check_full(objs, keys, cache)
        if len(cache) > 2 * len(objs) + 16:  # forget the objects of earlier updates
            cache.prune(objs)
        cache._check_key = key
        cache._check_keep = (self, objs)  # keeps the ids of the key unique
        cache._check_result = by_id
        return by_id

    def _check_fast(
        self, objs: tuple[PerimeterLike, ...], keys: tuple[str, ...] | None
    ) -> dict[str, PerimeterLike] | None:
        """The usual case of :meth:`_checked` in a few list operations, or ``None``.

        The samples' values are checked when they are used (:meth:`AllocationCache.samples`).
        """
        names = [getattr(p, "name", None) for p in objs]
        if keys is None or names != list(keys) or not all(type(n) is str for n in names):
            return None
        try:
            counts = tuple(zip(names, [len(p.samples) for p in objs], strict=True))
        except TypeError:
            return None
        if counts != self.sample_counts:
            return None
        return dict(zip(names, objs, strict=True))

    def _check_full(
        self,
        objs: tuple[PerimeterLike, ...],
        keys: tuple[str, ...] | None,
        cache: AllocationCache | None,
    ) -> dict[str, PerimeterLike]:
        ids = check_perimeters(objs)
        if keys is not None:
            for k, name in zip(keys, ids, strict=True):
                if k != name:
                    raise AllocationError(f"perimeter {name!r}", f"is stored under the key {k!r}")
        by_id = dict(zip(ids, objs, strict=True))
        for name, n in self.sample_counts:
            if name not in by_id:
                raise AllocationError(
                    f"perimeter {name!r}", "is gone; recompute the exit points (merge/split)"
                )
            p = by_id[name]
            m = len(cache.samples(p) if cache is not None else _samples(p, name))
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
    P = len(ids)
    sizes = np.array([len(s) for s in samples], dtype=np.intp)
    starts = np.concatenate(([0], np.cumsum(sizes)))
    stacked = np.concatenate(samples) if P else np.zeros((0, 2))
    owner = np.repeat(np.arange(P), sizes)
    centre = np.array([s.mean(axis=0) for s in samples]).reshape(P, 2)
    reach = np.array([np.hypot(*(s - c).T).max() for s, c in zip(samples, centre, strict=True)])
    ia = np.zeros((P, P), dtype=np.intp)
    jb = np.zeros((P, P), dtype=np.intp)
    dab = np.zeros((P, P))
    for b in range(1, P):
        # The pairs (a, b) of every a < b at once. The closest pair's sample of a is the
        # first minimum over a's samples of the nearest-neighbour distance to b. A sample
        # x of a can only attain it if |x - c_b| - reach_b (a lower bound of its distance
        # to b) is at most the distance to b of any one sample of a, here the one nearest
        # c_b; only those samples are queried, each with the same answer as alone.
        n = starts[b]
        seg, cnt = starts[:b], sizes[:b]
        q = stacked[:n]
        dc = np.hypot(q[:, 0] - centre[b, 0], q[:, 1] - centre[b, 1])
        tree = cKDTree(samples[b])
        upper, _ = tree.query(q[_first_min(dc, seg, cnt)])
        keep = np.flatnonzero(dc - reach[b] <= upper[owner[:n]] * (1.0 + 1e-9) + 1e-12)
        dist = np.full(n, np.inf)
        j = np.zeros(n, dtype=np.intp)
        dist[keep], j[keep] = tree.query(q[keep])
        first = _first_min(dist, seg, cnt)  # lowest index of a on ties
        ia[:b, b] = first - seg
        jb[:b, b] = j[first]
        dab[:b, b] = dist[first]
    rows, cols = np.triu_indices(P, 1)  # (0, 1), (0, 2), ..., (1, 2), ...: input order
    pairs = [
        ExitPoint._make(ids[a], i, ids[b], k, d)
        for a, b, i, k, d in zip(
            rows.tolist(),
            cols.tolist(),
            ia[rows, cols].tolist(),
            jb[rows, cols].tolist(),
            dab[rows, cols].tolist(),
            strict=True,
        )
    ]
    return ExitPointTable(
        tuple(pairs), tuple((n, len(s)) for n, s in zip(ids, samples, strict=True))
    )


def _first_min(values: NDArray, starts: NDArray, sizes: NDArray) -> NDArray[np.intp]:
    """Index of the first minimum of every segment ``values[starts[k] : starts[k] + sizes[k]]``."""
    low = np.minimum.reduceat(values, starts)
    hit = np.flatnonzero(values == np.repeat(low, sizes))
    return hit[np.searchsorted(hit, starts)]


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

    def _check_perimeter(
        self, perimeter: PerimeterLike, cache: AllocationCache | None
    ) -> NDArray[np.float64]:
        """The knot samples of ``perimeter``, checked to be the tracked one with our count."""
        if perimeter.name != self.perimeter:
            raise AllocationError(
                f"perimeter {perimeter.name!r}", f"is not the tracked {self.perimeter!r}"
            )
        samples = (
            cache.samples(perimeter) if cache is not None else _samples(perimeter, perimeter.name)
        )
        n = len(samples)
        if n != self.n_samples:
            raise AllocationError(
                f"perimeter {perimeter.name!r}",
                f"has {n} knot samples, the visited set has {self.n_samples}; restart it",
            )
        return samples

    def unvisited_length(
        self,
        perimeter: PerimeterLike,
        *,
        rule: Literal["arc", "printed"] = "arc",
        cache: AllocationCache | None = None,
    ) -> float:
        """Eq. 3.27 for ``perimeter`` (must be the tracked one); see :func:`unvisited_length`.

        With ``cache`` the knot samples and the knot-interval lengths of the perimeter
        object are computed once (:class:`AllocationCache`).
        """
        samples = self._check_perimeter(perimeter, cache)
        if rule == "arc":
            seg = (
                cache.knot_segment_lengths(perimeter)
                if cache is not None
                else knot_segment_lengths(perimeter)
            )
            return unvisited_length(seg, self.mask, total=float(perimeter.length))
        if rule == "printed":
            s = samples[self.mask]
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
    own_unvisited_length : float or None
        Eq. 3.27 of the own perimeter; ``None`` when :func:`decide_swap` was told not
        to compute it (``unvisited=False``): it never changes the decision (erratum
        ``ALC-3.27-MOOT``).
    other_length, other_distance : float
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
    own_unvisited_length: float | None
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
    team: Team = "divide",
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
    team : {"divide", "multiply"}, optional
        ``"divide"`` (default; thesis alias ``"shared"``): :math:`C_e` divided by
        :math:`N`, reproduces Experiment 3. ``"multiply"`` (alias ``"printed"``): Eq. 3.7
        as printed, :math:`C_e \\propto N`. See :func:`perimctl.canonical_team`.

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


def swap_ruled_out(n_own: int, n_others: Sequence[int], *, team: Team = "divide") -> bool:
    r"""Whether no swap can happen at an exit point, from the team sizes alone (Sec. 3.3.5).

    With :math:`C_e = f(N)\, v_{max}\, L / (d + L)` (Eq. 3.3-3.7), the own perimeter
    (:math:`t_t = 0`) scores :math:`f(n_{own}) v_{max}` and another one at most
    :math:`f(n_{other} + 1) v_{max}`, since :math:`L / (d + L) \le 1`. :func:`swap_decision`
    swaps only for a strictly higher value, so when :math:`f(n_{other} + 1) \le f(n_{own})`
    for every candidate no swap is possible, whatever the lengths and distances:
    ``"divide"`` (:math:`f = 1/N`): every :math:`n_{other} + 1 \ge n_{own}`; ``"multiply"``
    (:math:`f = N`): every :math:`n_{other} + 1 \le n_{own}`. A necessary condition only:
    ``False`` means "decide with :func:`decide_swap`". The simulator uses it to skip the
    decision of a robot that cannot leave (e.g. the only robot on its perimeter).

    Parameters
    ----------
    n_own : int
        Robots on the own perimeter, this one included.
    n_others : sequence of int
        Robots on each candidate perimeter at this exit point.
    team : {"divide", "multiply"}
        As in :func:`swap_decision` (thesis aliases ``"shared"``, ``"printed"``).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.swap_ruled_out(1, [0, 2])            # alone on its perimeter: never leaves
    True
    >>> pc.swap_ruled_out(3, [1, 4])            # 3 robots here, 1 there: decide
    False
    """
    own = _team_factor([int(n_own) - 1], team, True)[0]  # N = n_own (this robot included)
    return bool(np.all(_team_factor(list(n_others), team, True) <= own))  # N = n_other + 1


def decide_swap(
    visited: VisitedSamples,
    position: ArrayLike,
    perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike],
    exits: ExitPointTable,
    counts: Mapping[str, int],
    *,
    v_max: float,
    team: Team = "divide",
    rule: Literal["arc", "printed"] = "arc",
    cache: AllocationCache | None = None,
    unvisited: bool = True,
) -> SwapDecision | None:
    """Swap decision for a robot on ``visited.perimeter`` at knot ``visited.last``.

    Returns ``None`` when that knot is not an exit point of the robot's perimeter.
    With several pairs at that knot, the best other perimeter is considered (the
    highest :math:`C_e` of :func:`swap_decision`; the first such pair on a tie).

    Parameters
    ----------
    visited : VisitedSamples
        The robot's visited set; its :attr:`~VisitedSamples.last` is where it is.
    position : array_like, shape (2,)
        Robot position (the distance to the paired exit point gives :math:`t_t`).
    perimeters : sequence of PerimeterLike, or mapping of name to PerimeterLike
        Current perimeters (lengths: ``polyline_length``, Eq. 3.4); e.g. the
        simulator's ``PerimeterSet.perimeters`` mapping as it is.
    exits : ExitPointTable
    counts : mapping
        Robots on each perimeter (this robot counted on its own).
    v_max, team, rule : optional
        See :func:`swap_decision` and :meth:`VisitedSamples.unvisited_length`.
    cache : AllocationCache, optional
        Memo of the per-perimeter quantities shared by the calls of one run; the
        decisions are the same with or without it.
    unvisited : bool, optional
        Compute the own unvisited length (Eq. 3.27, default). With ``t_t = 0`` it
        cannot change the decision (erratum ``ALC-3.27-MOOT``), and on a perimeter
        object not seen before it costs two arc-length quadratures (about 4 ms at
        degree 20), so a simulator that only needs the decision passes ``False``;
        :attr:`SwapDecision.own_unvisited_length` is then ``None``. The decision and
        every other field are the same.

    Returns
    -------
    SwapDecision or None

    Examples
    --------
    Three robots on the left piece of Experiment 3, one on the right one:

    >>> import perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> L, R = C("L", (-1.2, 0), 1.0, n_knots=24), C("R", (1.6, 0), 1.5, n_knots=36)
    >>> t, cache = pc.exit_points([L, R]), pc.AllocationCache()
    >>> v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    >>> d = pc.decide_swap(v, L.samples[0], {"L": L, "R": R}, t, {"L": 3, "R": 1},
    ...                    v_max=0.5, cache=cache)
    >>> d.swap, d.other_perimeter, d.entry_index
    (True, 'R', 18)
    """
    by_id = exits._checked(perimeters, cache)
    own = visited.perimeter
    if own not in by_id:
        raise AllocationError(f"perimeter {own!r}", "is not among the current perimeters")
    here = exits.exits_at(own, visited.last) if visited.last >= 0 else ()
    if not here:
        return None
    x = check_positions(np.reshape(np.asarray(position, dtype=float), (1, -1)))[0]
    if unvisited:
        Lu: float | None = visited.unvisited_length(by_id[own], rule=rule, cache=cache)
        if not (np.isfinite(Lu) and Lu >= 0):
            raise AllocationError("own_unvisited_length", f"must be finite and >= 0, got {Lu!r}")
    else:
        visited._check_perimeter(by_id[own], cache)
        if rule not in ("arc", "printed"):
            raise AllocationError("rule", f"must be 'arc' or 'printed', got {rule!r}")
        Lu = None
    n_own = int(counts.get(own, 1))
    if n_own < 1:
        raise AllocationError("n_own", f"must be an integer >= 1 (this robot), got {n_own!r}")
    others = [e.other(own) for e in here]
    entry = [e.index_on(o) for e, o in zip(here, others, strict=True)]
    n_other = [int(counts.get(o, 0)) for o in others]
    for n in n_other:
        if n < 0:
            raise AllocationError("n_other", f"must be an integer >= 0, got {n!r}")
    # the paired exit points: only these samples are used, so only these are checked
    # (the full per-perimeter check, with its error message, when something is off)
    try:
        xy = np.array(
            [np.asarray(by_id[o].samples)[j] for o, j in zip(others, entry, strict=True)],
            dtype=float,
        )
    except (TypeError, ValueError, IndexError):
        xy = np.zeros((0, 0))
    if xy.shape != (len(others), 2) or not np.isfinite(xy).all():
        xy = np.array([_samples(by_id[o], o)[j] for o, j in zip(others, entry, strict=True)])
    dist = np.hypot(xy[:, 0] - x[0], xy[:, 1] - x[1])
    # only candidates that can be the best are scored: Eq. 3.4 of a new perimeter object
    # costs a pass over its calculated samples, and an exit knot carries ~17 pairs at 192
    # perimeters; the others are bounded above by the control-polygon length
    sub = _candidates_to_score([by_id[o] for o in others], dist, n_other, v_max, team, cache)
    length = {i: float(by_id[others[i]].polyline_length) for i in sub}
    # one vectorised Eq. 3.3-3.7 for the own value (first column) and the candidates;
    # elementwise the same arithmetic as one swap_decision per pair
    # t_t = 0: C_e = f(N) v_max for every L (L / (0 + L) == 1.0 exactly; the limit at 0)
    own_L = Lu if Lu is not None and Lu > 0 else 1.0
    ce = coverage_efficiency(
        [own_L, *(length[i] for i in sub)],
        np.concatenate(([0.0], dist[sub]))[None, :],
        [n_own - 1, *(n_other[i] for i in sub)],
        v_max=v_max,
        count_self=True,
        team=team,
    )[0]
    best = int(np.argmax(ce[1:]))  # the first of equally good pairs, as a strict '>' scan
    k = sub[best]
    ce = np.concatenate((ce[:1], ce[1 + best : 2 + best]))
    k_ce = 1
    return SwapDecision(
        swap=bool(ce[k_ce] > ce[0]),
        own_perimeter=own,
        other_perimeter=others[k],
        own_efficiency=float(ce[0]),
        other_efficiency=float(ce[k_ce]),
        own_unvisited_length=None if Lu is None else float(Lu),
        other_length=length[k],
        other_distance=float(dist[k]),
        n_own=n_own,
        n_other=n_other[k],
        entry_index=int(entry[k]),
    )


@njit
def _control_polygon_length(c, k):  # pragma: no cover - compiled
    """Length of the control polygon of a 2-D B-spline; one closed period if periodic."""
    m = c.shape[0]
    wrap = m - k >= 2
    if wrap:
        for j in range(k):
            if c[m - k + j, 0] != c[j, 0] or c[m - k + j, 1] != c[j, 1]:
                wrap = False
                break
    n = m - k if wrap else m
    total = 0.0
    for i in range(n - 1):
        total += math.hypot(c[i + 1, 0] - c[i, 0], c[i + 1, 1] - c[i, 1])
    if wrap:
        total += math.hypot(c[0, 0] - c[n - 1, 0], c[0, 1] - c[n - 1, 1])
    return total


def _polyline_bound(p: PerimeterLike) -> float:
    """An upper bound of ``p.polyline_length`` (inf if unknown), without sampling the curve.

    The polyline through points of a curve is at most its arc length, and the arc length
    of a B-spline over its base interval is at most the length of its control polygon
    (its derivative is a B-spline on the coefficient differences; each basis function
    integrates to at most ``(t_{i+k} - t_i) / k``). With periodic coefficients
    (``c[m - k:] == c[:k]``) one period of the polygon, closed, is enough.
    """
    spl = getattr(p, "spline", None)
    c = getattr(spl, "c", None)
    k = getattr(spl, "k", None)
    if not (isinstance(c, np.ndarray) and c.ndim == 2 and c.shape[1] == 2 and c.shape[0] >= 2):
        return np.inf
    if not isinstance(k, (int, np.integer)) or getattr(spl, "extrapolate", None) != "periodic":
        return np.inf
    return float(_control_polygon_length(np.ascontiguousarray(c, dtype=np.float64), int(k)))


def _candidates_to_score(
    perimeters: Sequence[PerimeterLike],
    dist: NDArray[np.float64],
    n_other: Sequence[int],
    v_max: Any,
    team: Any,
    cache: AllocationCache | None = None,
) -> list[int]:
    """Indices (ascending) of the candidates whose exact :math:`C_e` can be the highest.

    Candidates are scored in decreasing order of an upper bound of :math:`C_e` (the
    polyline length replaced by :func:`_polyline_bound`, with a 1e-9 margin, or by the
    length itself when the cache already knows it) until the next bound is below the
    best exact value: the rest cannot reach it, nor tie. Whenever the bound cannot be
    used (unknown inputs) every candidate is scored, so validation and errors stay
    those of the full computation.
    """
    m = len(perimeters)
    everything = list(range(m))
    if m <= 1 or team not in TEAM_ALIASES:
        return everything
    if isinstance(v_max, (int, float, np.floating, np.integer)) and not isinstance(v_max, bool):
        v = float(v_max)
    else:
        try:
            va = np.asarray(v_max, dtype=float)
        except (TypeError, ValueError):
            return everything
        if va.size != 1:
            return everything
        v = float(va.reshape(-1)[0])
    if not (math.isfinite(v) and v > 0):
        return everything
    if cache is None:
        U = [_polyline_bound(p) * (1.0 + 1e-9) for p in perimeters]
    else:
        entries = [cache._entry(p) for p in perimeters]
        if all("polyline" in e for e in entries):
            return everything  # all lengths known: scoring them all costs nothing more
        U = []
        for p, e in zip(perimeters, entries, strict=True):
            u = e.get("polyline")
            if u is None:
                u = e.get("bound")
                if u is None:
                    u = e["bound"] = _polyline_bound(p) * (1.0 + 1e-9)
            U.append(u)
    # small lists (tens of candidates): plain float arithmetic beats numpy's call overhead
    multiply = TEAM_ALIASES[team] == "multiply"
    fac = [(n + 1.0) if multiply else 1.0 / (n + 1.0) for n in n_other]
    d = dist.tolist()
    ub = [
        f * v * (u / (di + u)) if math.isfinite(u) else math.inf
        for f, u, di in zip(fac, U, d, strict=True)
    ]
    if all(x == math.inf for x in ub):
        return everything
    chosen: list[int] = []
    best = -math.inf
    for i in sorted(range(m), key=lambda i: -ub[i]):  # stable: ties keep index order
        if ub[i] < best:
            break
        L = float(perimeters[i].polyline_length)
        if not (math.isfinite(L) and L > 0):
            return everything  # let the full computation report it
        if cache is not None:
            cache._entry(perimeters[i])["polyline"] = L
        chosen.append(i)
        best = max(best, fac[i] * v * (L / (d[i] + L)))
    return sorted(chosen)
