"""Optimal assignment baseline for the greedy rule (compare with Sec. 3.2.4).

Maximises the same objective the greedy rule accumulates, the sum over robots of
the coverage efficiency each robot gets at the *slot* it takes on its perimeter
(slot :math:`k` = :math:`k` robots already there, so :math:`N` from
:func:`perimctl.team_size` of :math:`k`), under the same "every perimeter first"
rule: with :math:`R \\ge P` every perimeter gets a robot, with :math:`R < P` the
robots go to :math:`R` distinct perimeters. Solved with
:func:`scipy.optimize.linear_sum_assignment` over robots x perimeter slots:

* when the team factor does not grow with :math:`k` (``team="divide"``) one
  assignment over all slots is exact (slot 0 columns get a bonus that forces
  every perimeter first; lower slots are worth at least as much, so the optimum
  fills them contiguously);
* when it grows (``team="multiply"``, :math:`C_e \\propto N`) an unconstrained
  assignment would skip slots, so every split of the extra robots over the
  perimeters is solved exactly and the best kept (:math:`\\binom{R-1}{P-1}`
  assignments, capped by ``max_team_vectors``).
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations
from math import comb

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linear_sum_assignment

from .efficiency import (
    AllocationError,
    Team,
    _check_distances,
    _check_lengths,
    _check_v_max,
    _team_factor,
    canonical_team,
    coverage_efficiency,
)
from .greedy import Allocation, _ids, _make_allocation

__all__ = ["optimal_allocation"]


def _compositions(total: int, parts: int):
    """All tuples of ``parts`` non-negative ints summing to ``total`` (stars and bars)."""
    for bars in combinations(range(total + parts - 1), parts - 1):
        prev = -1
        out = []
        for b in (*bars, total + parts - 1):
            out.append(b - prev - 1)
            prev = b
        yield tuple(out)


def optimal_allocation(
    lengths: ArrayLike,
    distances: ArrayLike,
    *,
    v_max: ArrayLike,
    robot_ids: Sequence[str] | None = None,
    perimeter_ids: Sequence[str] | None = None,
    team: Team = "multiply",
    count_self: bool = False,
    max_team_vectors: int = 100_000,
) -> Allocation:
    """Assignment maximising the summed coverage efficiency, every perimeter first.

    Same inputs and result type as :func:`perimctl.greedy_allocation`; its
    :attr:`~perimctl.Allocation.objective` is never below the greedy one for the
    same ``team``/``count_self`` (the greedy result is a feasible point).

    Parameters
    ----------
    lengths : array_like, shape (P,)
    distances : array_like, shape (R, P)
    v_max : float or array_like, shape (R,)
    robot_ids, perimeter_ids : sequence of str, optional
    team, count_self : optional
        :math:`N` convention, see :func:`perimctl.coverage_efficiency`.
    max_team_vectors : int, optional
        Limit on the number of team-size splits enumerated when the team factor
        grows with :math:`N` (``team="multiply"``).

    Returns
    -------
    Allocation
        With ``strategy="optimal"``.

    Raises
    ------
    AllocationError
        Bad input, or more team-size splits than ``max_team_vectors``.

    Examples
    --------
    Algorithm 5's list order sends robot 0 to A and robot 1 9 m away; the optimum
    swaps them:

    >>> import perimctl as pc
    >>> L, d = [10.0, 10.0], [[1.0, 2.0], [0.0, 9.0]]
    >>> g = pc.greedy_allocation(L, d, v_max=1.0, method="list")
    >>> o = pc.optimal_allocation(L, d, v_max=1.0)
    >>> g.assignment, o.assignment, round(o.objective - g.objective, 4)
    (('P0', 'P1'), ('P1', 'P0'), 0.3979)
    """
    L = _check_lengths(lengths)
    d = _check_distances(distances, L.size)
    R, P = d.shape
    v = _check_v_max(v_max, R)
    rids = _ids(robot_ids, R, "R", "robot_ids")
    pids = _ids(perimeter_ids, P, "P", "perimeter_ids")
    team = canonical_team(team)
    ce1 = coverage_efficiency(L, d, v_max=v)
    base = v[:, None] * (L[None, :] / (d + L[None, :]))

    assigned = np.full(R, -1, dtype=np.int64)
    slot = np.full(R, -1, dtype=np.int64)
    utility = np.zeros(R)
    if R and P:
        if R <= P:
            rows, cols = linear_sum_assignment(ce1, maximize=True)
            assigned[rows], slot[rows] = cols, 0
        else:
            K = R - P + 1  # at most this many robots on one perimeter
            f = _team_factor(np.arange(K), team, count_self)
            if np.all(np.diff(f) <= 0):
                value = (base[:, :, None] * f[None, None, :]).reshape(R, P * K)
                bonus = 1.0 + 2.0 * R * float(value.max())
                value[:, ::K] += bonus  # column p*K + 0 is slot 0 of perimeter p
                rows, cols = linear_sum_assignment(value, maximize=True)
                assigned[rows], slot[rows] = cols // K, cols % K
            else:
                n_vec = comb(R - 1, P - 1)
                if n_vec > max_team_vectors:
                    raise AllocationError(
                        "max_team_vectors",
                        f"{R} robots over {P} perimeters need {n_vec} team-size splits "
                        f"(> {max_team_vectors}); raise it or use team='divide'",
                    )
                best = -np.inf
                for extra in _compositions(R - P, P):
                    col_p = np.repeat(np.arange(P), np.add(extra, 1))
                    col_k = np.concatenate([np.arange(e + 1) for e in extra])
                    value = base[:, col_p] * f[col_k][None, :]
                    rows, cols = linear_sum_assignment(value, maximize=True)
                    total = float(value[rows, cols].sum())
                    if total > best:
                        best = total
                        assigned[rows], slot[rows] = col_p[cols], col_k[cols]
            # compact slots per perimeter (ties in f can leave gaps); value unchanged
            for p in range(P):
                on = np.flatnonzero(assigned == p)
                on = on[np.argsort(slot[on], kind="stable")]
                slot[on] = np.arange(on.size)
        ok = assigned >= 0
        factor = _team_factor(np.maximum(slot, 0), team, count_self)
        utility[ok] = factor[ok] * base[np.flatnonzero(ok), assigned[ok]]
    return _make_allocation(rids, pids, assigned, slot, utility, ce1, "optimal", team, count_self)
