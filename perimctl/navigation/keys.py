"""The scenario parts of the navigation package that its classes do not register themselves.

The vehicle models (:mod:`perimctl.navigation.vehicle`) and the potential field
(:class:`perimctl.AvoidanceConfig`) are registered where they are defined. The parts here
are built from their scenario keys by a small factory, because their classes take other
arguments than a file's keys (a gain schedule, a guiding-field configuration, a clearance
made of two keys) or live in modules that do not import the registry:

* the tracking laws of ``[controller] law``: ``"thesis"``, ``"tangent_ff"``, ``"gvf"``;
* the transit planners of ``[navigation] transit``: ``"straight"``, ``"hazard_aware"``
  (whose keys are the ``[navigation.planner]`` table);
* the CBF safety filter of ``[navigation.avoidance] kind = "cbf"``.

Each factory builds what the scenario reader built before the parts had a registry, with
the same arguments. See :mod:`perimctl.registry` for how parts are named and built.

Examples
--------
>>> import perimctl as pc
>>> law = pc.REGISTRY.get("controller", "tangent_ff")
>>> ctrl = law.build(law.keys(boundary_smoothing=0.25), {"nonlinear": False})
>>> type(ctrl).__name__, ctrl.estimator.smoothing
('BoundaryFeedforwardController', 0.25)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

from .._settings import setting
from .._validate import MAX_GAIN, MAX_LENGTH, MAX_TIME
from ..registry import register
from .cbf import CBFConfig

if TYPE_CHECKING:
    from ..control import GainSchedule
    from .controller import TangentLinearController
    from .moving import BoundaryFeedforwardController, GuidingFieldController
    from .planning import HazardAwareTransit

__all__ = [
    "CBFKeys",
    "FeedforwardKeys",
    "GuidingFieldKeys",
    "HazardAwareKeys",
    "boundary_feedforward",
    "guiding_field",
    "hazard_aware",
    "straight_line",
    "thesis_law",
]


# --------------------------------------------------------------------------- tracking laws


def _smoothing() -> Any:
    return setting(
        0.5, "time constant of the boundary-velocity filter", unit="s", ge=0, le=MAX_TIME
    )


@dataclass(frozen=True)
class FeedforwardKeys:
    """``[controller]`` keys of ``law = "tangent_ff"``."""

    boundary_smoothing: float = _smoothing()


@dataclass(frozen=True)
class GuidingFieldKeys:
    """``[controller]`` keys of ``law = "gvf"``."""

    boundary_smoothing: float = _smoothing()
    gvf_gain: float = setting(1.0, "guiding-field gain k", unit="1/m", gt=0, le=MAX_GAIN)
    gvf_heading_gain: float = setting(
        2.0, "heading gain of the guiding field's unicycle law", unit="1/s", gt=0, le=MAX_GAIN
    )
    gvf_sync_gain: float = setting(
        0.5, "speed gain keeping a robot beside its reference", unit="1/s", ge=0, le=MAX_GAIN
    )


@register(
    "controller", "thesis", context=("schedule", "nonlinear"),
    summary="the thesis's tangent-linearisation law (Eq. 3.13-3.15; navigation.nonlinear: "
    "De Luca's variant)",
)  # fmt: skip
def thesis_law(
    *, schedule: GainSchedule | None = None, nonlinear: bool = False
) -> TangentLinearController:
    """:class:`perimctl.TangentLinearController` (:class:`perimctl.DeLucaController` with
    ``nonlinear``) of the gain ``schedule`` (None: the default one)."""
    from ..control import GainSchedule
    from .controller import DeLucaController, TangentLinearController

    law = DeLucaController if nonlinear else TangentLinearController
    return law(GainSchedule() if schedule is None else schedule)


@register(
    "controller", "tangent_ff", keys=FeedforwardKeys, context=("schedule", "nonlinear"),
    summary="the thesis's law plus the boundary's own motion fed forward (unicycle teams)",
)  # fmt: skip
def boundary_feedforward(
    *,
    boundary_smoothing: float = 0.5,
    schedule: GainSchedule | None = None,
    nonlinear: bool = False,
) -> BoundaryFeedforwardController:
    """:class:`perimctl.BoundaryFeedforwardController` of the gain ``schedule``."""
    from .moving import BoundaryFeedforwardController

    return BoundaryFeedforwardController(
        schedule, nonlinear=nonlinear, smoothing=boundary_smoothing
    )


@register(
    "controller", "gvf", keys=GuidingFieldKeys, context=("v_max", "w_max"),
    summary="a singularity-free guiding vector field (unicycle teams)",
)  # fmt: skip
def guiding_field(
    *,
    boundary_smoothing: float = 0.5,
    gvf_gain: float = 1.0,
    gvf_heading_gain: float = 2.0,
    gvf_sync_gain: float = 0.5,
    v_max: float = 0.5,
    w_max: float = math.pi / 8,
) -> GuidingFieldController:
    """:class:`perimctl.GuidingFieldController` of a :class:`~perimctl.navigation.gvf.GVFConfig`
    of ``gvf_gain`` and ``gvf_heading_gain``."""
    from .gvf import GVFConfig
    from .moving import GuidingFieldController

    return GuidingFieldController(
        GVFConfig(gain=gvf_gain, heading_gain=gvf_heading_gain), sync_gain=gvf_sync_gain,
        smoothing=boundary_smoothing, v_max=v_max, w_max=w_max,
    )  # fmt: skip


# --------------------------------------------------------------------------- transit


@dataclass(frozen=True)
class HazardAwareKeys:
    """``[navigation.planner]``: the keys of ``transit = "hazard_aware"``
    (:class:`perimctl.HazardAwareTransit`).

    Attributes
    ----------
    margin : float
        Clearance kept from every other region beyond the robot radius, m.
    lookahead : float
        Pure-pursuit lookahead along the path, m.
    replan_distance : float
        A path is replanned when its entry point moved farther than this, m (and when a
        region moved onto what is left of it).
    recheck_interval : float
        How often the paths are checked against the moving regions, s.
    tolerance : float
        Simplification tolerance of the region outlines, m (below the clearance).
    """

    margin: float = setting(
        0.15, "clearance beyond robot.radius kept from every other region", unit="m", gt=0,
        le=MAX_LENGTH,
    )  # fmt: skip
    lookahead: float = setting(
        0.6, "pure-pursuit lookahead along the path", unit="m", gt=0, le=MAX_LENGTH
    )
    replan_distance: float = setting(
        0.3, "replan when the entry point moved farther (or a region crossed the path)",
        unit="m", gt=0, le=MAX_LENGTH,
    )  # fmt: skip
    recheck_interval: float = setting(
        1.0, "paths are checked against the moving regions this often (and at every event)",
        unit="s", gt=0, le=MAX_TIME,
    )  # fmt: skip
    tolerance: float = setting(
        0.05, "simplification tolerance of the region outlines", unit="m", gt=0,
        le=MAX_LENGTH, also="< robot.radius + margin",
    )  # fmt: skip


@register("transit", "straight", summary="straight at the entry point (the thesis)")
def straight_line() -> None:
    """None: the world's straight-line transit of its vehicle (for unicycles a
    :class:`perimctl.StraightLineTransit` of ``navigation.transit_speed`` and
    ``heading_gain``)."""
    return None


@register(
    "transit", "hazard_aware", keys=HazardAwareKeys,
    context=("radius", "speed", "heading_gain", "footprints", "avoidance_margin"),
    summary="shortest paths around the other regions (the allocation ranks the robots by "
    "the path length)",
)  # fmt: skip
def hazard_aware(
    *,
    margin: float = 0.15,
    lookahead: float = 0.6,
    replan_distance: float = 0.3,
    recheck_interval: float = 1.0,
    tolerance: float = 0.05,
    radius: float = 0.2,
    speed: float | None = None,
    heading_gain: float = 1.5,
    footprints: Sequence[float] | None = None,
    avoidance_margin: float | None = None,
) -> HazardAwareTransit:
    """A :class:`perimctl.HazardAwareTransit` keeping ``radius + margin`` from the regions.

    With ``footprints`` (a team of drones, cars or robots of their own footprints, whose
    collision avoidance only slows robots) and an ``avoidance_margin``, the clearance is at
    least room to pass a robot tracking a region
    (:meth:`perimctl.HazardAwareTransit.for_team`).
    """
    from .planning import HazardAwareTransit

    plan = HazardAwareTransit(
        clearance=radius + margin, lookahead=lookahead, replan_distance=replan_distance,
        recheck_interval=recheck_interval, tolerance=tolerance, speed=speed,
        heading_gain=heading_gain,
    )  # fmt: skip
    if footprints is None or avoidance_margin is None:
        return plan  # (the unicycles' avoidance steers round a tracker: unchanged)
    return plan.for_team(list(footprints), avoidance_margin)


# --------------------------------------------------------------------------- avoidance


@dataclass(frozen=True)
class CBFKeys:
    """``[navigation.avoidance]`` keys of ``kind = "cbf"`` (:class:`perimctl.CBFConfig`,
    which checks their values)."""

    gamma: float = setting(2.0, "class-K gain of dh/dt >= -gamma h (gamma dt <= 1)", unit="1/s")
    margin: float = setting(0.02, "clearance kept beyond two body radii", unit="m")
    lookahead: float = setting(0.1, "distance of the look-ahead point ahead of the axle", unit="m")
    distance: float | None = setting(
        None, "pairs farther apart get no row (default: where the bounds imply every row)",
        unit="m", shown="auto",
    )  # fmt: skip
    weights: tuple[float, float] = setting(
        (1.0, 0.1), "weights (v, w) of the change from the nominal commands", unit="s/m, s/rad"
    )
    solver: Literal["osqp"] = setting("osqp", "QP solver (through qpsolvers)")
    tighten: bool = setting(True, "add each step's second-order dip to its rows")


register(
    "avoidance", "cbf", keys=CBFKeys,
    summary="the control-barrier-function safety filter (unicycle teams)",
)(CBFConfig)  # fmt: skip
