"""navigation: unicycle robots, references, collision avoidance and the tracker (Sec. 3.3).

Examples
--------
>>> import perimctl as pc
>>> pc.RobotParams().v_max
0.5
"""

from . import avoidance, robot
from .avoidance import *  # noqa: F403
from .robot import *  # noqa: F403

__all__ = [*robot.__all__, *avoidance.__all__]
