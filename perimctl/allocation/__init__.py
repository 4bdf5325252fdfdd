"""Task assignment: coverage efficiency, greedy and optimal allocation, reallocation
on merge and split, exit points and perimeter swapping (thesis Sec. 3.2, 3.3.5).

The cores are pure functions over arrays (perimeter lengths ``(P,)``, robot to
entry-point distances ``(R, P)``); thin adapters take robot positions and
perimeter objects (:class:`PerimeterLike`).
"""

from . import assign, efficiency, exits, greedy, optimal, reallocation
from .assign import *  # noqa: F403
from .efficiency import *  # noqa: F403
from .exits import *  # noqa: F403
from .greedy import *  # noqa: F403
from .optimal import *  # noqa: F403
from .reallocation import *  # noqa: F403

__all__: list[str] = [
    *efficiency.__all__,
    *greedy.__all__,
    *optimal.__all__,
    *assign.__all__,
    *reallocation.__all__,
    *exits.__all__,
]
