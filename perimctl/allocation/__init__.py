"""Task assignment: coverage efficiency, greedy and optimal allocation, reallocation
on merge and split, exit points and perimeter swapping (thesis Sec. 3.2, 3.3.5), and the
allocation policies the simulator asks (:mod:`perimctl.allocation.policy`).

The cores are pure functions over arrays (perimeter lengths ``(P,)``, robot to
entry-point distances ``(R, P)``); thin adapters take robot positions and
perimeter objects (:class:`PerimeterLike`).

Modules: :mod:`~perimctl.allocation.efficiency` (Eq. 3.3-3.7, the ``team`` option),
:mod:`~perimctl.allocation.greedy` (Algorithm 5), :mod:`~perimctl.allocation.optimal` (the
baseline), :mod:`~perimctl.allocation.assign` (from positions),
:mod:`~perimctl.allocation.reallocation` (merge and split),
:mod:`~perimctl.allocation.exit_table`, :mod:`~perimctl.allocation.visited` and
:mod:`~perimctl.allocation.swap` (Sec. 3.3.5), :mod:`~perimctl.allocation.policy` (what
the simulator asks), :mod:`~perimctl.allocation.patrol` (several perimeters per robot),
:mod:`~perimctl.allocation.sparse` (large teams) and :mod:`~perimctl.allocation.testing`
(a closed-form reference perimeter for examples and tests; not exported at package level).
"""

from . import (
    assign,
    efficiency,
    exit_table,
    greedy,
    optimal,
    patrol,
    policy,
    reallocation,
    swap,
    visited,
)
from .assign import *  # noqa: F403
from .efficiency import *  # noqa: F403
from .exit_table import *  # noqa: F403
from .greedy import *  # noqa: F403
from .optimal import *  # noqa: F403
from .patrol import *  # noqa: F403
from .policy import *  # noqa: F403
from .reallocation import *  # noqa: F403
from .swap import *  # noqa: F403
from .visited import *  # noqa: F403

__all__: list[str] = [
    *efficiency.__all__,
    *greedy.__all__,
    *optimal.__all__,
    *assign.__all__,
    *reallocation.__all__,
    *exit_table.__all__,
    *visited.__all__,
    *swap.__all__,
    *policy.__all__,
    *patrol.__all__,
]
