"""Coverage efficiency of every robot for every perimeter (thesis Sec. 3.2.3).

The coverage efficiency (Eq. 3.3) of a robot for a perimeter is

.. math::

    C_e = \\frac{L}{E_{ct}}, \\qquad E_{ct} = \\frac{t_t + ct}{N}, \\qquad
    ct = \\frac{L}{v_{max}}, \\qquad t_t = \\frac{d}{v_{max}}

(Eq. 3.4-3.7) with :math:`L` the perimeter length, :math:`d` the straight-line
distance from the robot to the perimeter's *entry point* (the closest point of
the curve) and :math:`N` the team size. Substituting gives the closed form used
here, which is exact (``L / (0 + L) == 1.0``) when the robot is on the curve:

.. math::

    C_e = N \\, v_{max} \\, \\frac{L}{d + L}.

So :math:`C_e` grows linearly with :math:`N`: a perimeter that already has robots
attracts more (erratum ``ALC-3.7-N``). The option ``team`` says what the team size does:

``team="multiply"`` (thesis alias ``"printed"``)
    :math:`C_e` multiplied by :math:`N`, Eq. 3.7 as printed.
``team="divide"`` (thesis alias ``"shared"``)
    :math:`C_e` divided by :math:`N`: the robots share the work,
    :math:`E_{ct} = N (t_t + ct)` and :math:`C_e = v_{max} L / (N (d + L))`, which falls
    with :math:`N`; it is what the perimeter swap needs to reproduce Experiment 3 (see
    :mod:`perimctl.allocation.swap`).

Both spellings are accepted everywhere; :func:`canonical_team` maps them to the first
(:data:`TEAM_ALIASES`), and results (e.g. :attr:`perimctl.Allocation.team`) carry it.

The core works on arrays (lengths ``(P,)``, distances ``(R, P)``) so it can be
tested with hand-computed numbers; :func:`efficiency_inputs` builds those arrays
from robot positions and perimeter objects (:class:`PerimeterLike`).

The travel distance :math:`d` of :math:`t_t` is the straight distance to the entry point,
as in the thesis. A :class:`TravelDistance` (``travel=``; e.g.
:meth:`perimctl.HazardAwareTransit.travel_distances`) replaces it by the length of the
path the robots will drive (round the other regions), so a robot behind a large region is
not ranked as if it could drive through it; without one nothing changes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal, Protocol, cast, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perimctl.errors import InputError

__all__ = [
    "TEAM_ALIASES",
    "AllocationError",
    "EfficiencyInputs",
    "PerimeterLike",
    "TravelDistance",
    "canonical_team",
    "coverage_efficiency",
    "efficiency_inputs",
    "team_size",
]

CanonicalTeam = Literal["multiply", "divide"]
"""What the team size :math:`N` does to :math:`C_e` (Eq. 3.7): multiply or divide it."""
Team = Literal["multiply", "divide", "printed", "shared"]
"""A :data:`CanonicalTeam` or its thesis alias (``"printed"``, ``"shared"``)."""

TEAM_ALIASES: Mapping[str, CanonicalTeam] = MappingProxyType(
    {"multiply": "multiply", "divide": "divide", "printed": "multiply", "shared": "divide"}
)
"""Every accepted spelling of the ``team`` option -> its canonical name (read-only).

``"multiply"`` (alias ``"printed"``: Eq. 3.7 as printed) multiplies :math:`C_e` by the
team size :math:`N`; ``"divide"`` (alias ``"shared"``: the robots share the work) divides
it by :math:`N`.
"""


class AllocationError(InputError):
    """Invalid input to the task-assignment functions (names the robot or perimeter)."""


@runtime_checkable
class PerimeterLike(Protocol):
    """What the allocation needs from a perimeter (``perimctl.Perimeter`` satisfies it).

    Attributes
    ----------
    name : str
        Identifier, unique within one call.
    samples : ndarray, shape (n, 2)
        Knot samples, counter-clockwise.
    knot_params : ndarray, shape (n,)
        Curve parameter of each knot sample, in [0, 1).
    polyline_length : float
        Eq. 3.4 over the calculated samples, closing segment included.
    length : float
        Accurate arc length of the curve.
    """

    @property
    def name(self) -> str: ...

    @property
    def samples(self) -> Any: ...

    @property
    def knot_params(self) -> Any: ...

    @property
    def polyline_length(self) -> float: ...

    @property
    def length(self) -> float: ...

    def arclength(self, u: Any) -> Any: ...

    def closest_point(self, points: Any) -> Any: ...


@runtime_checkable
class TravelDistance(Protocol):
    """The travel distance of :math:`t_t` (Eq. 3.6) when it is not the straight one.

    Called as ``travel(positions, entry_points, perimeters)`` with the ``(R, 2)`` robot
    positions, the ``(R, P, 2)`` entry points (closest points) and the ``P`` perimeters;
    returns the ``(R, P)`` distances the robots travel to them (finite, non-negative).
    """

    def __call__(
        self, positions: NDArray[np.float64], entry_points: NDArray[np.float64],
        perimeters: Sequence[Any],
    ) -> NDArray[np.float64]: ...  # fmt: skip


def _check_v_max(v_max: ArrayLike, n_robots: int) -> NDArray[np.float64]:
    v = np.asarray(v_max, dtype=float)
    if v.ndim == 0:
        v = np.full(n_robots, float(v))
        if not (np.isfinite(v_max) and float(cast(Any, v_max)) > 0):
            raise AllocationError("v_max", f"must be a finite positive speed, got {v_max!r}")
        return v
    if v.shape != (n_robots,):
        raise AllocationError(
            "v_max", f"must be a scalar or have shape ({n_robots},), got {v.shape}"
        )
    bad = np.flatnonzero(~(np.isfinite(v) & (v > 0)))
    if bad.size:
        i = int(bad[0])
        raise AllocationError(f"v_max[{i}]", f"must be a finite positive speed, got {v[i]!r}")
    return v


def _check_lengths(lengths: ArrayLike, ids: Sequence[str] | None = None) -> NDArray[np.float64]:
    L = np.asarray(lengths, dtype=float)
    if L.ndim != 1:
        raise AllocationError("lengths", f"must be one-dimensional (P,), got shape {L.shape}")
    bad = np.flatnonzero(~(np.isfinite(L) & (L > 0)))
    if bad.size:
        i = int(bad[0])
        item = f"perimeter {ids[i]!r}" if ids is not None else f"lengths[{i}]"
        raise AllocationError(item, f"length must be finite and positive, got {L[i]!r}")
    return L


def _check_distances(distances: ArrayLike, n_perimeters: int) -> NDArray[np.float64]:
    d = np.asarray(distances, dtype=float)
    if d.ndim != 2 or d.shape[1] != n_perimeters:
        raise AllocationError(
            "distances", f"must have shape (R, {n_perimeters}) (robots x perimeters), got {d.shape}"
        )
    bad = np.argwhere(~(np.isfinite(d) & (d >= 0)))
    if bad.size:
        r, p = (int(x) for x in bad[0])
        raise AllocationError(
            f"distances[{r}, {p}]", f"must be finite and non-negative, got {d[r, p]!r}"
        )
    return d


def canonical_team(value: object, *, field: str = "team") -> CanonicalTeam:
    """The canonical name of a ``team`` option value (Eq. 3.7): ``"multiply"`` or ``"divide"``.

    The one place that reads the option: ``"multiply"`` and its thesis alias
    ``"printed"`` multiply :math:`C_e` by the team size :math:`N` (Eq. 3.7 as printed);
    ``"divide"`` and its alias ``"shared"`` divide it by :math:`N` (the robots share the
    work). See :data:`TEAM_ALIASES`.

    Parameters
    ----------
    value : str
        One of the keys of :data:`TEAM_ALIASES`.
    field : str, optional
        Name of the option in the error message (e.g. ``"swap_team"``).

    Returns
    -------
    str
        ``"multiply"`` or ``"divide"``.

    Raises
    ------
    AllocationError
        Any other value.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.canonical_team("printed"), pc.canonical_team("divide")
    ('multiply', 'divide')
    >>> pc.canonical_team("crowd")
    Traceback (most recent call last):
    ...
    perimctl.allocation.efficiency.AllocationError: team: must be 'multiply' or 'divide' \
(thesis aliases 'printed', 'shared'), got 'crowd'
    """
    try:
        return TEAM_ALIASES[value]  # type: ignore[index]
    except (KeyError, TypeError):
        raise AllocationError(
            field,
            f"must be 'multiply' or 'divide' (thesis aliases 'printed', 'shared'), got {value!r}",
        ) from None


def _team_factor(allocated: ArrayLike, team: Team, count_self: bool) -> NDArray[np.float64]:
    """The team factor of Eq. 3.7: ``N`` (``"multiply"``) or ``1 / N`` (``"divide"``).

    ``N`` is :func:`team_size` of ``allocated``. The one place that maps a team size to
    its share of :math:`C_e` (the efficiency, both allocations and the swap rule use it).
    """
    n = team_size(allocated, count_self=count_self).astype(float)
    if canonical_team(team) == "multiply":
        return n
    return 1.0 / n


def team_size(allocated: ArrayLike, *, count_self: bool = False) -> NDArray[np.int64]:
    """The :math:`N` of Eq. 3.7 from the number of robots already allocated.

    Parameters
    ----------
    allocated : array_like of int
        Robots already allocated to each perimeter (the candidate excluded).
    count_self : bool, optional
        ``False`` (Eq. 3.7 as printed, Algorithm 4 line 4): ``N = max(1, allocated)``.
        ``True``: the team the candidate would be part of, ``N = allocated + 1``.

    Returns
    -------
    ndarray of int

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.team_size([0, 1, 2]).tolist(), pc.team_size([0, 1, 2], count_self=True).tolist()
    ([1, 1, 2], [1, 2, 3])
    """
    n = np.asarray(allocated)
    if not np.issubdtype(n.dtype, np.integer):
        n = n.astype(float)
        if not np.all(np.isfinite(n) & (n == np.round(n))):
            raise AllocationError("allocated", "must be whole numbers of robots")
    if np.any(n < 0):
        raise AllocationError("allocated", "must be non-negative")
    n = n.astype(np.int64)
    return n + 1 if count_self else np.maximum(n, 1)


def coverage_efficiency(
    lengths: ArrayLike,
    distances: ArrayLike,
    allocated: ArrayLike | None = None,
    *,
    v_max: ArrayLike,
    count_self: bool = False,
    team: Team = "multiply",
) -> NDArray[np.float64]:
    """Coverage efficiency matrix of every robot for every perimeter (Eq. 3.3-3.7, Alg. 4).

    Parameters
    ----------
    lengths : array_like, shape (P,)
        Perimeter lengths :math:`L` (Eq. 3.4), finite and positive.
    distances : array_like, shape (R, P)
        Straight-line distance of each robot to each perimeter's entry point
        (so :math:`t_t = d / v_{max}`, Eq. 3.6).
    allocated : array_like of int, shape (P,) or (R, P), optional
        Robots already allocated to each perimeter (default none); see :func:`team_size`.
    v_max : float or array_like, shape (R,)
        Maximum speed of each robot, finite and positive.
    count_self : bool, optional
        How :math:`N` is counted, see :func:`team_size`.
    team : {"multiply", "divide"}, optional
        What the team size does to :math:`C_e` (thesis aliases ``"printed"``,
        ``"shared"``, see :func:`canonical_team`). ``"multiply"`` (default):
        :math:`E_{ct} = (t_t + ct) / N` (Eq. 3.7 as printed), :math:`C_e \\propto N`.
        ``"divide"``: :math:`E_{ct} = N (t_t + ct)`, :math:`C_e \\propto 1/N`.

    Returns
    -------
    ndarray, shape (R, P)
        :math:`C_e = N v_{max} L / (d + L)` (``"multiply"``) in length per time.

    Raises
    ------
    AllocationError
        Non-positive or non-finite speed or length, negative or NaN distance, bad shapes.

    Examples
    --------
    Two robots and two circles of radius 1 and 2 (lengths 2 pi and 4 pi); robot 0 is
    on the first circle, robot 1 is 1 m from both:

    >>> import numpy as np, perimctl as pc
    >>> L = 2 * np.pi * np.array([1.0, 2.0])
    >>> d = np.array([[0.0, 3.0], [1.0, 1.0]])
    >>> ce = pc.coverage_efficiency(L, d, v_max=0.5)
    >>> np.round(ce, 4).tolist()
    [[0.5, 0.4036], [0.4313, 0.4631]]
    >>> np.round(pc.coverage_efficiency(L, d, [0, 2], v_max=0.5)[:, 1], 4).tolist()  # N = 2
    [0.8073, 0.9263]
    """
    L = _check_lengths(lengths)
    d = _check_distances(distances, L.size)
    v = _check_v_max(v_max, d.shape[0])
    if allocated is None:  # N = 1 everywhere
        a = np.zeros(L.size, dtype=np.int64)
        count_self = False
    else:
        a = np.asarray(allocated)
        if a.shape not in ((L.size,), d.shape):
            raise AllocationError(
                "allocated", f"must have shape ({L.size},) or {d.shape}, got {a.shape}"
            )
    factor = _team_factor(a, team, count_self)
    # L / E_ct = L N / ((d + L) / v) written so that d == 0 gives exactly N v.
    return factor * v[:, None] * (L[None, :] / (d + L[None, :]))


@dataclass(frozen=True, eq=False)
class EfficiencyInputs:
    """Lengths, distances and entry points of robots versus perimeters (:func:`efficiency_inputs`).

    Attributes
    ----------
    perimeter_ids : tuple of str
    lengths : ndarray, shape (P,)
    distances : ndarray, shape (R, P)
    entry_points : ndarray, shape (R, P, 2)
        Closest point of each perimeter to each robot (the entry point of Eq. 3.6).
    entry_params : ndarray, shape (R, P)
        Curve parameter of each entry point.
    """

    perimeter_ids: tuple[str, ...]
    lengths: NDArray[np.float64]
    distances: NDArray[np.float64]
    entry_points: NDArray[np.float64]
    entry_params: NDArray[np.float64]


def check_positions(positions: ArrayLike) -> NDArray[np.float64]:
    """Robot positions as an ``(R, 2)`` float array (poses ``(R, 3)`` are cut to x, y)."""
    x = np.asarray(positions, dtype=float)
    if x.ndim == 1 and x.size == 0:
        x = x.reshape(0, 2)
    if x.ndim != 2 or x.shape[1] not in (2, 3):
        raise AllocationError(
            "robots", f"positions must have shape (R, 2) or (R, 3), got {x.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(x).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise AllocationError(f"robots[{i}]", f"pose must be finite, got {x[i].tolist()}")
    return np.ascontiguousarray(x[:, :2])


def check_perimeters(perimeters: Sequence[PerimeterLike]) -> tuple[str, ...]:
    """The perimeter names, checked to be unique strings."""
    names: list[str] = []
    for i, p in enumerate(perimeters):
        name = getattr(p, "name", None)
        if not isinstance(name, str):
            raise AllocationError(f"perimeters[{i}]", f"needs a str name, got {name!r}")
        names.append(name)
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise AllocationError(f"perimeter {name!r}", "appears twice")
        seen.add(name)
    return tuple(names)


def _all_splines(perimeters: Sequence[PerimeterLike]) -> bool:
    """Every perimeter is a :class:`perimctl.Perimeter` with one calculated-sample count.

    What a batched closest-point search takes (it starts from the calculated samples).
    """
    from ..perimeter import Perimeter

    splines: list[Any] = [p for p in perimeters if isinstance(p, Perimeter)]
    if len(splines) != len(perimeters):
        return False
    return len({p.n_calculated for p in splines}) == 1


def _batched_closest(batch: Any, slot: NDArray, q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Parameter, distance and point of the closest point of every query ``(slot, q)``.

    The algorithm of :meth:`perimctl.Perimeter.closest_point` (4 candidates, 8 Newton
    steps, stopping once converged) over a :class:`~perimctl.perimeter.fasteval.
    PerimeterBatch` (its compiled kernels, the ones the simulator uses).
    """
    u, dist = batch.closest_point(slot, q)
    return u, dist, batch.frames(slot, u)[0]


def efficiency_inputs(
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    *,
    length: Literal["polyline", "spline"] = "polyline",
    travel: TravelDistance | None = None,
) -> EfficiencyInputs:
    """Lengths and robot-to-entry-point distances for :func:`coverage_efficiency`.

    Parameters
    ----------
    positions : array_like, shape (R, 2) or (R, 3)
        Robot positions (or poses x, y, theta; the heading is ignored).
    perimeters : sequence of PerimeterLike
    length : {"polyline", "spline"}, optional
        ``"polyline"`` (default): Eq. 3.4 over the calculated samples *including the
        closing segment* (the printed sum stops at :math:`s_m` and would leave the
        curve open, erratum ``ALC-3.4``); ``"spline"``: the accurate arc length.
    travel : TravelDistance, optional
        The distances to the entry points (default: straight, Eq. 3.6).

    Returns
    -------
    EfficiencyInputs

    Examples
    --------
    >>> import numpy as np, perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle
    >>> c = AnalyticCircle("C", center=(0, 0), radius=1.0)
    >>> inp = pc.efficiency_inputs([[3.0, 0.0]], [c], length="spline")
    >>> round(float(inp.lengths[0]), 6), float(inp.distances[0, 0])
    (6.283185, 2.0)
    """
    return _efficiency_inputs(positions, perimeters, length=length, tables=None, travel=travel)


def _efficiency_inputs(
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    *,
    length: Literal["polyline", "spline"],
    tables: Any,
    travel: TravelDistance | None = None,
) -> EfficiencyInputs:
    """:func:`efficiency_inputs`; ``tables``: a ``SplineTables`` for one batched
    closest-point search (when every perimeter is a ``Perimeter``), or ``None``."""
    x = check_positions(positions)
    ids = check_perimeters(perimeters)
    if length not in ("polyline", "spline"):
        raise AllocationError("length", f"must be 'polyline' or 'spline', got {length!r}")
    attr = "polyline_length" if length == "polyline" else "length"
    L = _check_lengths([float(getattr(p, attr)) for p in perimeters], ids)
    R, P = x.shape[0], len(perimeters)
    d = np.zeros((R, P))
    pts = np.zeros((R, P, 2))
    par = np.zeros((R, P))
    if R and P and tables is not None and _all_splines(perimeters):
        batch = tables.batch(list(perimeters))
        slot = np.tile(batch.slot, R)  # row-major (robot, perimeter)
        u, dist, point = _batched_closest(batch, slot, np.repeat(x, P, axis=0))
        par[:] = u.reshape(R, P)
        d[:] = dist.reshape(R, P)
        pts[:] = point.reshape(R, P, 2)
    elif R:
        for j, p in enumerate(perimeters):  # loop over perimeters only; vectorised over robots
            cp = p.closest_point(x)
            d[:, j] = np.asarray(cp.distance, dtype=float).reshape(R)
            pts[:, j] = np.asarray(cp.point, dtype=float).reshape(R, 2)
            par[:, j] = np.asarray(cp.param, dtype=float).reshape(R)
    if travel is not None and R and P:
        d = _check_distances(np.asarray(travel(x, pts, list(perimeters)), dtype=float), P)
        if d.shape[0] != R:
            raise AllocationError("travel", f"returned {d.shape[0]} rows for {R} robots")
    return EfficiencyInputs(ids, L, d, pts, par)
