"""Timing helper shared by the benchmark scripts of this folder (imported as a sibling
module: a script's own folder is on ``sys.path`` when it runs)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any


def best_of(fn: Callable[[], Any], repeats: int = 3, *, warm: bool = False) -> float:
    """The shortest wall time (s) of ``repeats`` calls of ``fn`` (``warm``: one untimed
    call first)."""
    if warm:
        fn()
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
