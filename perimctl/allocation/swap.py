"""The perimeter swap at exit points (thesis Sec. 3.3.5, Eq. 3.27).

At an exit point of its perimeter (:mod:`perimctl.allocation.exit_table`) a robot compares
:math:`C_e` of its own perimeter (unvisited length, :math:`t_t = 0`, :math:`N` = robots on
it, itself included; :mod:`perimctl.allocation.visited`) with :math:`C_e` of the perimeter
on the other side (:math:`t_t` = distance to the paired exit point / :math:`v_{max}`,
:math:`N` = robots there + 1, the team it would join) and swaps when the other is higher
(:func:`swap_decision` for one pair, :func:`decide_swap` for a robot at a knot).
With :math:`t_t = 0` the own value is :math:`f(N) v_{max}` whatever the unvisited length
(erratum ``ALC-3.27-MOOT``), so the decision is decided by the team sizes and by
:math:`L_o / (d + L_o)`; :func:`swap_ruled_out` tells from the team sizes alone when no
swap is possible. Only the per-robot share (``team="divide"``, thesis alias
``"shared"``, default here) reproduces Experiment 3, robots ending two per piece; the
printed Eq. 3.7 (``team="multiply"``, alias ``"printed"``, :math:`C_e \\propto N`) makes
every robot join the crowded piece (erratum ``ALC-3.7-N``).

:func:`decide_swap` scores only the candidates whose exact :math:`C_e` can be the best:
the others are bounded above with the control-polygon length of their B-spline
(:func:`perimctl._kernels.allocation.control_polygon_length`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.allocation import control_polygon_length
from ._cache import _AllocationCache
from .efficiency import (
    TEAM_ALIASES,
    AllocationError,
    PerimeterLike,
    Team,
    _team_factor,
    check_positions,
    coverage_efficiency,
)
from .exit_table import ExitPointTable, _samples
from .visited import VisitedSamples

__all__ = ["SwapDecision", "decide_swap", "swap_decision", "swap_ruled_out"]

Unvisited = Literal["reward", "everywhere"]
"""How Eq. 3.27's unvisited length enters the own coverage efficiency at an exit point."""


def _reward(unvisited: object) -> bool:
    if unvisited not in ("reward", "everywhere"):
        raise AllocationError("unvisited", f"must be 'reward' or 'everywhere', got {unvisited!r}")
    return unvisited == "reward"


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
    own_length: float | None = None,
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

    own_length : float, optional
        The whole length of the own perimeter. Given, Eq. 3.27 is read as replacing
        :math:`L` in the *reward* only: :math:`C_e = L_{unvisited} / E_{ct}` with
        :math:`E_{ct}` the time to circumnavigate the whole perimeter, so the own value
        is :math:`f(N) v_{max} L_{unvisited} / L` and falls as the robot covers its
        perimeter (``unvisited="reward"`` of :func:`decide_swap`). ``None``: the
        unvisited length replaces :math:`L` everywhere and cancels (erratum
        ``ALC-3.27-MOOT``).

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
    if own_length is not None:
        Lo = float(own_length)
        if not (np.isfinite(Lo) and Lo > 0):
            raise AllocationError("own_length", f"must be finite and > 0, got {own_length!r}")
        own = own * min(Lu, Lo) / Lo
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
    unvisited: Unvisited = "everywhere",
) -> SwapDecision | None:
    """Swap decision for a robot on ``visited.perimeter`` at knot ``visited.last`` (Sec. 3.3.5).

    Returns ``None`` when that knot is not an exit point of the robot's perimeter.
    With several pairs at that knot, the best other perimeter is considered (the
    highest :math:`C_e` of :func:`swap_decision`; the first such pair on a tie).

    A simulation run that takes many decisions on the same perimeter objects should ask
    an allocation policy (:meth:`perimctl.GreedyAllocation.decide_swap`): it memoises
    the per-perimeter quantities over the run and decides exactly as this function.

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
        Robots on each perimeter (this robot counted on its own; a perimeter absent
        from it has no robot, the own one counts as 1).
    v_max, team, rule : optional
        See :func:`swap_decision` and :meth:`VisitedSamples.unvisited_length`.
    unvisited : {"reward", "everywhere"}, optional
        How Eq. 3.27 enters the own :math:`C_e`: ``"everywhere"`` (default, as printed:
        Eq. 3.4 is rewritten, so :math:`L` changes in the coverage time too, where it
        cancels, erratum ``ALC-3.27-MOOT``) or ``"reward"`` (the numerator only: the own
        value falls as the robot covers its perimeter; erratum ``ALC-3.27-READING``).
        See ``own_length`` of :func:`swap_decision`.

    Returns
    -------
    SwapDecision or None
        :attr:`~SwapDecision.own_unvisited_length` is Eq. 3.27 of the own perimeter.

    Examples
    --------
    Three robots on the left piece of Experiment 3, one on the right one:

    >>> import perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle as C
    >>> L, R = C("L", (-1.2, 0), 1.0, n_knots=24), C("R", (1.6, 0), 1.5, n_knots=36)
    >>> t = pc.exit_points([L, R])
    >>> v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    >>> d = pc.decide_swap(v, L.samples[0], {"L": L, "R": R}, t, {"L": 3, "R": 1}, v_max=0.5)
    >>> d.swap, d.other_perimeter, d.entry_index
    (True, 'R', 18)
    """
    return _decide_swap(
        visited,
        position,
        perimeters,
        exits,
        counts,
        v_max=v_max,
        team=team,
        rule=rule,
        cache=None,
        unvisited=True,
        reward=_reward(unvisited),
    )


def _decide_swap(
    visited: VisitedSamples,
    position: ArrayLike,
    perimeters: Sequence[PerimeterLike] | Mapping[str, PerimeterLike],
    exits: ExitPointTable,
    counts: Mapping[str, int],
    *,
    v_max: float,
    team: Team,
    rule: Literal["arc", "printed"],
    cache: _AllocationCache | None,
    unvisited: bool,
    reward: bool = False,
) -> SwapDecision | None:
    """:func:`decide_swap` with its fast paths (what the policies and the public call run).

    ``cache``: the run's memo of per-perimeter-object quantities (the decisions are the
    same with or without it). ``unvisited=False``: Eq. 3.27 is not computed (on a
    perimeter object not seen before it costs two arc-length quadratures, about 4 ms at
    degree 20, and cannot change the decision, erratum ``ALC-3.27-MOOT``);
    :attr:`SwapDecision.own_unvisited_length` is then ``None``, every other field is the
    same.
    """
    by_id = exits._checked(perimeters, cache)
    own = visited.perimeter
    if own not in by_id:
        raise AllocationError(f"perimeter {own!r}", "is not among the current perimeters")
    here = exits.exits_at(own, visited.last) if visited.last >= 0 else ()
    if not here:
        return None
    x = check_positions(np.reshape(np.asarray(position, dtype=float), (1, -1)))[0]
    Lu: float | None
    if unvisited:
        Lu = lu = visited._unvisited_length(by_id[own], rule, cache)
        if not (np.isfinite(lu) and lu >= 0):
            raise AllocationError("own_unvisited_length", f"must be finite and >= 0, got {lu!r}")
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
    own_factor = 1.0
    if reward:  # Eq. 3.27 in the reward only: C_e(own) = f(N) v_max L_u / L
        if Lu is None:
            raise AllocationError("unvisited", "the reward reading needs the unvisited length")
        L_own = float(by_id[own].polyline_length)
        own_factor = min(Lu, L_own) / L_own
    ce = coverage_efficiency(
        [own_L, *(length[i] for i in sub)],
        np.concatenate(([0.0], dist[sub]))[None, :],
        [n_own - 1, *(n_other[i] for i in sub)],
        v_max=v_max,
        count_self=True,
        team=team,
    )[0]
    ce[0] *= own_factor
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
    return float(control_polygon_length(np.ascontiguousarray(c, dtype=np.float64), int(k)))


def _candidates_to_score(
    perimeters: Sequence[PerimeterLike],
    dist: NDArray[np.float64],
    n_other: Sequence[int],
    v_max: Any,
    team: Any,
    cache: _AllocationCache | None = None,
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
        entries = [cache.entry(p) for p in perimeters]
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
            cache.entry(perimeters[i])["polyline"] = L
        chosen.append(i)
        best = max(best, fac[i] * v * (L / (d[i] + L)))
    return sorted(chosen)
