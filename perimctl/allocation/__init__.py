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

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import (  # noqa: F401
        _cache,
        assign,
        efficiency,
        exit_table,
        greedy,
        optimal,
        patrol,
        policy,
        reallocation,
        sparse,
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

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from .._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        (
            "_cache", "assign", "efficiency", "exit_table", "greedy", "optimal", "patrol",
            "policy", "reallocation", "sparse", "swap", "visited",
        ),
        (
            "efficiency", "greedy", "optimal", "assign", "reallocation", "exit_table", "visited",
            "swap", "policy", "patrol",
        ),
    )  # fmt: skip
