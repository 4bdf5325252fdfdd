"""navigation: unicycle robots, references, collision avoidance and the tracker (Sec. 3.3).

* :mod:`~perimctl.navigation.robot` -- robot parameters, saturation, exact unicycle steps;
* :mod:`~perimctl.navigation.reference` -- the reference point on a perimeter, its
  feed-forward, and carrying it across refits, merges and splits;
* :mod:`~perimctl.navigation.avoidance` -- Algorithm 6 and a proven clearance;
* :mod:`~perimctl.navigation.tracker` -- :func:`navigation_step`, the per-step entry point;
* :mod:`~perimctl.navigation.errata` -- what the thesis gets wrong here.

Examples
--------
>>> import perimctl as pc
>>> pc.RobotParams().v_max
0.5
"""

from . import avoidance, errata, reference, robot, tracker  # noqa: F401
from .avoidance import *  # noqa: F403
from .reference import *  # noqa: F403
from .robot import *  # noqa: F403
from .tracker import *  # noqa: F403

__all__ = [*robot.__all__, *reference.__all__, *avoidance.__all__, *tracker.__all__]
