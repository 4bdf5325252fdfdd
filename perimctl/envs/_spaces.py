"""The Gymnasium spaces of the environments (one robot's, or the whole team's)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces

from ._core import EnvCore


def spaces_of(core: EnvCore, *, single: bool) -> tuple[Callable[[], Any], Callable[[], Any]]:
    """Factories of the observation and the action space: of one robot (``single``) or of
    the team (a leading robot axis; task actions a ``MultiDiscrete``)."""
    D, K, R = core.obs_cfg.size, core.K, core.R
    lead = () if single else (R,)
    task = core.level == "task"

    def obs() -> spaces.Dict:
        d: dict[str, Any] = {
            "observation": spaces.Box(-np.inf, np.inf, (*lead, D), dtype=np.float32),
            "perimeter_mask": spaces.MultiBinary((*lead, K)),
        }
        if task:
            d["action_mask"] = spaces.MultiBinary((*lead, K + 1))
        return spaces.Dict(d)

    def act() -> Any:
        if task:
            return spaces.Discrete(K + 1) if single else spaces.MultiDiscrete([K + 1] * R)
        return spaces.Box(-1.0, 1.0, (*lead, 2), dtype=np.float32)

    return obs, act
