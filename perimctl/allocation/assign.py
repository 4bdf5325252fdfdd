"""Allocation from robot positions and perimeter objects (adapter over the array cores)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Literal

from numpy.typing import ArrayLike

from .efficiency import AllocationError, PerimeterLike, Team, TravelDistance, efficiency_inputs
from .greedy import Allocation, Method, PhaseTwo, greedy_allocation
from .optimal import optimal_allocation

__all__ = ["allocate_robots"]

Strategy = Literal["greedy", "optimal"]
"""How robots are assigned: the thesis's greedy rule or the optimal baseline."""


def allocate_robots(
    positions: ArrayLike,
    perimeters: Sequence[PerimeterLike],
    *,
    v_max: ArrayLike,
    robot_ids: Sequence[str] | None = None,
    strategy: Strategy = "greedy",
    method: Method = "rank",
    length: Literal["polyline", "spline"] = "polyline",
    team: Team = "multiply",
    count_self: bool = False,
    current: Sequence[str | None] | None = None,
    phase_two: PhaseTwo = "frozen",
    travel: TravelDistance | None = None,
) -> Allocation:
    """Assign robots at ``positions`` to ``perimeters`` (Sec. 3.2, Eq. 3.3-3.7, Alg. 5).

    Computes lengths (Eq. 3.4) and entry-point distances (Eq. 3.6) with
    :func:`perimctl.efficiency_inputs`, then runs :func:`perimctl.greedy_allocation`
    (``strategy="greedy"``) or :func:`perimctl.optimal_allocation`. The result carries
    the entry points, so ``allocation.target(robot)`` is where the robot should head.

    Parameters
    ----------
    positions : array_like, shape (R, 2) or (R, 3)
    perimeters : sequence of PerimeterLike
    v_max : float or array_like, shape (R,)
    robot_ids : sequence of str, optional
    strategy : {"greedy", "optimal"}, optional
        ``"greedy"`` (default): the thesis's greedy rule (:func:`perimctl.greedy_allocation`):
        every perimeter first gets one robot, then the remaining robots choose by
        :math:`C_e`. ``"optimal"``: the assignment with the highest summed :math:`C_e`
        under the same "every perimeter first" rule (:func:`perimctl.optimal_allocation`,
        a baseline to judge the greedy rule against).
    method : {"rank", "list"}, optional
        Greedy only. ``"rank"`` (default): the free robot-perimeter pair with the highest
        :math:`C_e` is served first (the text of Sec. 3.2.4). ``"list"``: the robots choose
        one after the other in list order (Algorithm 5 as printed).
    team, count_self, current, phase_two : optional
        See :func:`perimctl.greedy_allocation` (``current`` and ``phase_two`` are greedy
        only).
    length : {"polyline", "spline"}, optional
        See :func:`perimctl.efficiency_inputs`.
    travel : TravelDistance, optional
        Travel distances of :math:`t_t` (default: straight); see
        :func:`perimctl.efficiency_inputs`.

    Returns
    -------
    Allocation

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.allocation.testing import AnalyticCircle
    >>> big, small = AnalyticCircle("big", radius=3.0), AnalyticCircle("small", (8, 0), 1.0)
    >>> a = pc.allocate_robots([[0, 4], [0, 5], [7, 0]], [big, small], v_max=0.5)
    >>> a.assignment, a.target(2).round(6).tolist()
    (('big', 'big', 'small'), [7.0, 0.0])
    """
    inp = efficiency_inputs(positions, perimeters, length=length, travel=travel)
    common: dict[str, Any] = dict(
        v_max=v_max,
        robot_ids=robot_ids,
        perimeter_ids=inp.perimeter_ids,
        team=team,
        count_self=count_self,
    )
    if strategy == "greedy":
        alloc = greedy_allocation(
            inp.lengths, inp.distances, method=method, current=current,
            phase_two=phase_two, **common,
        )  # fmt: skip
    elif strategy == "optimal":
        alloc = optimal_allocation(inp.lengths, inp.distances, **common)
    else:
        raise AllocationError("strategy", f"must be 'greedy' or 'optimal', got {strategy!r}")
    return dataclasses.replace(alloc, entry_points=inp.entry_points)
