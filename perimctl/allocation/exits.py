"""Exit points, visited samples and perimeter swapping (thesis Sec. 3.3.5, Eq. 3.27).

The names of three modules in one place:

* :mod:`perimctl.allocation.exit_table` -- the exit-point table (:func:`exit_points`,
  :class:`ExitPoint`, :class:`ExitPointTable`, :func:`closest_sample_pair`,
  :func:`knot_index_at`, :func:`knot_segment_lengths`);
* :mod:`perimctl.allocation.visited` -- the visited samples (:class:`VisitedSamples`,
  :func:`unvisited_length`, Eq. 3.27);
* :mod:`perimctl.allocation.swap` -- the swap decision (:class:`SwapDecision`,
  :func:`swap_decision`, :func:`decide_swap`, :func:`swap_ruled_out`).

The per-run memo of the swap decisions is private; the allocation policies
(:mod:`perimctl.allocation.policy`) own one per run. ``AllocationCache`` remains
importable from here for callers of ``decide_swap``'s compatibility keywords.
"""

from __future__ import annotations

# (private names and the memo kept importable from their old home)
from .._kernels.allocation import control_polygon_length as _control_polygon_length  # noqa: F401
from ._cache import _AllocationCache  # noqa: F401
from ._cache import _AllocationCache as AllocationCache  # noqa: F401
from .exit_table import (
    ExitPoint,
    ExitPointTable,
    closest_sample_pair,
    exit_points,
    knot_index_at,
    knot_segment_lengths,
)
from .swap import (
    SwapDecision,
    _candidates_to_score,  # noqa: F401
    _decide_swap,  # noqa: F401
    _polyline_bound,  # noqa: F401
    decide_swap,
    swap_decision,
    swap_ruled_out,
)
from .visited import VisitedSamples, unvisited_length

__all__ = [
    "ExitPoint",
    "ExitPointTable",
    "SwapDecision",
    "VisitedSamples",
    "closest_sample_pair",
    "decide_swap",
    "exit_points",
    "knot_index_at",
    "knot_segment_lengths",
    "swap_decision",
    "swap_ruled_out",
    "unvisited_length",
]
