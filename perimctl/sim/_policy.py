"""Interim adapter: the thesis's allocation calls as an allocation-policy object.

(Replaced by :class:`perimctl.GreedyAllocation` / :class:`perimctl.OptimalAllocation` once
the allocation package provides them.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class _ThesisPolicy:
    strategy: str = "greedy"
    method: str = "rank"
    length: str = "polyline"
    team: str = "printed"
    swap_team: str = "shared"
    exit_swaps: bool = True
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def reset(self) -> None:
        from ..allocation import AllocationCache
        from ..perimeter.fasteval import SplineTables

        self._cache["alloc"] = AllocationCache()
        self._cache["tables"] = SplineTables()

    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        from ..allocation import allocate_robots

        return allocate_robots(
            positions, list(perimeters), v_max=v_max, robot_ids=robot_ids,
            strategy=self.strategy, method=self.method, length=self.length, team=self.team,
        )  # fmt: skip

    def reallocate(self, previous, positions, perimeters, events, *, v_max):
        from ..allocation import reallocate

        if "tables" not in self._cache:
            self.reset()
        return reallocate(
            previous, positions, list(perimeters), events, tables=self._cache["tables"],
            v_max=v_max, strategy=self.strategy, method=self.method, length=self.length,
        )  # fmt: skip

    def decide_swap(self, visited, position, perimeters, exits, counts, *, v_max) -> Any:
        from ..allocation import decide_swap, swap_ruled_out

        if not self.exit_swaps:
            return None
        if "alloc" not in self._cache:
            self.reset()
        name = visited.perimeter
        others = [counts.get(e.other(name), 0) for e in exits.exits_at(name, visited.last)]
        if swap_ruled_out(counts.get(name, 1), others, team=self.swap_team):
            return None
        return decide_swap(
            visited, np.asarray(position), perimeters, exits, counts, v_max=v_max,
            team=self.swap_team, cache=self._cache["alloc"], unvisited=False,
        )  # fmt: skip
