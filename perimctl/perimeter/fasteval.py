"""Batched evaluation of many perimeters at once: points, derivatives, closest points.

The simulator evaluates, at every step and for every robot, the point and the first and
second ``u``-derivatives of the robot's perimeter (the feed-forward of Eq. 3.23-3.24) and,
for robots in transit, the closest point of the curve (Sec. 3.1.3.1). Evaluating the
B-splines one perimeter at a time (degree-20 de Boor, O(k^2) per point, plus a call per
perimeter) makes the loop over perimeters dominate large teams. Every perimeter already
has its local polynomial form on every knot interval (the power form of its
parametrisation, :class:`~perimctl.perimeter.basis._PowerForm`, and its power table,
computed by the refit); this module stacks those of all perimeters in one table, so that
point, ``P_u`` and ``P_uu`` of any number of (robot, perimeter) pairs come from one
compiled pass (Horner's rule on the interval's piece, :mod:`perimctl._kernels.frames`;
the simulator's per-step kernels read the same tables).

* :class:`SplineTables` caches what depends only on the parametrisations of a slot
  sequence (the search keys, midpoints and half-widths of all intervals; refits keep
  them), keyed by the power forms themselves. Make one per simulation run; it holds the
  parametrisations it has seen until :meth:`SplineTables.prune`.
* :class:`PerimeterBatch` is the stacked table of a list of perimeters, with
  :meth:`~PerimeterBatch.frames` (point, ``P_u``, ``P_uu``) and
  :meth:`~PerimeterBatch.closest_point` (the one closest-point algorithm of the package,
  also behind :meth:`Perimeter.closest_point`: nearest calculated samples, then
  safeguarded Newton steps, compiled over all queries).

The results equal the scipy evaluation to rounding (about 1e-13 relative at degree 20,
``tests/test_fasteval.py``).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> from perimctl.perimeter.fasteval import SplineTables
>>> a = pc.Perimeter(pc.circle(n=40), name="A", degree=5)
>>> b = pc.Perimeter(pc.ellipse(a=2.0, b=1.0, n=40), name="B", degree=5)
>>> batch = SplineTables().batch([a, b])
>>> p, d1, d2 = batch.frames(np.array([0, 1]), np.array([0.25, 0.5]))
>>> np.allclose(p, [a.evaluate(0.25), b.evaluate(0.5)], atol=1e-12)
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.frames import (
    FrameTables,
    _block_radii,
    _closest_many,
    _frames_many,
)
from ..errors import InputError
from .basis import _PowerForm
from .refit import RefitTables
from .spline import Perimeter

__all__ = ["PerimeterBatch", "SplineTables"]


class SplineTables:
    """Cache of the local polynomial forms of perimeters (one per simulation run).

    The power form of a parametrisation is built once, by its perimeter, and shared by
    its refits; a refit that keeps the parametrisation comes with its power table already
    computed (:meth:`Perimeter.refit`), so a batch only stacks tables.

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.perimeter.fasteval import SplineTables
    >>> tables = SplineTables()
    >>> per = pc.Perimeter(pc.circle(n=30), degree=3)
    >>> moved = per.refit(per.samples * 1.1)
    >>> batch = tables.batch([per, moved, None])
    >>> batch.slot.tolist(), tables.n_parametrisations     # refits share the parametrisation
    ([0, 1, -1], 1)
    """

    def __init__(self) -> None:
        # parametrisations seen (their power forms, hashed by identity) and the layouts
        # of slot sequences of them; both forget what prune does not keep
        self._forms: dict[_PowerForm, None] = {}
        self._layouts: dict[tuple[_PowerForm, ...], tuple] = {}

    def copy(self) -> SplineTables:
        """A new cache that starts with this one's entries (they are never modified)."""
        new = SplineTables()
        new._forms = dict(self._forms)
        new._layouts = dict(self._layouts)
        return new

    def _layout_of(self, forms: tuple[_PowerForm, ...]) -> tuple:
        """Search keys, midpoints, inverse half-widths and periods of a slot sequence.

        They depend only on the parametrisations in slot order, which refits keep, so
        they are cached per sequence (keyed by the power forms themselves).
        """
        hit = self._layouts.get(forms)
        if hit is not None:
            return hit
        n_int = [pf.left.size for pf in forms]
        # search key: slot s occupies [2 s, 2 s + 1) (period 1 plus a gap of 1)
        key = np.concatenate([pf.left for pf in forms])
        key += np.repeat(2.0 * np.arange(len(forms)), n_int)
        layout = (
            key,
            np.concatenate([pf.mid for pf in forms]),
            1.0 / np.concatenate([pf.half for pf in forms]),
            np.array([pf.t0 for pf in forms]),
            np.array([pf.period for pf in forms]),
            all(pf.t0 == 0.0 and pf.period == 1.0 for pf in forms),
        )
        # (left writable: read-only arrays would give the kernels a second signature)
        self._layouts[forms] = layout
        for pf in forms:
            self._forms[pf] = None
        return layout

    @property
    def n_parametrisations(self) -> int:
        """Number of cached parametrisations (knot vectors)."""
        return len(self._forms)

    def prune(self, keep: Sequence[Perimeter | None]) -> None:
        """Forget every parametrisation (and layout) not of a perimeter in ``keep``."""
        live = {p._basis.power_form: None for p in keep if p is not None}
        self._forms = {pf: None for pf in self._forms if pf in live}
        self._layouts = {k: v for k, v in self._layouts.items() if all(pf in live for pf in k)}

    def batch(self, perimeters: Sequence[Perimeter | None]) -> PerimeterBatch:
        """Stack the given perimeters (None entries get slot -1).

        Slots follow the first appearance of each perimeter, except for a batch of
        exactly the perimeters of one batched refit (the moving perimeters of a
        :class:`~perimctl.PerimeterSet` update, each once, in any order): its slots are
        their ring order, and its tables are the refit's own outputs, not copies
        (:class:`~perimctl.perimeter.refit.RefitTables`). :attr:`PerimeterBatch.slot`
        says where each entry went in either case.

        Parameters
        ----------
        perimeters : sequence of Perimeter or None
            E.g. each robot's assigned perimeter; repeated objects share one slot.

        Returns
        -------
        PerimeterBatch
        """
        slot = np.full(len(perimeters), -1, dtype=np.intp)
        distinct: dict[int, int] = {}
        objs: list[Perimeter] = []
        for r, per in enumerate(perimeters):
            if per is None:
                continue
            s = distinct.get(id(per))
            if s is None:
                if not isinstance(per, Perimeter):
                    raise InputError(
                        f"perimeters[{r}]", f"must be a Perimeter or None, got {type(per)}"
                    )
                s = distinct[id(per)] = len(objs)
                objs.append(per)
            slot[r] = s
        refit = _one_refit(objs)
        if refit is not None:  # exactly the perimeters of one batched refit: its tables
            stacked, rows = refit
            if rows != list(range(len(rows))):  # slots in ring order
                order = [objs[0]] * len(objs)
                for p, i in zip(objs, rows, strict=True):
                    order[i] = p
                objs = order
                slot = np.where(slot >= 0, np.array(rows, dtype=np.intp)[slot], -1)
            return PerimeterBatch(self, tuple(objs), slot, _refit=stacked)
        return PerimeterBatch(self, tuple(objs), slot)


class PerimeterBatch:
    """Several perimeters stacked for vectorised evaluation (see :class:`SplineTables`).

    Attributes
    ----------
    perimeters : tuple of Perimeter
        The distinct perimeters, in slot order.
    slot : ndarray of int, shape (len(input),)
        Slot of every entry of the list the batch was made from (-1 for None).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> from perimctl.perimeter.fasteval import SplineTables
    >>> per = pc.Perimeter(pc.circle(n=60, radius=2.0), degree=20)
    >>> batch = SplineTables().batch([per])
    >>> u, dist = batch.closest_point(np.array([0]), np.array([[3.0, 0.0]]))
    >>> float(u[0]) + 0.0, round(float(dist[0]), 9)
    (0.0, 1.0)
    """

    def __init__(
        self,
        tables: SplineTables,
        perimeters: tuple[Perimeter, ...],
        slot: NDArray,
        *,
        _refit: RefitTables | None = None,
    ) -> None:
        self.perimeters = perimeters
        self.slot = slot
        self._tab: FrameTables | None = None
        # (the stacked outputs of the one batched refit that made exactly these
        # perimeters, in slot order: the tables without a copy)
        self._refit = _refit
        if not perimeters:
            return
        if _refit is not None:
            self._power = _refit.power
            layout = tables._layout_of(_refit.forms)
            self._key, self._mid, self._inv_half, self._t0, self._period, self._unit = layout
            self._kp1 = _refit.power.shape[1]
            return
        forms = tuple(p._basis.power_form for p in perimeters)
        kmax = max(pf.degree for pf in forms)
        parts = [p._power_table for p in perimeters]  # (computed by the refit, or once)
        if any(pf.degree < kmax for pf in forms):  # mixed degrees: pad with zero powers
            parts = [np.pad(t, ((0, 0), (0, kmax + 1 - t.shape[1]), (0, 0))) for t in parts]
        self._power = np.concatenate(parts)  # (T, k + 1, 2): all intervals of all slots
        layout = tables._layout_of(forms)
        self._key, self._mid, self._inv_half, self._t0, self._period, self._unit = layout
        self._kp1 = kmax + 1

    def frames(self, slot: ArrayLike, u: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """Point, first and second ``u``-derivatives at parameters ``u`` (any real ``u``).

        Parameters
        ----------
        slot : array_like of int, shape (P,)
            Slot of each query (``>= 0``).
        u : array_like, shape (P,) or (P, C)
            Parameters (periodic: wrapped like the spline's periodic extrapolation).

        Returns
        -------
        p, d1, d2 : ndarray, shape ``u.shape + (2,)``
            Equal to ``spline(u)``, ``spline(u, 1)``, ``spline(u, 2)`` to rounding.
        """
        s = np.asarray(slot, dtype=np.int64)
        u = np.asarray(u, dtype=float)
        if u.ndim == 2:
            s = np.broadcast_to(s[:, None], u.shape)
        shape = u.shape
        out = np.empty((u.size, 3, 2))
        _frames_many(
            self.kernel_tables(), np.ascontiguousarray(s).reshape(-1),
            np.ascontiguousarray(u).reshape(-1), out,
        )  # fmt: skip
        return (
            out[:, 0].reshape((*shape, 2)),
            out[:, 1].reshape((*shape, 2)),
            out[:, 2].reshape((*shape, 2)),
        )

    def kernel_tables(self) -> FrameTables:
        """The batch's arrays as the record the compiled kernels take (built once).

        :class:`~perimctl._kernels.frames.FrameTables` (a named tuple
        ``(key, mid, inv_half, power, unit, t0, period, calc, radii)``).
        """
        if self._tab is None:
            self._tab = _tables_of(self)
        return self._tab

    def closest_point(
        self,
        slot: ArrayLike,
        points: ArrayLike,
        *,
        candidates: int = 4,
        iterations: int = 8,
        tol: float = 1e-13,
    ) -> tuple[NDArray, NDArray]:
        """Closest curve points, the algorithm of :meth:`Perimeter.closest_point` batched.

        The ``candidates`` nearest calculated samples of the query's perimeter (an exact
        block-pruned search over its calculated samples) start ``iterations`` Newton steps on
        ``(P(u) - q) . P_u(u) = 0``, each limited to one calculated-sample spacing, with
        the same safeguard; the closest result wins. A candidate's iteration stops once
        its step is below ``tol`` (the remaining steps of the quadratically converging
        iteration would only move ``u`` by rounding). Compiled:
        :func:`perimctl._kernels.frames._closest_at`, the kernel of
        :meth:`Perimeter.closest_point` too (same results for the same query).

        Parameters
        ----------
        slot : array_like of int, shape (P,)
        points : array_like, shape (P, 2)
        candidates, iterations : int
            As in :meth:`Perimeter.closest_point` (``iterations`` is the maximum).
        tol : float
            Newton steps (in ``u``) below which the iteration has converged.

        Returns
        -------
        param, distance : ndarray, shape (P,)
            Parameters in ``[0, 1)`` and distances.
        """
        s = np.ascontiguousarray(slot, dtype=np.int64).reshape(-1)
        q = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        tab = self.kernel_tables()
        if tab[7].shape[1] == 0:
            raise InputError("perimeters", "must share one number of calculated samples")
        u, dist = np.empty(s.size), np.empty(s.size)
        _closest_many(tab, s, q, int(candidates), int(iterations), float(tol), u, dist)
        return u, dist


def _one_refit(objs: Sequence[Perimeter]) -> tuple[RefitTables, list[int]] | None:
    """The stacked outputs of the batched refit that made exactly ``objs`` (each once, in
    any order) and the ring index of each; None unless there is one
    (:class:`~perimctl.perimeter.refit.RefitTables`)."""
    if not objs:
        return None
    first = objs[0].__dict__.get("_refit_tables")
    if not isinstance(first, RefitTables) or len(objs) != first.calc.shape[0]:
        return None
    stacked: RefitTables = first
    rows: list[int] = []
    for p in objs:
        d = p.__dict__
        if d.get("_refit_tables") is not stacked:
            return None
        rows.append(d["_refit_ring"])
    if len(set(rows)) != len(rows):  # (each ring once)
        return None
    return stacked, rows


def _tables_of(batch: PerimeterBatch) -> FrameTables:
    """The kernel record of a converted :class:`PerimeterBatch` (built here only)."""
    if not batch.perimeters:
        z1, z0 = np.zeros(1), np.zeros(0)
        return FrameTables(
            z1, z1, z1, np.zeros((1, 1, 2)), True, z0, z0, np.zeros((0, 1, 2)), np.zeros((0, 1))
        )
    refit = batch._refit
    if refit is not None:  # (the refit's own outputs, and their radii computed once)
        calc, radii = refit.calc, refit.radii
    else:
        if len({p.n_calculated for p in batch.perimeters}) == 1:
            calc = np.stack([p.calculated_samples for p in batch.perimeters])
        else:  # closest points need one sample count; frames work regardless
            calc = np.zeros((len(batch.perimeters), 0, 2))
        calc = np.ascontiguousarray(calc, dtype=np.float64)
        radii = _block_radii(calc)
    tab = FrameTables(
        np.ascontiguousarray(batch._key, dtype=np.float64),
        np.ascontiguousarray(batch._mid, dtype=np.float64),
        np.ascontiguousarray(batch._inv_half, dtype=np.float64),
        np.ascontiguousarray(batch._power, dtype=np.float64),
        bool(batch._unit),
        np.ascontiguousarray(batch._t0, dtype=np.float64),
        np.ascontiguousarray(batch._period, dtype=np.float64),
        calc,
        radii,
    )
    # every table read-only, whether shared with a perimeter or concatenated here: one
    # record type, so each frame kernel is compiled once (numba types read-only apart)
    for a in tab:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return tab
