"""Per-run memo of what the swap decision derives from perimeter objects (private).

:func:`perimctl.decide_swap` needs, for every call, the validated knot samples of the
perimeters, the knot-interval arc lengths of the robot's own perimeter
(:func:`~perimctl.allocation.exit_table.knot_segment_lengths`, a quadrature), bounds and
lengths of the candidate perimeters, and the check that the exit table still fits the
current perimeters. All depend only on the perimeter objects, which never change (a
refit, merge or split makes *new* objects, even under the same name), so a simulation
run computes them once per object. The policies of :mod:`perimctl.allocation.policy`
own one :class:`_AllocationCache` per run (``reset()`` starts a new one).

Entries are keyed by the perimeter objects themselves, held by the memo: an entry can
never be found for another object. Only objects compared by identity are memoised
(``perimctl.Perimeter`` and every class without its own ``__eq__``); for any other
object every quantity is computed afresh, with the same result.
"""

from __future__ import annotations

from collections.abc import Iterable
from operator import is_
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .efficiency import PerimeterLike

if TYPE_CHECKING:
    from .exit_table import ExitPointTable

__all__: list[str] = []


class _AllocationCache:
    """Memo of the per-perimeter-object quantities of one run's swap decisions.

    It stays small by itself: whenever the exit-table check sees a new set of perimeter
    objects and the memo holds more than about twice as many, entries of objects not in
    that set are dropped (:meth:`prune` does the same explicitly). No results are ever
    stale: a new object is a new key.

    Examples
    --------
    >>> from perimctl.allocation._cache import _AllocationCache
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> a, b = C("a", (0, 0), 1.0, n_knots=8), C("b", (3, 0), 1.0, n_knots=8)
    >>> cache = _AllocationCache()
    >>> seg = cache.knot_segment_lengths(a)
    >>> seg is cache.knot_segment_lengths(a), len(cache)
    (True, 1)
    >>> cache.prune([b]), len(cache)
    (None, 0)
    """

    __slots__ = ("_check_keys", "_check_objs", "_check_result", "_check_table", "_entries")

    def __init__(self) -> None:
        self._entries: dict[PerimeterLike, dict[str, Any]] = {}
        self._check_table: ExitPointTable | None = None
        self._check_objs: tuple[PerimeterLike, ...] = ()
        self._check_keys: tuple[str, ...] | None = None
        self._check_result: dict[str, PerimeterLike] | None = None

    def __len__(self) -> int:
        """Number of perimeter objects with memoised quantities."""
        return len(self._entries)

    def entry(self, perimeter: PerimeterLike) -> dict[str, Any]:
        """The memo of one perimeter object (a throw-away dict if it cannot be memoised)."""
        if type(perimeter).__eq__ is not object.__eq__:
            return {}  # compared by value: equal objects must not share an entry
        try:
            e = self._entries.get(perimeter)
            if e is None:
                e = self._entries[perimeter] = {}
        except TypeError:  # unhashable: not memoised
            return {}
        return e

    def samples(self, perimeter: PerimeterLike) -> NDArray[np.float64]:
        """The perimeter's knot samples as a checked ``(n, 2)`` float array."""
        from .exit_table import _samples

        e = self.entry(perimeter)
        s = e.get("samples")
        if s is None:
            s = e["samples"] = _samples(perimeter, perimeter.name)
        return s

    def knot_segment_lengths(self, perimeter: PerimeterLike) -> NDArray[np.float64]:
        """:func:`~perimctl.allocation.exit_table.knot_segment_lengths`, once per object."""
        from .exit_table import knot_segment_lengths

        e = self.entry(perimeter)
        s = e.get("segments")
        if s is None:
            s = knot_segment_lengths(perimeter)
            s.setflags(write=False)
            e["segments"] = s
        return s

    def last_check(
        self,
        table: ExitPointTable,
        objs: tuple[PerimeterLike, ...],
        keys: tuple[str, ...] | None,
    ) -> dict[str, PerimeterLike] | None:
        """The result of the last exit-table check if it was of these very objects."""
        if (
            self._check_result is not None
            and table is self._check_table
            and len(objs) == len(self._check_objs)
            and keys == self._check_keys
            and all(map(is_, objs, self._check_objs))
        ):
            return self._check_result
        return None

    def remember_check(
        self,
        table: ExitPointTable,
        objs: tuple[PerimeterLike, ...],
        keys: tuple[str, ...] | None,
        result: dict[str, PerimeterLike],
    ) -> None:
        """Store a passed exit-table check (it holds the table and the objects)."""
        self._check_table, self._check_objs, self._check_keys = table, objs, keys
        self._check_result = result

    def prune(self, keep: Iterable[PerimeterLike]) -> None:
        """Forget every perimeter object not in ``keep``."""
        alive = {id(p) for p in keep}  # ids of objects alive during this call only
        self._entries = {p: v for p, v in self._entries.items() if id(p) in alive}
        if self._check_result is not None and not all(id(p) in alive for p in self._check_objs):
            self.clear_check()

    def clear_check(self) -> None:
        """Forget the last exit-table check (the next one is done in full)."""
        self._check_table, self._check_objs, self._check_keys = None, (), None
        self._check_result = None

    def clear(self) -> None:
        """Forget everything."""
        self._entries = {}
        self.clear_check()
