"""Exit points between perimeters, as knot-sample indices (thesis Sec. 3.3.5).

For every pair of perimeters the closest pair of knot samples, one on each (found with
:class:`scipy.spatial.cKDTree`): where a robot tracking one perimeter may leave it for
the other (:mod:`perimctl.allocation.swap`). They are stored as knot-sample *indices*,
so they follow the deformation of the perimeters without recomputation (the coordinates
are looked up in the current perimeters); after a merge or split the knot vectors change
and the table must be recomputed (:meth:`ExitPointTable.check` refuses perimeters whose
sample count changed, :meth:`ExitPointTable.updated` recomputes it).

Also here: the knot index nearest to a point (:func:`knot_index_at`) and the spline arc
length of every knot interval (:func:`knot_segment_lengths`, the pieces of Eq. 3.27).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from .efficiency import AllocationError, PerimeterLike, check_perimeters, check_positions

if TYPE_CHECKING:
    from ._cache import _AllocationCache

__all__ = [
    "ExitPoint",
    "ExitPointTable",
    "closest_sample_pair",
    "exit_points",
    "knot_index_at",
    "knot_segment_lengths",
]


def _samples(p: PerimeterLike, name: str) -> NDArray[np.float64]:
    s = np.asarray(p.samples, dtype=float)
    if s.ndim != 2 or s.shape[1] != 2 or s.shape[0] < 1:
        raise AllocationError(f"perimeter {name!r}", f"samples must be (n, 2), got {s.shape}")
    if not np.isfinite(s).all():
        raise AllocationError(f"perimeter {name!r}", "has non-finite samples")
    return s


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

    def _pairs_at(self, perimeter: str, index: int) -> tuple[ExitPoint, ...]:
        """:meth:`exits_at`, empty for an unknown perimeter (one lookup: the hot path)."""
        return self._index.at.get((perimeter, index), ())

    def check(
        self, perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike]
    ) -> dict[str, PerimeterLike]:
        """Perimeters by id, after checking the stored indices are still valid for them.

        Parameters
        ----------
        perimeters : sequence of PerimeterLike, or mapping of name to PerimeterLike
            The current perimeters (a mapping's keys must be the perimeters' names).

        Returns
        -------
        dict
            Name -> perimeter.

        Raises
        ------
        AllocationError
            A perimeter is gone, stored under another key, or its knot-sample count
            changed (recompute the table after a merge or split).
        """
        return dict(self._checked(perimeters, None))

    def _checked(
        self,
        perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike],
        cache: _AllocationCache | None,
    ) -> dict[str, PerimeterLike]:
        """:meth:`check` (the returned dict is shared: do not modify it).

        With a per-run ``cache``, the same table checked against the same perimeter
        objects as the last time is not checked again.
        """
        objs, keys = _as_objects(perimeters)
        if cache is None:
            return self._check_full(objs, keys, None)
        by_id = cache.last_check(self, objs, keys)
        if by_id is not None:
            return by_id
        by_id = self._check_fast(objs, keys)
        if by_id is None:
            by_id = self._check_full(objs, keys, cache)
        if len(cache) > 2 * len(objs) + 16:  # forget the objects of earlier updates
            cache.prune(objs)
        cache.remember_check(self, objs, keys, by_id)
        return by_id

    def _check_fast(
        self, objs: tuple[PerimeterLike, ...], keys: tuple[str, ...] | None
    ) -> dict[str, PerimeterLike] | None:
        """The usual case of :meth:`_checked` in a few list operations, or ``None``.

        The samples' values are checked when they are used (the per-run cache's ``samples``).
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
        cache: _AllocationCache | None,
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


#: Above this many perimeters the simulator uses :class:`RowExitPointTable` (pairs on demand).
LAZY_EXIT_PERIMETERS = 64


class RowExitPointTable(ExitPointTable):
    """The exit-point table of :func:`exit_points`, computed one perimeter at a time on demand.

    The same pairs as :func:`exit_points` (the closest pair of knot samples of every two
    perimeters, in input order), but a perimeter's pairs are only computed when a lookup
    on that perimeter needs them (:meth:`is_exit`, :meth:`exits_at`, :meth:`of`): one
    k-d tree query of every other perimeter's samples, O(P) for a row instead of O(P^2)
    for the table. Pairs already known for an unchanged perimeter pair are carried over
    from a previous table (:meth:`successor`), so after a merge or split only the pairs
    of the new perimeters are computed, and only when asked for.

    Equal to :func:`exit_points` pair for pair, except possibly which of several samples
    at exactly the same distance is named (a measure-zero tie; the eager table keeps the
    lowest index on the first perimeter of the pair).

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.allocation.exit_table import RowExitPointTable
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> ps = [C("a", (0, 0), 1.0, n_knots=8), C("b", (3, 0), 1.0, n_knots=8),
    ...       C("c", (0, 5), 1.0, n_knots=8)]
    >>> lazy, full = RowExitPointTable.of_perimeters(ps), pc.exit_points(ps)
    >>> lazy.is_exit("a", 0), lazy.rows_computed
    (True, 1)
    >>> [(e.perimeter_a, e.index_a, e.perimeter_b, e.index_b) for e in lazy.pairs] == [
    ...     (e.perimeter_a, e.index_a, e.perimeter_b, e.index_b) for e in full.pairs]
    True
    """

    _state: dict[str, Any]  # what the rows are computed from, and the rows computed

    def __init__(self) -> None:  # use of_perimeters()
        raise TypeError("use RowExitPointTable.of_perimeters(perimeters)")

    @classmethod
    def of_perimeters(
        cls,
        perimeters: Sequence[PerimeterLike],
        *,
        known: Mapping[tuple[str, str], ExitPoint] | None = None,
    ) -> RowExitPointTable:
        """The table of ``perimeters`` (nothing computed yet; ``known``: pairs to keep)."""
        ids = check_perimeters(perimeters)
        samples = [_samples(p, n) for p, n in zip(perimeters, ids, strict=True)]
        self = object.__new__(cls)
        object.__setattr__(
            self, "sample_counts", tuple((n, len(s)) for n, s in zip(ids, samples, strict=True))
        )
        sizes = np.array([len(s) for s in samples], dtype=np.intp)
        state = {
            "ids": ids,
            "pos": {n: k for k, n in enumerate(ids)},
            "samples": samples,
            "stacked": np.concatenate(samples) if ids else np.zeros((0, 2)),
            "starts": np.concatenate(([0], np.cumsum(sizes)))[:-1].astype(np.intp),
            "sizes": sizes,
            "pairs": dict(known or {}),  # (a, b) in input order -> ExitPoint
            "rows": {},  # perimeter -> {knot: (ExitPoint, ...)}
            "of": {},  # perimeter -> (ExitPoint, ...)
        }
        object.__setattr__(self, "_state", state)
        return self

    # the full table, materialised on demand (plots, coordinates, equality checks)
    @property
    def pairs(self) -> tuple[ExitPoint, ...]:
        st = self._state
        for name in st["ids"]:
            self._row(name)
        ids, pos, known = st["ids"], st["pos"], st["pairs"]
        out = [known[(a, b)] for a in ids for b in ids if pos[a] < pos[b]]
        return tuple(out)

    @property
    def rows_computed(self) -> int:
        """How many perimeters' pairs have been computed so far."""
        return len(self._state["rows"])

    @property
    def perimeter_ids(self) -> tuple[str, ...]:
        return self._state["ids"]

    def successor(self, perimeters: Sequence[PerimeterLike]) -> RowExitPointTable:
        """A table of ``perimeters`` keeping the pairs known here that are still valid.

        A pair stays valid while both perimeters exist under the same names with the same
        knot-sample counts (its indices then still name the same samples, Sec. 3.3.5).
        """
        st = self._state
        now = {p.name: len(_samples(p, p.name)) for p in perimeters}
        old = dict(self.sample_counts)
        keep = {
            k: e
            for k, e in st["pairs"].items()
            if now.get(k[0]) == old.get(k[0]) and now.get(k[1]) == old.get(k[1])
        }
        return RowExitPointTable.of_perimeters(perimeters, known=keep)

    def _row(self, perimeter: str) -> dict[int, tuple[ExitPoint, ...]]:
        """The pairs of ``perimeter`` grouped by its knot index (computed once)."""
        st = self._state
        row = st["rows"].get(perimeter)
        if row is not None:
            return row
        ids, pos, known = st["ids"], st["pos"], st["pairs"]
        a = pos[perimeter]
        others = [
            b for b in range(len(ids))
            if b != a and (ids[min(a, b)], ids[max(a, b)]) not in known
        ]  # fmt: skip
        if others:
            self._compute(a, np.array(others, dtype=np.intp))
        pairs = [
            known[(ids[min(a, b)], ids[max(a, b)])] for b in range(len(ids)) if b != a
        ]  # input order of the pairs of one perimeter: by the other perimeter's index
        grouped: dict[int, list[ExitPoint]] = {}
        for e in pairs:
            grouped.setdefault(e.index_on(perimeter), []).append(e)
        row = {j: tuple(es) for j, es in grouped.items()}
        st["rows"][perimeter] = row
        st["of"][perimeter] = tuple(pairs)
        return row

    def _compute(self, a: int, others: NDArray[np.intp]) -> None:
        """Pairs of perimeter ``a`` with ``others`` (indices): one tree query for all."""
        st = self._state
        ids, samples, stacked = st["ids"], st["samples"], st["stacked"]
        starts, sizes = st["starts"][others], st["sizes"][others]
        pick = np.concatenate([np.arange(s, s + n) for s, n in zip(starts, sizes, strict=True)])
        dist, near = cKDTree(samples[a]).query(stacked[pick])
        seg = np.concatenate(([0], np.cumsum(sizes)))[:-1]
        first = _first_min(dist, seg, sizes)  # the first sample of b at the least distance
        for b, f, s0 in zip(others.tolist(), first.tolist(), seg.tolist(), strict=True):
            y, x, d = f - s0, int(near[f]), float(dist[f])
            if a < b:
                e = ExitPoint._make(ids[a], x, ids[b], y, d)
                st["pairs"][(ids[a], ids[b])] = e
            else:
                e = ExitPoint._make(ids[b], y, ids[a], x, d)
                st["pairs"][(ids[b], ids[a])] = e

    def _known(self, perimeter: str) -> None:
        if perimeter not in self._state["pos"]:
            raise AllocationError(f"perimeter {perimeter!r}", "is not in this exit-point table")

    def between(self, a: str, b: str) -> ExitPoint:
        self._known(a)
        self._known(b)
        if a == b:
            raise AllocationError(f"perimeter {a!r}", f"has no exit pair with {b!r}")
        pos = self._state["pos"]
        self._row(a)
        key = (a, b) if pos[a] < pos[b] else (b, a)
        return self._state["pairs"][key]

    def of(self, perimeter: str) -> tuple[ExitPoint, ...]:
        self._known(perimeter)
        self._row(perimeter)
        return self._state["of"][perimeter]

    def exits_at(self, perimeter: str, index: int) -> tuple[ExitPoint, ...]:
        self._known(perimeter)
        return self._row(perimeter).get(int(index), ())

    def is_exit(self, perimeter: str, index: int) -> bool:
        if perimeter not in self._state["pos"]:
            return False
        return int(index) in self._row(perimeter)

    def _pairs_at(self, perimeter: str, index: int) -> tuple[ExitPoint, ...]:
        if perimeter not in self._state["pos"]:
            return ()
        return self._row(perimeter).get(index, ())

    def updated(self, perimeters: Sequence[PerimeterLike]) -> ExitPointTable:
        return self if self.is_valid_for(perimeters) else self.successor(perimeters)
