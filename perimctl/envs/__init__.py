"""Learning-ready environments over the simulator: PettingZoo and Gymnasium.

* :mod:`~perimctl.envs.parallel` -- :class:`PerimeterParallelEnv`, a PettingZoo
  ``ParallelEnv`` with one agent per robot;
* :mod:`~perimctl.envs.single` -- :class:`PerimeterEnv`, a Gymnasium ``Env`` for one
  robot or the team centralised;
* :mod:`~perimctl.envs.observation` -- the fixed-size observations with masks;
* :mod:`~perimctl.envs.rewards` -- the rewards, from the run's own metrics by name;
* :mod:`~perimctl.envs.baselines` -- the thesis's and simple policies as env policies.

Both environments step one :class:`perimctl.World` built from a scenario, at the task
level (which perimeter each robot serves, at decision points) or the control level
(commands within the vehicle's limits, the safety layer still applied). They need the
``rl`` extra (gymnasium, pettingzoo), imported only when an environment is used.

Examples
--------
>>> from perimctl.envs import PerimeterParallelEnv, ScenarioPolicy, rollout
>>> env = PerimeterParallelEnv("exp3_split", level="task", duration=30.0)
>>> ret = rollout(env, ScenarioPolicy(), seed=0)
>>> ret.steps > 0, ret.t
(True, 30.0)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import baselines, observation, parallel, rewards, single  # noqa: F401
    from .baselines import *  # noqa: F403
    from .observation import *  # noqa: F403
    from .parallel import *  # noqa: F403
    from .rewards import *  # noqa: F403
    from .single import *  # noqa: F403

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from .._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        ("baselines", "observation", "parallel", "rewards", "single"),
        ("parallel", "single", "observation", "rewards", "baselines"),
    )  # fmt: skip
