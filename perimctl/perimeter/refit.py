"""Memory of the batched refit: the arena of parametrisations, jobs and outputs.

:class:`~perimctl.PerimeterSet` refits all its moving perimeters of a step (thesis Sec.
3.1.3.2) in one compiled call (:mod:`perimctl._kernels.refit`; :func:`_refit_many`).
This module builds the kernels' records, in one place:

* :func:`arena_of`: the :class:`~perimctl._kernels.refit.RefitArena` of a sequence of
  parametrisations, their arrays concatenated (one parametrisation: views of its own
  arrays, nothing copied), with the offset and size tables the kernels read them by;
* :class:`RefitPack`: the arena of the distinct parametrisations of a list of
  perimeters plus where every ring's outputs go; it depends only on the
  parametrisations, so the set keeps it (and rebuilds it when they change);
* :func:`refit_batch`: one call, with fresh output arrays (see *Ownership*);
* :class:`RefitTables`: the outputs of one call stacked as the frame kernels read them
  (views, nothing copied), so that a
  :class:`~perimctl.perimeter.fasteval.PerimeterBatch` of exactly the refitted perimeters
  needs no concatenation.

Ownership. The arena's arrays are owned by the arena (read-only copies, or read-only
views of one basis's read-only arrays); it lives as long as the pack that holds it.
The output arrays are allocated fresh by every call and handed over: the refitted
perimeters keep read-only views of them, nothing else refers to them, and nothing
writes them again.

Threads. ``threads=None`` (automatic) shares the rings out among numba's threads from
:data:`THREADED_FROM` rings on, ``threads=1`` refits them serially, ``threads=k``
uses up to ``k`` threads; the results are bit-identical in every case (the rings are
independent).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> from perimctl.perimeter.refit import RefitPack, refit_batch
>>> pers = [pc.Perimeter(pc.circle(n=30, center=(3.0 * i, 0.0)), degree=3) for i in range(2)]
>>> pack = RefitPack(tuple(p._basis for p in pers))
>>> out = refit_batch(pack, [p.samples * 1.1 for p in pers], max_drift=0.05)
>>> out.codes.tolist()                                 # both kept their parametrisation
[1, 1]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numba
import numpy as np

from .._kernels import flat
from .._kernels.frames import _block_radii
from .._kernels.refit import (
    CANNOT_KEEP,
    RefitArena,
    RefitJob,
    RefitOutput,
    _refit_rings,
    _refit_rings_threaded,
)
from ..errors import InputError

if TYPE_CHECKING:
    from .basis import _Basis, _PowerForm
    from .spline import Perimeter

__all__ = [
    "THREADED_FROM",
    "RefitPack",
    "RefitTables",
    "arena_of",
    "check_threads",
    "one_ring_job",
    "one_ring_tables",
    "outputs_for",
    "refit_batch",
]

#: ring count from which the automatic setting refits in numba's threads
THREADED_FROM = 32


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _columns(b: _Basis) -> tuple[np.ndarray, ...]:
    """The five flat arrays of parametrisation ``b``, in the order of the arena columns."""
    pf = b.power_form
    return (b.params, b.inverse_t.reshape(-1), pf.matrix_t.reshape(-1), pf.calc_interval, pf.calc_z)


_DTYPES = (np.float64, np.float64, np.float64, np.int64, np.float64)


def arena_of(bases: Sequence[_Basis]) -> RefitArena:
    """The arena of ``bases`` (each parametrisation once, in the given order).

    One parametrisation: read-only views of its own arrays (nothing copied); several: a
    new :class:`_ArenaStore` holding copies.
    """
    if len(bases) == 1:
        b = bases[0]
        start = np.zeros((1, 5), dtype=np.int64)
        dims = np.array([b.dims], dtype=np.int64)
        params, inverse_t, matrix_t, calc_interval, calc_z = _columns(b)
        return RefitArena(
            params, inverse_t, matrix_t, calc_interval, calc_z, _frozen(start), _frozen(dims)
        )
    store = _ArenaStore()
    store.reserve(bases)
    return store.arena([store.add(b) for b in bases])


class _ArenaStore:
    """Append-only flat buffers holding parametrisations for arenas (see :class:`RefitPack`).

    :meth:`add` copies a parametrisation's arrays behind the ones already held, growing
    the buffers geometrically (a grown buffer is a new array; the old one stays alive
    with the arenas that view it); :meth:`arena` gives the read-only arena of some held
    entries. Nothing written is ever written again, so every arena made from a store
    stays valid while the store grows, and several packs (a set and its copies) may
    share one store.
    """

    __slots__ = ("bufs", "dims", "index", "live", "start", "used")

    def __init__(self) -> None:
        self.bufs = [np.empty(0, dtype=d) for d in _DTYPES]
        self.used = [0] * 5
        self.index: dict[_Basis, int] = {}  # (bases hash by identity: eq=False)
        self.start: list[list[int]] = []
        self.dims: list[tuple[int, int, int, int, int]] = []
        self.live = 0  # values held by the entries of the last arena made

    @property
    def held(self) -> int:
        """Values held (of entries in use or not)."""
        return sum(self.used)

    def reserve(self, bases: Sequence[_Basis]) -> None:
        """Grow the buffers once to hold ``bases`` too (those not yet held)."""
        need = [0] * 5
        for b in bases:
            if b not in self.index:
                for j, a in enumerate(_columns(b)):
                    need[j] += a.size
        for j in range(5):
            u = self.used[j]
            if u + need[j] > self.bufs[j].size:
                size = u + need[j] if u == 0 else max(2 * self.bufs[j].size, u + need[j])
                grown = np.empty(size, dtype=_DTYPES[j])
                grown[:u] = self.bufs[j][:u]
                self.bufs[j] = grown

    def add(self, b: _Basis) -> int:
        """The entry of ``b``, copied in when not yet held."""
        e = self.index.get(b)
        if e is not None:
            return e
        row = []
        for j, a in enumerate(_columns(b)):
            u = self.used[j]
            if u + a.size > self.bufs[j].size:
                grown = np.empty(max(2 * self.bufs[j].size, u + a.size), dtype=_DTYPES[j])
                grown[:u] = self.bufs[j][:u]
                self.bufs[j] = grown
            self.bufs[j][u : u + a.size] = a
            row.append(u)
            self.used[j] = u + a.size
        e = self.index[b] = len(self.start)
        self.start.append(row)
        self.dims.append(b.dims)
        return e

    def arena(self, entries: Sequence[int]) -> RefitArena:
        """Read-only arena of the held ``entries`` (arena entry ``a`` is ``entries[a]``)."""
        views = []
        for j in range(5):
            v = self.bufs[j][: self.used[j]].view()
            v.setflags(write=False)
            views.append(v)
        start = np.array([self.start[e] for e in entries], dtype=np.int64).reshape(-1, 5)
        dims = np.array([self.dims[e] for e in entries], dtype=np.int64).reshape(-1, 5)
        n, n_int, kp1, n_calc = dims[:, 0], dims[:, 2], dims[:, 3], dims[:, 4]
        self.live = int((n + n * n + n_int * kp1 * kp1 + 2 * n_calc).sum())
        params, inverse_t, matrix_t, calc_interval, calc_z = views
        return RefitArena(
            params, inverse_t, matrix_t, calc_interval, calc_z, _frozen(start), _frozen(dims)
        )


def _out_start(dims: np.ndarray) -> np.ndarray:
    """``(m + 1, 3)`` output row offsets of rings with sizes ``dims (m, 5)``."""
    sizes = np.stack((dims[:, 1], dims[:, 2] * dims[:, 3], dims[:, 4]), axis=1)
    start = np.zeros((dims.shape[0] + 1, 3), dtype=np.int64)
    np.cumsum(sizes, axis=0, out=start[1:])
    return _frozen(start)


_ONE = _frozen(np.zeros(1, dtype=np.int64))


def one_ring_tables(dims: tuple[int, int, int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """``(sample_start, out_start)`` of a one-ring job with sizes ``dims`` (read-only)."""
    d = np.array([dims], dtype=np.int64)
    return _frozen(np.array([0, dims[0]], dtype=np.int64)), _out_start(d)


def one_ring_job(
    tables: tuple[np.ndarray, np.ndarray], p: np.ndarray, max_drift: float
) -> RefitJob:
    """The job of one ring ``p`` with the tables of :func:`one_ring_tables` (the ring of a
    one-parametrisation arena)."""
    samples = np.array(p, dtype=np.float64, order="C")
    return RefitJob(samples, tables[0], _ONE, tables[1], _ONE, float(max_drift))


def outputs_for(out_start: np.ndarray, m: int) -> RefitOutput:
    """Fresh output arrays for ``m`` rings with output offsets ``out_start``."""
    end = out_start[-1]
    return RefitOutput(
        np.empty((end[0], 2)),
        np.empty((end[1], 2)),
        np.empty((end[2], 2)),
        np.empty((m, 4)),
        np.empty(m, dtype=np.int64),
    )


def _same_parametrisation(a: _Basis, b: _Basis) -> bool:
    """Whether two parametrisations have equal arrays (the refit kernel's inputs)."""
    pa, pb = a.power_form, b.power_form
    return (
        a.degree == b.degree
        and np.array_equal(a.params, b.params)
        and np.array_equal(a.calc_params, b.calc_params)
        and np.array_equal(a.inverse_t, b.inverse_t)
        and np.array_equal(pa.matrix_t, pb.matrix_t)
        and np.array_equal(pa.calc_interval, pb.calc_interval)
        and np.array_equal(pa.calc_z, pb.calc_z)
    )


class RefitPack:
    """The parametrisations of many rings packed for the refit kernels (built once).

    ``bases`` is the tuple of parametrisations (one per ring). Rings whose
    parametrisations are equal (distinct objects with the same degree, knot parameters
    and arrays, e.g. translated copies of one sampled shape) share one entry of the
    arena, and :attr:`order` refits them one after the other, the second reading the
    ``(n_int, k + 1, k + 1)`` matrices from cache instead of memory; equal arrays give
    the same arithmetic, so the results do not change.

    Attributes
    ----------
    bases : tuple of _Basis
    arena : RefitArena
        The distinct parametrisations (owned by the pack).
    which : ndarray of int64, shape (m,)
        Arena entry of every ring.
    out_start : ndarray of int64, shape (m + 1, 3)
        Output rows of every ring (:class:`~perimctl._kernels.refit.RefitJob`).
    order : ndarray of int64, shape (m,)
        Visiting order (rings sharing an entry together).
    rows : list of list of int
        :attr:`out_start` as Python integers (for slicing the outputs).
    shapes : list of (int, int)
        ``(n_int, k + 1)`` of every ring's power table.
    forms : tuple of _PowerForm
        The power form of every ring's parametrisation (the slot layout of
        :class:`RefitTables`).
    stack : (int, int) or None
        ``(k + 1, n_calculated)`` when every ring has them equal (the outputs then stack
        into :class:`RefitTables`), else None.
    """

    __slots__ = (
        "arena", "bases", "forms", "order", "out_start", "rows", "shapes", "stack", "store",
        "which",
    )  # fmt: skip
    store: _ArenaStore

    def __init__(self, bases: tuple[_Basis, ...], *, previous: RefitPack | None = None) -> None:
        self.bases = bases
        canon: dict[tuple, list[int]] = {}  # key -> entries with it
        distinct: list[_Basis] = []
        which: list[int] = []
        for b in bases:
            key = (b.degree, b.calc_params.size, b.params.tobytes())
            for a in canon.setdefault(key, []):
                if distinct[a] is b or _same_parametrisation(distinct[a], b):
                    which.append(a)
                    break
            else:
                canon[key].append(len(distinct))
                which.append(len(distinct))
                distinct.append(b)
        store: _ArenaStore | None = None if previous is None else previous.store
        if store is None or store.held > 2 * store.live + (1 << 20):
            store = _ArenaStore()  # (first pack, or mostly unused entries: compact)
        self.store = store
        store.reserve(distinct)
        self.arena = store.arena([store.add(b) for b in distinct])
        self.which = _frozen(np.array(which, dtype=np.int64))
        dims = np.array([b.dims for b in bases], dtype=np.int64).reshape(-1, 5)
        self.out_start = _out_start(dims)
        self.rows = self.out_start.tolist()
        self.order = _frozen(np.argsort(self.which, kind="stable").astype(np.int64))
        self.shapes = [(int(d[2]), int(d[3])) for d in dims]
        self.forms = tuple(b.power_form for b in bases)
        same = dims.shape[0] > 0 and bool((dims[:, 3:] == dims[0, 3:]).all())
        self.stack = (int(dims[0, 3]), int(dims[0, 4])) if same else None

    def __reduce__(self):
        # rebuilt from the bases when pickled or deep-copied (the arena is derived)
        return (RefitPack, (self.bases,))


@dataclass(frozen=True, eq=False)
class RefitTables:
    """The outputs of one batched refit, stacked as the frame kernels read them.

    Every ring of the call kept its parametrisation and all have the same degree and
    number of calculated samples, so the kernel's flat outputs already are the
    ``power`` and ``calc`` tables of :class:`~perimctl._kernels.frames.FrameTables` for
    the refitted perimeters in ring order (read-only views; nothing is copied). Each
    refitted perimeter refers to it with its ring index, and
    :meth:`SplineTables.batch <perimctl.perimeter.fasteval.SplineTables.batch>` uses it
    for a batch of exactly those perimeters.

    Attributes
    ----------
    power : ndarray, shape (T, k + 1, 2)
        Power coefficients of every knot interval of every ring, ring after ring.
    calc : ndarray, shape (m, N, 2)
        Calculated samples of every ring.
    forms : tuple of _PowerForm
        The rings' parametrisations (their interval layout), in ring order.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> from perimctl.perimeter.refit import _refit_many
    >>> pers = [pc.Perimeter(pc.circle(n=30, center=(3.0 * i, 0.0)), degree=3)
    ...         for i in range(2)]
    >>> moved, _ = _refit_many(pers, [p.samples * 1.1 for p in pers], None)
    >>> tables, ring = moved[1]._refit_tables, moved[1]._refit_ring
    >>> tables.calc.shape, ring, bool(np.shares_memory(tables.calc, moved[1].calculated_samples))
    ((2, 1000, 2), 1, True)
    """

    power: np.ndarray
    calc: np.ndarray
    forms: tuple[_PowerForm, ...]

    @cached_property
    def radii(self) -> np.ndarray:
        """Block radii of :attr:`calc` (:func:`~perimctl._kernels.frames._block_radii`)."""
        return _block_radii(self.calc)


def check_threads(threads: int | None) -> int | None:
    """``threads`` if it is None or an integer >= 1, else :class:`~perimctl.InputError`."""
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise InputError("refit_threads", f"must be None or an integer >= 1, got {threads!r}")
    return int(threads)


def refit_batch(
    pack: RefitPack,
    rings: Sequence[np.ndarray],
    *,
    max_drift: float,
    threads: int | None = None,
    stacked: np.ndarray | None = None,
) -> RefitOutput:
    """Refit ring ``r`` of ``rings`` with ``pack.bases[r]`` (one compiled call).

    Returns fresh outputs (:class:`~perimctl._kernels.refit.RefitOutput`); ``codes[r]``
    is :data:`~perimctl._kernels.refit.CANNOT_KEEP` for a ring whose parametrisation
    cannot be kept (another sample count, clockwise, or drifted by more than
    ``max_drift``), whose other outputs are then not written. ``threads`` as in the
    module docstring. ``stacked``: the rings already concatenated (float64, C order),
    when the caller has them (the kernel reads them as they are).
    """
    m = len(pack.bases)
    if len(rings) != m:
        raise InputError("rings", f"must be one per parametrisation ({m}), got {len(rings)}")
    sample_start = np.zeros(m + 1, dtype=np.int64)
    np.cumsum([len(p) for p in rings], out=sample_start[1:])
    sample_start.setflags(write=False)  # (every index array of a job is read-only)
    if stacked is None or stacked.shape != (sample_start[-1], 2):
        stacked = np.concatenate(rings)
    job = RefitJob(
        np.ascontiguousarray(stacked, dtype=np.float64),
        sample_start,
        pack.which,
        pack.out_start,
        pack.order,
        float(max_drift),
    )
    out = outputs_for(pack.out_start, m)
    threaded = m >= THREADED_FROM if threads is None else threads > 1
    if not threaded:
        _refit_rings(flat(pack.arena), flat(job), flat(out), 0, m)
        return out
    before = numba.get_num_threads()
    if threads is not None:
        # (numba.config sets its attributes at run time: no stub knows them)
        most = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
        numba.set_num_threads(min(threads, most))
    try:
        _refit_rings_threaded(flat(pack.arena), flat(job), flat(out))
    finally:
        numba.set_num_threads(before)
    return out


def _refit_many(
    pers: Sequence[Perimeter],
    rings: Sequence[np.ndarray],
    pack: RefitPack | None,
    *,
    max_param_drift: float = 0.05,
    threads: int | None = None,
    stacked: np.ndarray | None = None,
) -> tuple[list[Perimeter], RefitPack | None]:
    """``[per._refit_valid(p) for per, p in zip(pers, rings)]`` with one compiled call.

    For :class:`~perimctl.PerimeterSet` (the preconditions of
    :meth:`Perimeter._refit_valid`: every ring is valid and finite). The rings whose
    parametrisation can be kept are refitted together
    (:func:`~perimctl.perimeter.refit.refit_batch`, bit-identical to one refit each); a
    ring that cannot keep it (another sample count, drift, orientation) falls back to
    :meth:`Perimeter.refit`, as :meth:`Perimeter._refit_valid` does. ``pack`` is the
    previous call's :class:`~perimctl.perimeter.refit.RefitPack`, reused when the
    perimeters' parametrisations are the same; the one used is returned. ``threads``:
    see :mod:`perimctl.perimeter.refit` (the results do not depend on it); ``stacked``:
    the rings concatenated (:func:`refit_batch`).
    """
    if not pers:
        return [], pack
    bases = tuple(per._basis for per in pers)
    if pack is None or pack.bases != bases:
        pack = RefitPack(bases, previous=pack)
    out = refit_batch(pack, rings, max_drift=max_param_drift, threads=threads, stacked=stacked)
    coef_all, power_all, calc_all = out.coef, out.power, out.calc
    for a in (coef_all, power_all, calc_all):
        a.setflags(write=False)
    boxes = out.box.tolist()
    codes = out.codes.tolist()
    tables = None
    if pack.stack is not None and CANNOT_KEEP not in codes:  # every output row written
        kp1, n_calc = pack.stack
        tables = RefitTables(
            power_all.reshape(-1, kp1, 2), calc_all.reshape(-1, n_calc, 2), pack.forms
        )
    rows = pack.rows
    res = []
    for r, (per, p, code) in enumerate(zip(pers, rings, codes, strict=True)):
        if code == CANNOT_KEEP:  # (never with tables: every ring kept its parametrisation)
            res.append(per.refit(p, max_param_drift=max_param_drift))
            continue
        o0, o1 = rows[r], rows[r + 1]
        n_int, kp1 = pack.shapes[r]
        power = power_all[o0[1] : o1[1]].reshape(n_int, kp1, 2)
        calc = calc_all[o0[2] : o1[2]]
        res.append(
            per._with_refit(p, coef_all[o0[0] : o1[0]], power, calc, boxes[r], code, tables, r)
        )
    return res, pack
