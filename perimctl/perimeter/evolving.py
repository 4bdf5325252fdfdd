"""A set of dynamic perimeters that evolves in time (thesis Sec. 3.1.3.2-3.1.4).

:class:`PerimeterSet` holds all perimeters, their motion models and a seeded
random generator. :meth:`PerimeterSet.step` advances time by ``dt``:

1. **move**: every perimeter whose model is not static gets its displacement,
   made safe by :func:`~perimctl.safe_displacement` (halved, or rejected, if
   it would make the sample ring self-intersect or create duplicate samples),
   and is refitted with :meth:`Perimeter.refit` (fixed parametrisation); if
   the refitted *curve* loops although the old one did not, a fresh
   chord-length fit is tried, then the step is halved further (up to
   ``max_halvings``) or rejected. Both cases are
   counted in :attr:`PerimeterSet.motion_stats`. Static perimeters are not
   refitted. The full steps of all perimeters are checked at once
   (:func:`~perimctl.rings_ok`: one compiled call, GEOS only for rings it
   cannot certify), the safe ones are refitted together (one compiled call,
   bit-identical to :meth:`Perimeter.refit` of each), and every refit's curve is
   checked by the compiled simplicity test of its refit (:attr:`Perimeter.is_simple`);
2. **merge**: the connected components of the "within ``merge_distance``"
   graph (inclusive, :func:`~perimctl.near_pairs`, the same predicate the
   merge itself bridges with) merge (:func:`~perimctl.merge_groups`,
   :func:`~perimctl.merge_samples` with intermediate samples on the new
   edges every ``fill_spacing``);
3. **split**: every perimeter is split where it has gaps wider than
   ``split_delta`` whose pieces both exceed ``fov_area`` and are farther
   apart than ``merge_distance`` (samples and fitted curves) and that do not
   approach each other when moved one more step by the model they inherit,
   so step 2 does not merge them back (erratum PER-SPLIT-SEP)
   (:func:`~perimctl.split_perimeter`). Only perimeters with a gap are
   searched (one vectorised test over all of them), cheapest cut first, and a
   perimeter that has not changed since a search found no split (a static one)
   is not searched again.

Time: ``t = t_base + k dt`` over each run of equal ``dt`` (no accumulated
rounding: 181 steps of 0.05 s give ``t == 181 * 0.05``, not 9.049999...).

A merge that closes a ring around another perimeter absorbs it (it would
lie totally inside the merged one, which Sec. 3.1.1 forbids; its samples are
interior and discarded); it is listed in the event's ``before``.

Simple curves: no perimeter of the set is ever left with a self-intersecting
curve (a degree-20 interpolant of a simple sample ring can loop where the
spacing is uneven; :attr:`Perimeter.is_simple`). Initial perimeters whose
curve loops are rejected (user input is not repaired silently). A motion
refit that loops is handled in step 1. The fresh fit of a merge or a split
that loops is refitted with intermediate samples on its longest edges
(:func:`~perimctl.fit_simple`, ``max_refine`` rounds, counted in
``MotionStats.refined``); if it still
loops, a split is not made (``MotionStats.vetoed``) and a merge raises
:class:`~perimctl.PerimeterError` (its members overlap, so it can be neither
made nor skipped).

Ids (the perimeters' names): unchanged for a perimeter that neither merges
nor splits. A merge of ``"P1"`` and ``"P2"`` (in set order) is named
``"P1+P2"``; the pieces of a split of ``"P3"`` are ``"P3.1"``, ``"P3.2"``, ...
(ordered by the ring index of their first sample in the parent). If a name
was already used earlier in the run, ``"~2"``, ``"~3"``, ... is appended. The
merged perimeter takes the place of its first member in the set's order; the
pieces take the place of their parent.

Motion inheritance: split pieces inherit the parent's model (a model with
``center=None`` then acts about each piece's own centroid; a morph keeps its
fixed centre and target); a merged perimeter inherits the model of its
largest-area member.

To find which piece of a split is nearest to a robot, use
:meth:`PerimeterSet.nearest` with ``among=event.after``.

Examples
--------
>>> import perimctl as pc
>>> a = pc.Perimeter(pc.circle(n=40, center=(-1.5, 0.0)), name="A", degree=3)
>>> b = pc.Perimeter(pc.circle(n=40, center=(1.5, 0.0)), name="B", degree=3)
>>> grow = pc.RadialMotion(rate=0.1, stop_radius=1.45)
>>> s = pc.PerimeterSet([a, b], motions={"A": grow, "B": grow},
...                     merge_distance=0.2, split_delta=0.6, fov_area=0.5)
>>> events = [e for _ in range(60) for e in s.step(0.1)]
>>> [(round(e.t, 1), e.kind, e.before, e.after) for e in events]
[(4.0, 'merge', ('A', 'B'), ('A+B',))]
"""

from __future__ import annotations

import copy
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np
import shapely

from .._kernels.merge import _rings_with_gaps
from ..errors import InputError
from .certificates import _rings_ok_stacked, rings_ok, safe_displacement
from .containment import nested_pairs
from .merge import merge_groups, merge_name, merge_samples
from .motion import MotionModel, StaticMotion, _displace_all
from .refit import RefitPack, _refit_many, check_threads
from .simple import fit_simple
from .spline import ClosestPoint, Perimeter, PerimeterError
from .split import split_name, split_perimeter

__all__ = ["MotionStats", "PerimeterEvent", "PerimeterSet"]


@dataclass(frozen=True)
class PerimeterEvent:
    """A topology change of the perimeter set.

    Attributes
    ----------
    t : float
        Time at the end of the step in which it happened.
    kind : str
        ``"merge"`` or ``"split"``.
    before : tuple of str
        Ids that disappeared.
    after : tuple of str
        Ids that appeared.
    """

    t: float
    kind: str
    before: tuple[str, ...]
    after: tuple[str, ...]


@dataclass(frozen=True)
class MotionStats:
    """Cumulative counters of the motion safety rule.

    Attributes
    ----------
    moves : int
        Perimeter motion steps attempted (non-static models).
    shrunk : int
        Steps applied only partially (halved) to keep the ring simple.
    rejected : int
        Steps not applied at all (the perimeter stayed put for that step).
    reparametrised : int
        Refits whose curve looped with the fixed parametrisation and were
        replaced by a fresh chord-length fit.
    refined : int
        Fresh fits of a merge or split whose degree-k curve looped and that
        were refitted with intermediate samples on their longest edges.
    vetoed : int
        Splits not made because a piece's curve still looped after refinement.
    """

    moves: int = 0
    shrunk: int = 0
    rejected: int = 0
    reparametrised: int = 0
    refined: int = 0
    vetoed: int = 0


def _finite(name: str, value: float, *, positive: bool = False) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0 or (positive and v == 0):
        bound = "> 0" if positive else ">= 0"
        raise InputError(name, f"must be a finite number {bound}, got {value!r}")
    return v


def _nonzero(drawn: Sequence[tuple[str, Perimeter, np.ndarray]]) -> list[bool]:
    """``[np.any(d) for _, _, d in drawn]`` (one vectorised test when all are arrays of
    their perimeter's sample shape; NaN counts as non-zero either way)."""
    if not drawn:
        return []
    ds = [d for _, _, d in drawn]
    if not all(type(d) is np.ndarray and d.shape == per.samples.shape for (_, per, d) in drawn):
        return [bool(np.any(d)) for d in ds]
    starts = np.zeros(len(ds), dtype=np.int64)
    np.cumsum([2 * d.shape[0] for d in ds[:-1]], out=starts[1:])
    flat = np.concatenate(ds).reshape(-1)
    return np.logical_or.reduceat(flat != 0, starts).tolist()


def _stacked(
    drawn: Sequence[tuple[str, Perimeter, np.ndarray]],
) -> tuple[np.ndarray, list[int], list[bool], bool] | None:
    """The moved rings of ``drawn`` stacked: ``(samples + steps (N, 2), ring starts (m + 1),
    which steps are non-zero, whether all are finite)``, or None unless every step is an
    array of its perimeter's sample shape (then :func:`_nonzero` and one ring at a time).

    The sum is the one of every ring's ``samples + step``, element by element (the same
    numbers); a non-zero test as :func:`_nonzero` (NaN counts as non-zero)."""
    if not drawn or not all(
        type(d) is np.ndarray and d.shape == per.samples.shape for (_, per, d) in drawn
    ):
        return None
    starts = [0] * (len(drawn) + 1)
    for k, (_, per, _) in enumerate(drawn):
        starts[k + 1] = starts[k] + per.samples.shape[0]
    steps = np.concatenate([d for _, _, d in drawn]).astype(np.float64, copy=False)
    moved = np.concatenate([per.samples for _, per, _ in drawn]).astype(np.float64, copy=False)
    moved += steps
    flat = steps.reshape(-1)
    nonzero = np.logical_or.reduceat(flat != 0, 2 * np.asarray(starts[:-1])).tolist()
    return moved, starts, nonzero, bool(np.isfinite(flat).all())


def _check_curves(pers: Sequence[Perimeter]) -> None:
    """Decide :attr:`Perimeter.is_simple` of many refits (compiled test, GEOS if undecided)."""
    for p in pers:
        p.is_simple  # noqa: B018


class PerimeterSet:
    """All perimeters of a scene, moved, refitted, merged and split over time.

    Parameters
    ----------
    perimeters : sequence of Perimeter
        Initial perimeters, unique names; none may lie totally inside another
        (Sec. 3.1.1).
    motions : mapping of name to MotionModel, optional
        Motion of each perimeter; missing names are static.
    merge_distance : float
        Merge threshold (the robot's circumscribing diameter), ``<= split_delta``
        so that a fresh split is not merged back at once.
    split_delta : float
        Gap threshold delta of the split.
    fov_area : float
        Field-of-view area lambda: both pieces of a split must exceed it.
    seed : int
        Seed of the random generator passed to the motion models.
    fill_spacing : float, optional
        Spacing of intermediate samples on edges created by merges and
        splits (default ``split_delta / 2``).
    min_sample_distance : float
        Minimum distance between two samples after a motion step.
    max_halvings : int
        How often an unsafe motion step is halved before it is rejected.
    max_refine : int
        Rounds of extra samples tried when the fresh fit of a merge or split
        loops (see "Simple curves" in the module docstring).
    refit_threads : int or None
        Threads of the batched refit of the moving perimeters (numba's threads).
        ``None`` (automatic): threaded from
        :data:`~perimctl.perimeter.refit.THREADED_FROM` (32) moving perimeters on,
        serial below; ``1``: always serial; ``k > 1``: up to ``k`` threads. The
        results are bit-identical whatever the setting (the perimeters are refitted
        independently); threads help on an otherwise idle machine and cost time when
        other processes keep the cores busy (then choose 1). :meth:`copy` keeps it.

    Raises
    ------
    InputError
        Bad thresholds, duplicate names, unknown motion keys.
    PerimeterError
        A perimeter lies totally inside another, or its curve self-intersects.
    """

    def __init__(
        self,
        perimeters: Sequence[Perimeter],
        *,
        motions: Mapping[str, MotionModel] | None = None,
        merge_distance: float,
        split_delta: float,
        fov_area: float,
        seed: int = 0,
        fill_spacing: float | None = None,
        min_sample_distance: float = 1e-6,
        max_halvings: int = 4,
        max_refine: int = 4,
        refit_threads: int | None = None,
    ) -> None:
        pers = list(perimeters)
        if not pers or not all(isinstance(p, Perimeter) for p in pers):
            raise InputError("perimeters", "must be a non-empty sequence of Perimeter objects")
        names = [p.name for p in pers]
        dup = sorted(n for n, c in Counter(names).items() if c > 1)
        if dup:
            raise InputError("perimeters", f"duplicate names {dup}")
        self.merge_distance = _finite("merge_distance", merge_distance)
        self.split_delta = _finite("split_delta", split_delta, positive=True)
        self.fov_area = _finite("fov_area", fov_area)
        if self.merge_distance > self.split_delta:
            raise InputError(
                "merge_distance",
                f"({self.merge_distance}) must not exceed split_delta ({self.split_delta}): "
                "the pieces of a split would merge back at once",
            )
        fs = 0.5 * self.split_delta if fill_spacing is None else float(fill_spacing)
        if not 0 < fs <= self.split_delta:
            raise InputError("fill_spacing", f"must be in (0, split_delta], got {fill_spacing!r}")
        self.fill_spacing = fs
        self.min_sample_distance = _finite("min_sample_distance", min_sample_distance)
        self.max_halvings = int(max_halvings)
        self.max_refine = int(max_refine)
        self._refit_threads = check_threads(refit_threads)
        motions = dict(motions or {})
        unknown = sorted(set(motions) - set(names))
        if unknown:
            raise InputError("motions", f"names {unknown} are not perimeters of the set")
        for k, m in motions.items():
            if not isinstance(m, MotionModel):
                raise InputError(f"motions[{k!r}]", "must be a MotionModel")
        self._check_simple(pers)
        self._check_containment(pers)
        self._perimeters: dict[str, Perimeter] = {p.name: p for p in pers}
        self._motions: dict[str, MotionModel] = {n: motions.get(n, StaticMotion()) for n in names}
        self._used = set(names)
        self._rng = np.random.default_rng(seed)
        self._seed = int(seed)
        self._t = 0.0
        # t = t_base + k * dt while dt stays the same: no accumulated rounding
        self._t_base, self._dt_run, self._k = 0.0, 0.0, 0
        self._events: list[PerimeterEvent] = []
        self._stats = MotionStats()
        # parametrisations of the last batched refit (reused while they stay the same;
        # shared with copies: its arena store is append-only)
        self._refit_pack: RefitPack | None = None
        # perimeters (the objects: they are immutable) whose split search found no
        # split: a static one is not searched again at every update
        self._no_split: dict[str, Perimeter] = {}

    @staticmethod
    def _check_simple(pers: Sequence[Perimeter]) -> None:
        for p in pers:
            if not p.is_simple:
                raise PerimeterError(
                    p.name,
                    f"its degree-{p.degree} curve self-intersects although the samples do not "
                    "(high degrees ring between unevenly spaced samples); space the samples "
                    "more evenly or lower the degree",
                )

    @staticmethod
    def _check_containment(pers: Sequence[Perimeter]) -> None:
        """Raise if a perimeter's polygon lies within another's (Sec. 3.1.1,
        :func:`~perimctl.perimeter.containment.nested_pairs`)."""
        for i, j in nested_pairs(pers):
            raise PerimeterError(
                pers[i].name,
                f"lies totally inside perimeter {pers[j].name!r} (Sec. 3.1.1 forbids it)",
            )

    def copy(self) -> PerimeterSet:
        """An independent set in the same state, without re-validating anything.

        Same perimeters (shared: they are immutable), motions, time, events, motion
        statistics and thresholds, and a copy of the random generator's state, so the
        copy evolves exactly like the original would (and does not advance it). For
        :class:`~perimctl.World`: every run starts from a copy of the validated
        initial set.

        Examples
        --------
        >>> import perimctl as pc
        >>> a = pc.Perimeter(pc.circle(n=30), name="A", degree=3)
        >>> s = pc.PerimeterSet([a], motions={"A": pc.RandomWalkMotion(speed=0.1)},
        ...                     merge_distance=0.1, split_delta=0.5, fov_area=0.1)
        >>> c = s.copy()
        >>> _ = s.step(0.1), c.step(0.1)
        >>> bool((s.perimeters["A"].samples == c.perimeters["A"].samples).all())
        True
        """
        new = object.__new__(PerimeterSet)
        new.__dict__.update(self.__dict__)
        new._perimeters = dict(self._perimeters)
        new._motions = dict(self._motions)
        new._used = set(self._used)
        new._events = list(self._events)
        new._rng = copy.deepcopy(self._rng)
        new._no_split = dict(self._no_split)
        return new

    def _prepare_refit(self) -> None:
        """Pack the parametrisations of the moving perimeters for the batched refit now.

        Start-up work of a :class:`~perimctl.World` (once per world): the first update
        of every run (its set is a copy, which shares the pack) refits with it instead of
        packing every parametrisation then. Results do not change: a pack is used only
        for the very parametrisations it was made of.
        """
        if self._refit_pack is not None:
            return
        bases = tuple(
            per._basis for name, per in self._perimeters.items()
            if not self._motions[name].is_static
        )  # fmt: skip
        if bases:
            self._refit_pack = RefitPack(bases)

    # ----------------------------------------------------------- properties
    @property
    def seed(self) -> int:
        """The seed of the set's random stream (motion models that draw from it).

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.PerimeterSet([pc.Perimeter(pc.circle(n=40), name="c")], merge_distance=0.5,
        ...                 split_delta=0.5, fov_area=1.0, seed=7).seed
        7
        """
        return self._seed

    @property
    def perimeters(self) -> Mapping[str, Perimeter]:
        """Read-only view id -> Perimeter, in set order."""
        return MappingProxyType(self._perimeters)

    @property
    def motions(self) -> Mapping[str, MotionModel]:
        """Read-only view id -> MotionModel."""
        return MappingProxyType(self._motions)

    @property
    def t(self) -> float:
        """Current time (s): ``t_base + k dt`` over the run of equal ``dt`` (no accumulation)."""
        return self._t

    @property
    def events(self) -> tuple[PerimeterEvent, ...]:
        """All events so far."""
        return tuple(self._events)

    @property
    def motion_stats(self) -> MotionStats:
        """Counters of shrunk and rejected motion steps."""
        return self._stats

    @property
    def refit_threads(self) -> int | None:
        """Threads of the batched refit (``None``: automatic; see the class docstring)."""
        return self._refit_threads

    @property
    def max_boundary_speed(self) -> float:
        """Largest knot-sample speed bound of the current models (for Eq. 3.2)."""
        return max((m.max_speed for m in self._motions.values()), default=0.0)

    def __repr__(self) -> str:
        return f"PerimeterSet(t={self._t:g}, perimeters={list(self._perimeters)})"

    def _unique(self, name: str) -> str:
        cand, k = name, 2
        while cand in self._used:
            cand = f"{name}~{k}"
            k += 1
        self._used.add(cand)
        return cand

    def nearest(self, point, *, among: Sequence[str] | None = None) -> tuple[str, ClosestPoint]:
        """The perimeter (id and closest point) nearest to ``point`` among ``among``.

        Examples
        --------
        >>> import perimctl as pc
        >>> s = pc.PerimeterSet([pc.Perimeter(pc.circle(n=30), name="A", degree=3)],
        ...                     merge_distance=0.1, split_delta=0.5, fov_area=0.1)
        >>> s.nearest([2.0, 0.0])[0]
        'A'
        """
        ids = list(self._perimeters) if among is None else list(among)
        if not ids:
            raise InputError("among", "is empty")
        found: list[tuple[str, ClosestPoint]] = []
        for name in ids:
            if name not in self._perimeters:
                raise InputError("among", f"{name!r} is not a current perimeter")
            found.append((name, self._perimeters[name].closest_point(np.asarray(point, float))))
        return min(found, key=lambda item: float(item[1].distance))  # (the first on a tie)

    # ----------------------------------------------------------------- step
    def step(self, dt: float) -> tuple[PerimeterEvent, ...]:
        """Advance time by ``dt`` (move, refit, merge, split); returns this step's events.

        ``dt = 0`` only applies merges and splits (e.g. to settle the input).
        """
        dt = _finite("dt", dt)
        t0 = self._t
        moves = shrunk = rejected = reparametrised = 0
        # 1a. displacements, in set order (the order the generator is drawn in)
        # (the built-in models' arithmetic batched, their draws in this order: _displace_all)
        going: list[tuple[str, Perimeter, MotionModel]] = []
        if dt != 0:
            motions = self._motions
            for name, per in self._perimeters.items():
                model = motions[name]
                if not model.is_static:
                    going.append((name, per, model))
        steps = _displace_all(
            [m for _, _, m in going], [per.samples for _, per, _ in going], t0, dt, self._rng
        )
        drawn = [(name, per, d) for (name, per, _), d in zip(going, steps, strict=True)]
        moves = len(drawn)
        # (all rings stacked once, when the displacements are arrays of the samples'
        # shapes: one flat sum of samples and steps, each moved ring a view of it)
        stack = _stacked(drawn)
        moved_all: np.ndarray | None = None
        everyone = False  # every ring moves, by finite steps: the stacked sum is the input
        if stack is None:
            moving = [item for item, nz in zip(drawn, _nonzero(drawn), strict=True) if nz]
        else:
            moved_all, starts, nonzero, finite = stack
            moving = [item for item, nz in zip(drawn, nonzero, strict=True) if nz]
            everyone = len(moving) == moves and finite
        steps_finite = everyone or not moving
        if not steps_finite and not np.isfinite(np.concatenate([d for _, _, d in moving])).all():
            bad = next(n for n, _, d in moving if not np.isfinite(d).all())
            raise PerimeterError(
                bad,
                f"its motion model {type(self._motions[bad]).__name__} returned a non-finite "
                f"displacement at t = {t0:g} s",
            )
        # 1b. full steps checked for all perimeters at once (one compiled call);
        # refits of the safe ones skip re-validation; the refit kernel also decides
        # whether their curves loop
        if moved_all is None:
            moved = [per.samples + d for _, per, d in moving]
        else:
            sel = [k for k, nz in enumerate(nonzero) if nz]
            moved = [moved_all[starts[k] : starts[k + 1]] for k in sel]
        if everyone and moved_all is not None:
            ok, size = _rings_ok_stacked(
                moved_all, np.asarray(starts, dtype=np.int64), moved, self.min_sample_distance
            )
        else:
            ok, size = rings_ok(moved, min_distance=self.min_sample_distance)
        trusted = self.min_sample_distance >= 1e-12 * size
        fits: list[Perimeter | None] = [None] * len(moving)
        batch = [k for k in range(len(moving)) if ok[k] and trusted[k]]
        if batch:  # one compiled refit of all of them (as per._refit_valid each)
            done, self._refit_pack = _refit_many(
                [moving[k][1] for k in batch],
                [moved[k] for k in batch],
                self._refit_pack,
                threads=self._refit_threads,
                stacked=moved_all if everyone and len(batch) == moves else None,
            )
            for k, q in zip(batch, done, strict=True):
                fits[k] = q
        for k, (_, per, _) in enumerate(moving):
            if ok[k] and not trusted[k]:
                fits[k] = per.refit(moved[k])
        _check_curves([q for q in fits if q is not None])
        for k, (name, per, d) in enumerate(moving):
            new, scale = fits[k], 1.0
            if new is None:  # unsafe full step: halve it (safe_displacement)
                st = safe_displacement(
                    per.samples,
                    d,
                    min_distance=self.min_sample_distance,
                    max_halvings=self.max_halvings,
                )
                new, scale = per, st.scale
                if scale > 0:
                    new = per.refit(st.samples)
            if scale > 0 and not new.is_simple and per.is_simple:
                # a fixed parametrisation can loop where a fresh chord-length fit does not
                samples = new.samples
                fresh = Perimeter(
                    samples, name=name, degree=per.degree, n_calculated=per.n_calculated
                )
                if fresh.is_simple:
                    new = fresh
                    reparametrised += 1
                # the curve itself must stay simple too (high degrees can loop)
                while not new.is_simple:
                    scale *= 0.5
                    if scale < 0.5**self.max_halvings:
                        new, scale = per, 0.0
                        break
                    cand = safe_displacement(
                        per.samples,
                        scale * d,
                        min_distance=self.min_sample_distance,
                        max_halvings=0,
                    )
                    if cand.rejected:
                        continue
                    new = per.refit(cand.samples)
            shrunk += 0.0 < scale < 1.0
            rejected += scale == 0.0
            self._perimeters[name] = new
        was = self._stats
        if moves or shrunk or rejected or reparametrised:
            self._stats = MotionStats(
                was.moves + moves,
                was.shrunk + shrunk,
                was.rejected + rejected,
                was.reparametrised + reparametrised,
                was.refined,
                was.vetoed,
            )
        if dt > 0:
            if dt != self._dt_run:
                self._t_base, self._dt_run, self._k = t0, dt, 0
            self._k += 1
            self._t = self._t_base + self._k * dt
        events = self._merge() + self._split()
        self._events.extend(events)
        return events

    def _replace(self, old: Sequence[str], new: Sequence[tuple[Perimeter, MotionModel]]) -> None:
        """Replace ids ``old`` by ``new`` at the position of ``old[0]``."""
        items: list[tuple[str, Perimeter]] = []
        for name, per in self._perimeters.items():
            if name == old[0]:
                items.extend((p.name, p) for p, _ in new)
            elif name not in old:
                items.append((name, per))
        motions = {n: m for n, m in self._motions.items() if n not in old}
        motions.update({p.name: m for p, m in new})
        self._perimeters = dict(items)
        self._motions = {n: motions[n] for n in self._perimeters}

    def _merge(self) -> tuple[PerimeterEvent, ...]:
        pers = list(self._perimeters.values())
        groups = merge_groups(pers, merge_distance=self.merge_distance)
        events = []
        for g in groups:
            members = [pers[k] for k in g if pers[k].name in self._perimeters]
            if len(members) < 2:  # absorbed by an earlier merge of this step
                continue
            res = merge_samples(
                members, merge_distance=self.merge_distance, fill_spacing=self.fill_spacing
            )
            # a merge can close a ring around another perimeter; Sec. 3.1.1 forbids a
            # perimeter inside another, so it is absorbed (its samples are interior)
            region = shapely.Polygon(res.samples)
            taken = {p.name for p in members}
            taken |= {
                n
                for n, p in self._perimeters.items()
                if n not in taken and region.contains(p.polygon)
            }
            names = tuple(n for n in self._perimeters if n in taken)
            label = self._unique(merge_name(names))
            first = members[0]
            merged = self._fresh_fit(
                Perimeter(
                    res.samples, name=label, degree=first.degree, n_calculated=first.n_calculated
                )
            )
            big = max(members, key=lambda p: p.area)
            self._replace(names, [(merged, self._motions[big.name])])
            events.append(PerimeterEvent(self._t, "merge", names, (label,)))
        return tuple(events)

    def _split(self) -> tuple[PerimeterEvent, ...]:
        events = []
        # only perimeters with a gap can split: one vectorised test for all of them
        pers = list(self._perimeters.items())
        if not pers:
            return ()
        offsets = np.zeros(len(pers) + 1, dtype=np.int64)
        np.cumsum([len(p.samples) for _, p in pers], out=offsets[1:])
        allp = np.concatenate([p.samples for _, p in pers])
        has_gap = _rings_with_gaps(allp, offsets, self.split_delta)
        for (name, per), maybe in zip(pers, has_gap.tolist(), strict=True):
            if not maybe or self._no_split.get(name) is per:
                continue  # no gap, or the very perimeter already searched in vain
            pieces = split_perimeter(
                per,
                delta=self.split_delta,
                fov_area=self.fov_area,
                fill_spacing=self.fill_spacing,
                merge_distance=self.merge_distance,
            )
            if len(pieces) == 1:  # depends on the perimeter and the thresholds only
                self._no_split = {n: q for n, q in self._no_split.items() if n in self._perimeters}
                self._no_split[name] = per
                continue
            model = self._motions[name]
            if self._approaching(pieces, model):
                continue
            try:
                fitted = [self._fresh_fit(q) for q in pieces]
            except PerimeterError:  # a piece still loops: keep the (simple) parent
                self._stats = replace(self._stats, vetoed=self._stats.vetoed + 1)
                continue
            new = [q.with_name(self._unique(split_name(name, k))) for k, q in enumerate(fitted)]
            self._replace((name,), [(p, model) for p in new])
            events.append(PerimeterEvent(self._t, "split", (name,), tuple(p.name for p in new)))
        return tuple(events)

    def _fresh_fit(self, per: Perimeter) -> Perimeter:
        """``per`` if its curve is simple, else a refined fit (:func:`fit_simple`, counted)."""
        if per.is_simple:
            return per
        fit = fit_simple(
            per.samples,
            name=per.name,
            degree=per.degree,
            n_calculated=per.n_calculated,
            max_rounds=self.max_refine,
        )
        self._stats = replace(self._stats, refined=self._stats.refined + 1)
        return fit.perimeter

    def _approaching(self, pieces: Sequence[Perimeter], model: MotionModel) -> bool:
        """Whether the pieces of a split would move towards each other (PER-SPLIT-SEP).

        The pieces are moved by the model they would inherit for one more step
        of the current ``dt`` (with a private generator seeded from the set's
        seed and step count, so the set's random stream is unchanged); if any
        pair's sample-polygon distance shrinks, the split is not made: the
        pieces would merge back soon (two growing circles that merged open gaps
        in their waist while the lobes grow towards each other). A pinch, whose
        halves move apart, splits.
        """
        dt = self._dt_run
        if model.is_static or dt == 0:
            return False
        rng = np.random.default_rng((self._seed, self._k))
        now = [shapely.Polygon(q.samples) for q in pieces]
        nxt = [
            shapely.Polygon(q.samples + model.displace(q.samples, self._t, dt, rng)) for q in pieces
        ]
        i, j = np.triu_indices(len(pieces), 1)
        before = shapely.distance(np.take(now, i), np.take(now, j))
        after = shapely.distance(np.take(nxt, i), np.take(nxt, j))
        return bool(np.any(after < before))

    def plot(self, ax=None, **kwargs):
        """Plot all perimeters; returns the matplotlib Axes.

        Examples
        --------
        >>> import perimctl as pc
        >>> s = pc.PerimeterSet([pc.Perimeter(pc.circle(n=30), name="A", degree=3)],
        ...                     merge_distance=0.1, split_delta=0.5, fov_area=0.1)
        >>> ax = s.plot()
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for per in self._perimeters.values():
            per.plot(ax, **kwargs)
        ax.set_title(f"t = {self._t:g} s")
        return ax
