"""The patrol policies as scenario parts: ``[allocation] strategy = "patrol_sequence"``, ...

:class:`perimctl.PatrolAllocation` is one class with a ``plan``; a scenario names a plan
by its strategy (``"patrol_sequence"``, ``"patrol_tour"``, and ``"patrol"``, the same as
``"patrol_sequence"``). Their ``[allocation]`` keys are :class:`PatrolKeys`, whose keys
shared with the greedy policy are those of :class:`perimctl.allocation.policy.GreedyKeys`.
A scenario's ``team`` default is ``"shared"`` (= ``"divide"``), the greedy policy's, not
the class's ``"multiply"``: the factory :func:`patrol` passes the file's value.

Examples
--------
>>> import perimctl as pc
>>> part = pc.REGISTRY.get("allocation", "patrol_tour")
>>> policy = part.build(part.keys(lap_fraction=0.5))
>>> policy.plan, policy.lap_fraction, policy.team
('tour', 0.5, 'shared')
"""

from __future__ import annotations

from dataclasses import Field, dataclass, field, fields
from typing import TYPE_CHECKING, Any, Literal

from .._settings import setting
from .._validate import MAX_LAPS
from ..registry import register
from .policy import GreedyKeys

if TYPE_CHECKING:
    from .patrol import PatrolAllocation

__all__ = ["PatrolKeys", "patrol"]


def _like(cls: type, name: str) -> Any:
    """A new field declaring the key ``name`` of the keys class ``cls`` (same default and
    :class:`~perimctl.registry.KeyInfo`)."""
    f: Field[Any] = next(f for f in fields(cls) if f.name == name)
    return field(default=f.default, metadata=f.metadata)


@dataclass(frozen=True)
class PatrolKeys:
    """``[allocation]`` keys of the patrol strategies (:class:`perimctl.PatrolAllocation`)."""

    lap_fraction: float = setting(
        1.0, "fraction of a lap a robot covers before leaving for its next perimeter",
        gt=0, le=MAX_LAPS,
    )  # fmt: skip
    method: Literal["rank", "list"] = _like(GreedyKeys, "method")
    length: Literal["polyline", "spline"] = _like(GreedyKeys, "length")
    team: Literal["multiply", "divide", "printed", "shared"] = _like(GreedyKeys, "team")


def patrol(
    *,
    plan: Literal["sequence", "tour"] = "sequence",
    lap_fraction: float = 1.0,
    method: Literal["rank", "list"] = "rank",
    length: Literal["polyline", "spline"] = "polyline",
    team: Literal["multiply", "divide", "printed", "shared"] = "shared",
) -> PatrolAllocation:
    """A :class:`perimctl.PatrolAllocation` of ``plan`` with the scenario's keys."""
    from .patrol import PatrolAllocation

    return PatrolAllocation(
        plan=plan, lap_fraction=lap_fraction, method=method, length=length, team=team
    )


_VISITS = "visits several perimeters per robot"
register("allocation", "patrol_sequence", keys=PatrolKeys, preset={"plan": "sequence"},
         summary=f"the thesis's visiting sequence ({_VISITS})")(patrol)  # fmt: skip
register("allocation", "patrol_tour", keys=PatrolKeys, preset={"plan": "tour"},
         summary=f"one shortest tour, the robots spread along it ({_VISITS})")(patrol)  # fmt: skip
register("allocation", "patrol", keys=PatrolKeys, preset={"plan": "sequence"},
         summary="the same as patrol_sequence")(patrol)  # fmt: skip
