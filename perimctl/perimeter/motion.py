"""Motion models for the knot samples of a dynamic perimeter (thesis Sec. 3.1.4, Eq. 3.2).

A motion model maps the current knot samples of one perimeter to their
**displacement** over ``[t, t + dt]``::

    delta = model.displace(samples, t, dt, rng)     # (n, 2) -> (n, 2)

:class:`MotionModel` is the protocol (structural: a user's class need not inherit from
anything, it needs ``displace``, ``max_speed`` and ``is_static``); :class:`MotionBase`
gives defaults for the last two and ``+`` composition, and the built-in models derive
from it. A model works for any sample count
(merged and split perimeters change counts), is stateless (everything it needs comes
from the samples, the time and the random generator the owning
:class:`~perimctl.PerimeterSet` seeds), and is composable: :class:`ComposedMotion` adds
the displacements of several models computed from the same samples (superposition of
velocities) and :class:`NoisyMotion` adds seeded Gaussian noise. ``a + b`` composes.

The built-in models are the parts of kind ``"motion"`` of :data:`perimctl.REGISTRY` a
scenario file names (``motion = { kind = "radial", rate = 0.05 }``), each registered with
the record of its keys (``RadialKeys``, ...: the keys of the table, with the model's
defaults and ranges; the scenario reader checks a table against it before building the
model, which checks the same ranges itself).

Every model reports ``max_speed`` (an upper bound on a knot sample's speed, ``inf`` when
unbounded, e.g. Gaussian noise) so the assumption of Eq. 3.2 (boundary much slower than
the robots) can be checked before a run.

The built-in models compute their displacements with compiled kernels
(:mod:`perimctl._kernels.motion`); a user's model is plain Python and runs the same way,
only slower.

Geometric safety (no self-intersection, no duplicate samples) is not a property of a
motion but of the moved ring: :func:`rings_ok`, :func:`safe_displacement` and
:class:`MotionStep` live in :mod:`perimctl.perimeter.certificates` and are re-exported
here. A step that would break the ring is halved up to ``max_halvings`` times and, if
still bad, the perimeter does not move during that step; the set counts both cases.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> rng = np.random.default_rng(0)
>>> m = pc.RadialMotion(rate=0.1) + pc.StaticMotion()
>>> d = m.displace(pc.circle(n=8, radius=2.0), t=0.0, dt=1.0, rng=rng)
>>> np.round(np.linalg.norm(d, axis=1), 12).tolist() == [0.1] * 8
True

A user's model needs no base class, only the three members:

>>> class Drift:
...     max_speed = 0.1
...     is_static = False
...     def displace(self, samples, t, dt, rng):
...         return np.tile([0.1 * dt, 0.0], (len(samples), 1))
>>> isinstance(Drift(), pc.MotionModel), (Drift() + pc.StaticMotion()).max_speed
(True, 0.1)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, cast, runtime_checkable

import numpy as np

from .._kernels.motion import (
    DRAW_NOISE,
    DRAW_NONE,
    DRAW_WALK,
    RadialParams,
    WalkParams,
    centroid_sums,
    draw_many,
    noise_many,
    radial_displacement,
    radial_many,
    smooth_ring,
    walk_displacement,
    walk_many,
)
from .._settings import ModelSpec, key_doc, setting
from .._validate import MAX_LENGTH, MAX_SMOOTH, MAX_SPEED, MAX_TIME, bounded, finite, point2
from ..errors import InputError
from ..registry import register
from .certificates import _ring_ok as _ring_ok
from .certificates import _rings_ok_exact as _rings_ok_exact

if TYPE_CHECKING:
    from typing import _ProtocolMeta
else:
    _ProtocolMeta = type(Protocol)

__all__ = [
    "ComposedMotion",
    "MorphMotion",
    "MotionBase",
    "MotionModel",
    "NoisyMotion",
    "PinchMotion",
    "RadialMotion",
    "RandomWalkMotion",
    "StaticMotion",
    "centroid",
]


# --------------------------------------------------------------------------- scenario keys
# One record per model: the keys of a ``motion = {kind = ..., ...}`` table with the model's
# defaults and ranges (tests check that they are the signatures' defaults).

_CENTER: dict[str, Any] = {"unit": "m", "ge": -MAX_LENGTH, "le": MAX_LENGTH}
_START: dict[str, Any] = {"unit": "s", "ge": 0, "le": MAX_TIME}
_SPEED: dict[str, Any] = {"unit": "m/s", "ge": 0, "le": MAX_SPEED}


@dataclass(frozen=True)
class StaticKeys:
    """``motion = {kind = "static"}`` (:class:`StaticMotion`): no keys."""


@dataclass(frozen=True)
class RandomWalkKeys:
    """``motion = {kind = "random_walk", ...}`` (:class:`RandomWalkMotion`)."""

    speed: float = field(metadata=key_doc("largest sample speed", **_SPEED))
    smooth: float = setting(0.0, "smoothing along the ring", unit="samples", ge=0, le=MAX_SMOOTH)


@dataclass(frozen=True)
class RadialKeys:
    """``motion = {kind = "radial", ...}`` (:class:`RadialMotion`)."""

    rate: float = field(
        metadata=key_doc("radial speed (> 0 expands)", unit="m/s", ge=-MAX_SPEED, le=MAX_SPEED)
    )
    center: tuple[float, float] | None = setting(
        None, "centre (absent: the samples' centroid)", shown="centroid", **_CENTER
    )
    start: float = setting(0.0, "start of the motion", **_START)
    stop: float | None = setting(None, "end of the motion", shown="never", also="> start", **_START)
    stop_radius: float | None = setting(
        None, "samples stop at this distance", unit="m", gt=0, le=MAX_LENGTH, shown="none"
    )


@dataclass(frozen=True)
class MorphKeys:
    """``motion = {kind = "morph", ...}`` (:class:`MorphMotion`; the target's samples)."""

    target: ModelSpec = field(metadata=key_doc("shape table of the target"))
    center: tuple[float, float] = setting((0.0, 0.0), "pole of the polar matching", **_CENTER)
    start: float = setting(0.0, "start of the morph", **_START)
    end: float = setting(1.0, "time the target is reached", also="> start", **_START)


@dataclass(frozen=True)
class NoiseKeys:
    """``motion = {kind = "noise", ...}`` (:class:`NoisyMotion` of a static model)."""

    sigma: float = field(
        metadata=key_doc("Brownian intensity", unit="m/sqrt(s)", ge=0, le=MAX_SPEED)
    )
    smooth: float = setting(0.0, "smoothing along the ring", unit="samples", ge=0, le=MAX_SMOOTH)


@dataclass(frozen=True)
class PinchKeys:
    """``motion = {kind = "pinch", ...}`` (:class:`PinchMotion`)."""

    speed: float = field(metadata=key_doc("speed of the halves", **_SPEED))
    squeeze: float = setting(0.0, "speed of the waist", **_SPEED)
    width: float = setting(1.0, "width of the pinch field", unit="m", gt=0, le=MAX_LENGTH)
    center: tuple[float, float] = setting((0.0, 0.0), "centre of the pinch", **_CENTER)
    angle: float = setting(0.0, "direction the halves move along", unit="rad")
    start: float = setting(0.0, "start of the pinch", **_START)
    stop: float | None = setting(None, "end of the pinch", shown="never", also="> start", **_START)


def _speed(field: str, value: object) -> float:
    """A speed in ``[0, MAX_SPEED]`` m/s."""
    return bounded(field, value, ge=0.0, le=MAX_SPEED)


def _window(
    owner: object, start: object, stop: object, *, stop_name: str = "stop", required: bool = False
) -> tuple[float, float | None]:
    """Validated ``(start, stop)`` of an activity window: ``0 <= start < stop <= MAX_TIME``.

    ``stop`` may be None (forever) unless ``required``. Sets both on the frozen ``owner``.
    """
    cls = type(owner).__name__
    t0 = bounded(f"{cls}.start", start, ge=0.0, le=MAX_TIME)
    t1: float | None = None
    if stop is not None or required:
        t1 = bounded(f"{cls}.{stop_name}", stop, ge=0.0, le=MAX_TIME)
        if not t1 > t0:
            raise InputError(f"{cls}.{stop_name}", f"must be after start ({t1:g} <= {t0:g} s)")
    object.__setattr__(owner, "start", t0)
    object.__setattr__(owner, stop_name, t1)
    return t0, t1


def centroid(samples: np.ndarray) -> np.ndarray:
    """Area centroid of the sample polygon (falls back to the mean if degenerate).

    ``c = (sum (p_i + p_j) c_i) / (6 A)`` with ``c_i = x_i y_j - x_j y_i`` and ``A``
    the shoelace area (``j = i + 1`` cyclically); the mean of the samples when
    ``|A| <= 1e-300``. The centre of :class:`RadialMotion` when it is given none.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.centroid(pc.circle(n=12, center=(1.0, -2.0))).round(12).tolist()
    [1.0, -2.0]
    """
    p = np.ascontiguousarray(samples, dtype=float)
    a, sx, sy = centroid_sums(p)
    if abs(a) <= 1e-300:
        return p.mean(axis=0)
    return np.array([sx, sy]) / (6.0 * a)


class _MotionModelMeta(_ProtocolMeta):
    """Metaclass of :class:`MotionModel`: ``isinstance`` without lookups for the built-ins.

    The structural check of a runtime-checkable protocol looks up every member on every
    call (tens of microseconds: a perimeter set checks each of its models). An instance
    of :class:`MotionBase` has all members by construction (a subclass without
    ``displace`` cannot be instantiated), so it is accepted at once; any other object
    gets the structural check.
    """

    def __instancecheck__(cls, instance: object) -> bool:
        if cls is MotionModel and isinstance(instance, MotionBase):
            return True
        return super().__instancecheck__(instance)


@runtime_checkable
class MotionModel(Protocol, metaclass=_MotionModelMeta):
    """Protocol of a knot-sample motion model (see the module docstring).

    All three members are required: :class:`~perimctl.PerimeterSet` checks
    ``isinstance(model, MotionModel)`` (a structural check: a class that does not
    inherit from anything passes when it has the three members) and rejects any other
    value with ``motions['X']: must be a MotionModel``. ``max_speed`` and
    ``is_static`` may be plain attributes or properties.

    A model that cannot say more can take the defaults of :class:`MotionBase`
    (``max_speed = inf``, ``is_static = False``): the perimeter set then calls
    ``displace`` every step and refits the perimeter, and reports an unbounded boundary
    speed (``PerimeterSet.max_boundary_speed`` is ``inf``, so Eq. 3.2 cannot be
    checked for it). Only ``is_static = True`` makes the set skip a perimeter, so a
    model must say it only when ``displace`` is always zero.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> isinstance(pc.RandomWalkMotion(speed=0.1), pc.MotionModel)
    True
    >>> class NoDisplace:
    ...     max_speed, is_static = 0.0, True
    >>> isinstance(NoDisplace(), pc.MotionModel)
    False
    """

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        """Displacement ``(n, 2)`` of the ``(n, 2)`` samples over ``[t, t + dt]``.

        ``rng`` is the set's seeded generator: a random model draws from it (and only
        from it), so runs are reproducible.
        """
        ...  # pragma: no cover

    @property
    def max_speed(self) -> float:
        """Upper bound of a knot sample's speed (m/s); ``inf`` if unbounded."""
        ...  # pragma: no cover

    @property
    def is_static(self) -> bool:
        """True when the model never moves a sample (the set then skips the refit)."""
        ...  # pragma: no cover


class MotionBase(ABC):
    """Defaults of the optional :class:`MotionModel` members and ``+`` composition.

    A subclass implements :meth:`displace`; it inherits ``max_speed = inf``
    (unbounded), ``is_static = False`` and ``a + b`` / ``b + a`` (a
    :class:`ComposedMotion`, also with a model that does not derive from this class).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> class Shift(pc.MotionBase):
    ...     def displace(self, samples, t, dt, rng):
    ...         return np.full(np.shape(samples), dt)
    >>> m = Shift() + pc.RadialMotion(rate=0.2)
    >>> m.max_speed, m.is_static
    (inf, False)
    """

    @abstractmethod
    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        """Displacement ``(n, 2)`` of the ``(n, 2)`` samples over ``[t, t + dt]``."""

    @property
    def max_speed(self) -> float:
        """Upper bound of a knot sample's speed (m/s); ``inf`` if unbounded."""
        return float("inf")

    @property
    def is_static(self) -> bool:
        """True when the model never moves a sample (the set then skips the refit)."""
        return False

    def __add__(self, other: object) -> ComposedMotion:
        if not isinstance(other, MotionModel):
            return NotImplemented
        return ComposedMotion((self, other))

    def __radd__(self, other: object) -> ComposedMotion:
        if not isinstance(other, MotionModel):
            return NotImplemented
        return ComposedMotion((other, self))


@register("motion", "static", keys=StaticKeys, summary="the samples do not move")
@dataclass(frozen=True)
class StaticMotion(MotionBase):
    """Samples do not move.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.StaticMotion().displace(np.ones((3, 2)), 0.0, 1.0, None).tolist()
    [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    """

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        return np.zeros_like(np.asarray(samples, dtype=float))

    @property
    def max_speed(self) -> float:
        return 0.0

    @property
    def is_static(self) -> bool:
        return True


@dataclass(frozen=True)
class ComposedMotion(MotionBase):
    """Sum of the displacements of several models (all from the same samples).

    Examples
    --------
    >>> import perimctl as pc
    >>> m = pc.ComposedMotion((pc.RadialMotion(rate=0.1), pc.RadialMotion(rate=0.2)))
    >>> round(m.max_speed, 12)
    0.3
    """

    models: tuple[MotionModel, ...]

    def __post_init__(self) -> None:
        if not all(isinstance(m, MotionModel) for m in self.models):
            raise InputError("ComposedMotion.models", "must all be MotionModel instances")

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        d = np.zeros_like(np.asarray(samples, dtype=float))
        for m in self.models:
            d = d + m.displace(samples, t, dt, rng)
        return d

    @property
    def max_speed(self) -> float:
        return float(sum(m.max_speed for m in self.models))

    @property
    def is_static(self) -> bool:
        return all(m.is_static for m in self.models)


@register(
    "motion",
    "noise",
    keys=NoiseKeys,
    preset={"model": StaticMotion()},
    summary="seeded Brownian noise, optionally smoothed along the ring",
)
@dataclass(frozen=True)
class NoisyMotion(MotionBase):
    """A model plus additive isotropic Gaussian noise of ``sigma`` metres per
    ``sqrt(second)`` (a Brownian increment, std ``sigma sqrt(dt)`` per axis).

    The noise can be smoothed along the ring over ``smooth`` samples (a
    Gaussian kernel, periodic) so neighbouring samples move coherently.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.NoisyMotion(pc.StaticMotion(), sigma=0.01)
    >>> a = m.displace(pc.circle(n=10), 0.0, 1.0, np.random.default_rng(1))
    >>> b = m.displace(pc.circle(n=10), 0.0, 1.0, np.random.default_rng(1))
    >>> bool(np.array_equal(a, b)), m.max_speed
    (True, inf)
    """

    model: MotionModel
    sigma: float
    smooth: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.model, MotionModel):
            raise InputError("NoisyMotion.model", f"must be a MotionModel, got {self.model!r}")
        object.__setattr__(self, "sigma", _speed("NoisyMotion.sigma", self.sigma))
        object.__setattr__(
            self, "smooth", bounded("NoisyMotion.smooth", self.smooth, ge=0.0, le=MAX_SMOOTH)
        )

    def _draw(self, shape: tuple[int, ...], dt: float, rng: np.random.Generator) -> np.ndarray:
        """The Brownian increments of one step (the generator's draw of :meth:`displace`)."""
        return rng.normal(scale=self.sigma * np.sqrt(dt), size=shape)

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        p = np.asarray(samples, dtype=float)
        noise = self._draw(p.shape, dt, rng)
        if self.smooth > 0:
            noise = smooth_ring(noise, float(self.smooth))
        return self.model.displace(p, t, dt, rng) + noise

    @property
    def max_speed(self) -> float:
        return float("inf") if self.sigma > 0 else self.model.max_speed


@register(
    "motion",
    "random_walk",
    keys=RandomWalkKeys,
    summary="a bounded-speed random walk of the samples",
)
@dataclass(frozen=True)
class RandomWalkMotion(MotionBase):
    """Bounded-speed random walk: each sample moves at most ``speed * dt`` per step.

    Random steps are drawn uniformly in the disc of radius ``speed * dt``,
    optionally smoothed along the ring over ``smooth`` samples (periodic
    Gaussian kernel) and rescaled so that no step exceeds ``speed * dt``: the
    per-sample speed bound of Eq. 3.2 holds by construction.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.RandomWalkMotion(speed=0.05, smooth=2.0)
    >>> d = m.displace(pc.circle(n=50), 0.0, 0.1, np.random.default_rng(0))
    >>> bool(np.linalg.norm(d, axis=1).max() <= 0.005 + 1e-15)
    True
    """

    speed: float
    smooth: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _speed("RandomWalkMotion.speed", self.speed))
        object.__setattr__(
            self, "smooth", bounded("RandomWalkMotion.smooth", self.smooth, ge=0.0, le=MAX_SMOOTH)
        )

    def _draw(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Directions and uniform radii of ``n`` steps (the generator's draws of
        :meth:`displace`, in its order; the kernel takes the square root)."""
        ang = rng.uniform(0.0, 2.0 * np.pi, size=n)
        return ang, rng.uniform(0.0, 1.0, size=n)

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        ang, u = self._draw(len(samples), rng)
        return walk_displacement(ang, u, self._params(dt))

    def _params(self, dt: float) -> WalkParams:
        """The kernel's record of a step of ``dt``."""
        return WalkParams(float(self.speed * dt), float(self.smooth))

    @property
    def max_speed(self) -> float:
        return float(self.speed)


@register("motion", "radial", keys=RadialKeys, summary="expansion or shrinking about a centre")
@dataclass(frozen=True)
class RadialMotion(MotionBase):
    """Radial expansion (``rate > 0``) or shrinking (``rate < 0``) about a centre.

    Each sample moves along the ray from the centre (``center=None``: the
    current area centroid of the samples, so merged or split children expand
    about their own centroid) at ``|rate|`` m/s, during ``[start, stop)``
    (``stop=None``: forever), and stops once its distance to the centre passes
    ``stop_radius`` (beyond it when expanding, below it when shrinking).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.RadialMotion(rate=-0.5, stop_radius=0.8)
    >>> p = pc.circle(n=6, radius=1.0)
    >>> np.round(np.linalg.norm(p + m.displace(p, 0.0, 1.0, None), axis=1), 12).tolist()
    [0.8, 0.8, 0.8, 0.8, 0.8, 0.8]
    """

    rate: float
    center: tuple[float, float] | None = None
    start: float = 0.0
    stop: float | None = None
    stop_radius: float | None = None

    def __post_init__(self) -> None:
        rate = bounded("RadialMotion.rate", self.rate, ge=-MAX_SPEED, le=MAX_SPEED)
        object.__setattr__(self, "rate", rate)
        if self.stop_radius is not None:
            r = bounded("RadialMotion.stop_radius", self.stop_radius, gt=0.0, le=MAX_LENGTH)
            object.__setattr__(self, "stop_radius", r)
        if self.center is not None:
            object.__setattr__(
                self, "center", tuple(point2("RadialMotion.center", self.center).tolist())
            )
        _window(self, self.start, self.stop)

    def _active_time(self, t: float, dt: float) -> float:
        lo = max(t, self.start)
        hi = t + dt if self.stop is None else min(t + dt, self.stop)
        return max(0.0, hi - lo)

    def _params(self, t: float, dt: float) -> RadialParams:
        """The kernel's record of the step over ``[t, t + dt]``."""
        cx, cy = (np.nan, np.nan) if self.center is None else self.center
        return RadialParams(
            cx=float(cx),
            cy=float(cy),
            step=float(self.rate * self._active_time(t, dt)),
            stop_radius=np.nan if self.stop_radius is None else float(self.stop_radius),
            rate=float(self.rate),
            about_centroid=self.center is None,
        )

    @staticmethod
    def _params_many(models: Sequence[RadialMotion], t: float, dt: float) -> np.ndarray:
        """:meth:`_params` of many models as rows ``(cx, cy, step, stop_radius, rate,
        about_centroid)`` (the same numbers: :meth:`_active_time` element by element)."""
        m = len(models)
        rows = np.empty((m, 6))
        start = np.empty(m)
        stop = np.empty(m)
        for r, q in enumerate(models):
            c = q.center
            rows[r, 0], rows[r, 1] = (np.nan, np.nan) if c is None else c
            rows[r, 3] = np.nan if q.stop_radius is None else q.stop_radius
            rows[r, 4] = q.rate
            rows[r, 5] = c is None
            start[r] = q.start
            stop[r] = np.inf if q.stop is None else q.stop
        # max(t, start), min(t + dt, stop) (t + dt when there is no stop), max(0, hi - lo)
        active = np.maximum(0.0, np.minimum(t + dt, stop) - np.maximum(t, start))
        rows[:, 2] = rows[:, 4] * active
        return rows

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        p = np.ascontiguousarray(samples, dtype=float)
        return radial_displacement(p, self._params(t, dt))

    @property
    def max_speed(self) -> float:
        return abs(float(self.rate))

    @property
    def is_static(self) -> bool:
        return self.rate == 0


def _ray_polygon_radius(poly: np.ndarray, c: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Distance from ``c`` along direction ``theta`` to the far crossing of a closed
    polygon (exact ray-segment intersections, vectorised)."""
    a = poly - c
    b = np.roll(a, -1, axis=0)
    d = np.c_[np.cos(theta), np.sin(theta)]  # (m, 2)
    e = b - a  # (k, 2)
    # solve s d = a + w e for s >= 0, 0 <= w < 1
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    num_s = a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]
    num_w = a[None, :, 0] * d[:, None, 1] - a[None, :, 1] * d[:, None, 0]
    ok = np.abs(den) > 1e-300
    s = np.divide(num_s, den, out=np.full(den.shape, -1.0), where=ok)
    w = np.divide(num_w, den, out=np.full(den.shape, -1.0), where=ok)
    hit = ok & (s > 0) & (w >= 0) & (w < 1)
    r = np.where(hit, s, -np.inf).max(axis=1)
    if not np.isfinite(r).all():
        raise InputError("MorphMotion.target", "polygon is not star-shaped about the centre")
    return r


@register("motion", "morph", keys=MorphKeys, summary="a scripted morph toward a target shape")
@dataclass(frozen=True)
class MorphMotion(MotionBase):
    """Scripted morph of the samples toward a target shape during ``[start, end]``.

    Each sample is matched to a target point by its **current polar angle**
    ``theta`` about ``center``, and moves toward it so that it arrives at
    ``end`` (linear interpolation of the remaining way): displacement
    ``(q(theta) - p) * min(1, dt / (end - t))`` for ``t`` in the window. This
    works for any sample count, so merged and split children keep morphing.

    ``target`` may be

    * a callable ``theta -> r`` (radii, shape ``(m,)``): the star-shaped curve
      ``r(theta)`` about ``center`` (samples move radially);
    * a callable ``theta -> points`` (shape ``(m, 2)``, relative to ``center``):
      any target, e.g. two separate lobes to pinch a dumbbell into a split;
    * an ``(k, 2)`` array: a polygon star-shaped about ``center``, converted
      to ``r(theta)`` by exact ray intersection.

    The speed bound ``max_speed`` is not known in closed form (``inf``).
    Matching by polar angle assumes the perimeter stays star-shaped about
    ``center``; pieces of a split usually are not (they lie on one side of
    it), so give them their own model rather than inheriting a morph (use
    :class:`PinchMotion`, a spatial field, to drive a split).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.MorphMotion(lambda th: 2.0 + 0 * th, start=0.0, end=10.0)
    >>> p = pc.circle(n=8)
    >>> for k in range(10):
    ...     p = p + m.displace(p, float(k), 1.0, None)
    >>> bool(np.allclose(np.linalg.norm(p, axis=1), 2.0))
    True
    """

    target: Callable[[np.ndarray], np.ndarray] | np.ndarray
    center: tuple[float, float] = (0.0, 0.0)
    start: float = 0.0
    end: float = 1.0

    def __post_init__(self) -> None:
        _window(self, self.start, self.end, stop_name="end", required=True)
        object.__setattr__(
            self, "center", tuple(point2("MorphMotion.center", self.center).tolist())
        )
        if not callable(self.target):
            try:
                poly = np.asarray(self.target, dtype=float)
            except (TypeError, ValueError):
                raise InputError(
                    "MorphMotion.target", "must be a function or an array of [x, y] points"
                ) from None
            if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
                raise InputError("MorphMotion.target", "array must have shape (k >= 3, 2)")
            if not np.isfinite(poly).all() or np.abs(poly).max() > MAX_LENGTH:
                raise InputError(
                    "MorphMotion.target", f"points must be finite and within {MAX_LENGTH:g} m"
                )
            object.__setattr__(self, "target", poly)

    def target_points(self, theta: np.ndarray) -> np.ndarray:
        """Target points (absolute) for polar angles ``theta`` about the centre."""
        c = np.asarray(self.center, dtype=float)
        theta = np.asarray(theta, dtype=float)
        if callable(self.target):
            q = np.asarray(self.target(theta), dtype=float)
            if q.shape == theta.shape:
                return c + q[:, None] * np.c_[np.cos(theta), np.sin(theta)]
            if q.shape == (*theta.shape, 2):
                return c + q
            raise InputError("MorphMotion.target", f"returned shape {q.shape} for {theta.shape}")
        r = _ray_polygon_radius(self.target, c, theta)
        return c + r[:, None] * np.c_[np.cos(theta), np.sin(theta)]

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        p = np.asarray(samples, dtype=float)
        if t + dt <= self.start or t >= self.end:
            return np.zeros_like(p)
        t0 = max(t, self.start)
        frac = min(1.0, (t + dt - t0) / (self.end - t0))
        c = np.asarray(self.center, dtype=float)
        theta = np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0])
        return (self.target_points(theta) - p) * frac


@register(
    "motion",
    "pinch",
    keys=PinchKeys,
    summary="a field pulling two halves apart until the shape splits",
)
@dataclass(frozen=True)
class PinchMotion(MotionBase):
    """A pinch that pulls the two halves of a shape apart until it splits.

    A spatial velocity field (so it acts the same on any sample count and on
    the pieces after a split): in the frame centred at ``center`` and rotated
    by ``angle``, ``v_x = speed tanh(x / width)`` (halves move apart) and
    ``v_y = -squeeze tanh(y / width) exp(-(x / width)^2)`` (the waist narrows),
    active during ``[start, stop)``. Speeds are bounded by
    ``hypot(speed, squeeze)``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.PinchMotion(speed=0.2, squeeze=0.1, width=0.5)
    >>> d = m.displace(np.array([[2.0, 0.0], [-2.0, 0.0], [0.0, 1.0]]), 0.0, 1.0, None)
    >>> np.round(d, 3).tolist()
    [[0.2, -0.0], [-0.2, 0.0], [0.0, -0.096]]
    """

    speed: float
    squeeze: float = 0.0
    width: float = 1.0
    center: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0
    start: float = 0.0
    stop: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _speed("PinchMotion.speed", self.speed))
        object.__setattr__(self, "squeeze", _speed("PinchMotion.squeeze", self.squeeze))
        width = bounded("PinchMotion.width", self.width, gt=0.0, le=MAX_LENGTH)
        object.__setattr__(self, "width", width)
        object.__setattr__(
            self, "center", tuple(point2("PinchMotion.center", self.center).tolist())
        )
        object.__setattr__(self, "angle", finite("PinchMotion.angle", self.angle))
        _window(self, self.start, self.stop)

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        p = np.asarray(samples, dtype=float)
        lo = max(t, self.start)
        hi = t + dt if self.stop is None else min(t + dt, self.stop)
        tau = max(0.0, hi - lo)
        c, s = np.cos(self.angle), np.sin(self.angle)
        rot = np.array([[c, -s], [s, c]])
        q = (p - np.asarray(self.center, dtype=float)) @ rot
        w = self.width
        v = np.c_[
            self.speed * np.tanh(q[:, 0] / w),
            -self.squeeze * np.tanh(q[:, 1] / w) * np.exp(-((q[:, 0] / w) ** 2)),
        ]
        return tau * (v @ rot.T)

    @property
    def max_speed(self) -> float:
        return float(np.hypot(self.speed, self.squeeze))

    @property
    def is_static(self) -> bool:
        return self.speed == 0 and self.squeeze == 0


def _stack_rows(parts: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(concatenated parts, int64 row starts (len(parts) + 1))``."""
    starts = _starts(np.array([len(a) for a in parts], dtype=np.int64))
    return np.ascontiguousarray(np.concatenate(parts), dtype=np.float64), starts


#: models from which :func:`_displace_all` batches (below, one ``displace`` call each is
#: faster: ``analysis/bench_perimeter_set.py`` measures both)
BATCHED_FROM = 16


def _displace_all(
    models: Sequence[MotionModel],
    samples: Sequence[np.ndarray],
    t: float,
    dt: float,
    rng: np.random.Generator,
) -> list[np.ndarray]:
    """``[m.displace(p, t, dt, rng) for m, p in zip(models, samples)]``, batched.

    For :class:`~perimctl.PerimeterSet`'s update of many perimeters (from
    :data:`BATCHED_FROM` models on; fewer get one ``displace`` call each). The generator
    is drawn in the models' order, exactly as one ``displace`` call each would draw it:
    the draws of the built-in :class:`RandomWalkMotion` and :class:`NoisyMotion` about a
    :class:`StaticMotion` (exactly those classes: a subclass may override ``displace``)
    in one compiled call (:func:`~perimctl._kernels.motion.draw_many`, from the generator
    itself) per run of them between other models, whose ``displace`` is called in its
    turn. Their arithmetic and that of :class:`RadialMotion` is then done in one compiled
    call per kind (:func:`~perimctl._kernels.motion.walk_many`,
    :func:`~perimctl._kernels.motion.radial_many`,
    :func:`~perimctl._kernels.motion.noise_many`: the same operations as one call per
    ring, so the same numbers). The displacements of a kind are views of one array.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> from perimctl.perimeter.motion import _displace_all
    >>> ms = [pc.RandomWalkMotion(speed=0.1, smooth=2.0), pc.RadialMotion(rate=0.1),
    ...       pc.NoisyMotion(pc.StaticMotion(), sigma=0.1)] * 6   # (18: batched)
    >>> ps = [pc.circle(n=n) for n in (10, 12, 14)] * 6
    >>> got = _displace_all(ms, ps, 0.0, 0.5, np.random.default_rng(2))
    >>> rng = np.random.default_rng(2)
    >>> all(np.array_equal(g, m.displace(p, 0.0, 0.5, rng)) for g, m, p in zip(got, ms, ps))
    True
    """
    if len(models) < BATCHED_FROM:  # (the batch's fixed cost is larger there)
        return [m.displace(p, t, dt, rng) for m, p in zip(models, samples, strict=True)]
    out: list[np.ndarray | None] = [None] * len(models)
    kinds: list[int] = []  # (the draw plan of every ring, in order: draw_many)
    counts: list[int] = []
    scales: list[float] = []
    walk: list[int] = []
    noise: list[int] = []
    radial: list[int] = []
    other: list[int] = []  # (the models whose own displace is called)
    for k, (m, p) in enumerate(zip(models, samples, strict=True)):
        kind = type(m)  # (exact classes: a subclass may override displace)
        if kind is RandomWalkMotion:
            walk.append(k)
            kinds.append(DRAW_WALK)
            counts.append(len(p))
            scales.append(0.0)
        elif kind is NoisyMotion and type(m.model) is StaticMotion:  # type: ignore[attr-defined]
            noise.append(k)
            kinds.append(DRAW_NOISE)
            counts.append(np.shape(p)[0])
            scales.append(m.sigma)  # type: ignore[attr-defined]
        elif kind is RadialMotion:
            radial.append(k)
            kinds.append(DRAW_NONE)
            counts.append(0)
            scales.append(0.0)
        else:
            other.append(k)
            kinds.append(DRAW_NONE)
            counts.append(0)
            scales.append(0.0)
    if walk or noise:
        kind_a = np.array(kinds, dtype=np.int64)
        count_a = np.array(counts, dtype=np.int64)
        # (a noise's standard deviation per step, as NoisyMotion._draw computes it)
        scale_a = np.array(scales) * np.sqrt(dt)
        walk_rows = count_a[kind_a == DRAW_WALK]
        noise_rows = count_a[kind_a == DRAW_NOISE]
        ang_all, u_all = np.empty(int(walk_rows.sum())), np.empty(int(walk_rows.sum()))
        noise_all = np.empty((int(noise_rows.sum()), 2))
    # the draws in order, one compiled call per run of built-in models between the rings
    # whose own displace is called (it may draw from the generator too)
    lo = wa = na = 0
    for j in [*other, len(kinds)]:
        if (walk or noise) and j > lo:
            draw_many(
                rng, kind_a[lo:j], count_a[lo:j], scale_a[lo:j],
                ang_all[wa:], u_all[wa:], noise_all[na:],
            )  # fmt: skip
            wa += int(count_a[lo:j][kind_a[lo:j] == DRAW_WALK].sum())
            na += int(count_a[lo:j][kind_a[lo:j] == DRAW_NOISE].sum())
        if j < len(kinds):  # (plan entry j is model j)
            out[j] = models[j].displace(samples[j], t, dt, rng)
        lo = j + 1
    if walk:
        starts = _starts(walk_rows)
        # (each model's record, built where it always is: RandomWalkMotion._params)
        par = np.array([cast("RandomWalkMotion", models[k])._params(dt) for k in walk])
        step, sigma = np.ascontiguousarray(par[:, 0]), np.ascontiguousarray(par[:, 1])
        d = np.empty((ang_all.size, 2))
        walk_many(ang_all, u_all, starts, step, sigma, d)
        _scatter(out, walk, d, starts)
    if noise:
        starts = _starts(noise_rows)
        d = np.empty_like(noise_all)
        smooth = np.array([float(models[k].smooth) for k in noise])  # type: ignore[attr-defined]
        noise_many(noise_all, starts, smooth, d)
        _scatter(out, noise, d, starts)
    if radial:
        p_all, starts = _stack_rows([samples[k] for k in radial])
        par = RadialMotion._params_many([cast("RadialMotion", models[k]) for k in radial], t, dt)
        d = np.empty_like(p_all)
        radial_many(p_all, starts, par.reshape(-1, 6), d)
        _scatter(out, radial, d, starts)
    return cast("list[np.ndarray]", out)


def _starts(rows: np.ndarray) -> np.ndarray:
    """int64 row starts ``(len(rows) + 1,)`` of consecutive blocks of ``rows`` rows."""
    starts = np.zeros(rows.size + 1, dtype=np.int64)
    np.cumsum(rows, out=starts[1:])
    return starts


def _scatter(out: list, which: list[int], d: np.ndarray, starts: np.ndarray) -> None:
    """``out[which[r]] = d[starts[r] : starts[r + 1]]`` for every ring ``r``."""
    rows = starts.tolist()
    for r, k in enumerate(which):
        out[k] = d[rows[r] : rows[r + 1]]
