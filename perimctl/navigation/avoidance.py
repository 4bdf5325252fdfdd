"""Collision avoidance between robots (Sec. 3.3.2-3.3.3, Algorithm 6) with a proven safety layer.

Three layers act, in this order, on the nominal commands of the tracker (which realise the
*attraction* to each robot's goal, the reference point or the entry point):

1. **Potential-field repulsion** (Sec. 3.3.3). Every pair closer than ``config.distance``
   (the thesis's ``d``/``delta``) repels with a bounded FIRAS-type magnitude (Khatib; Koren
   and Borenstein 1991)::

       |F_R| = repel_speed * clip((1/d_ij - 1/D) / (1/d_safe - 1/D), 0, 1)

   (m/s; ``D = config.distance``, ``d_safe = 2 radius + margin``), directed from the other
   robot and rotated by ``keep_right`` rad counter-clockwise so that two robots meeting
   head-on both veer to their right instead of stopping nose to nose (an exactly
   symmetric head-on meeting has no lateral force otherwise). The summed repulsion is
   expressed in the robot frame: its longitudinal part is added to ``v``, its lateral part
   times ``turn_gain`` to ``w``; with ``priority`` the nominal ``w`` fades out as the
   clearance is approached (the thesis's top-down priority of the layers, Sec. 3.3.2).
   Defaults were tuned so that head-on pairs and an 8-robot antipodal swap resolve
   (``tests/test_avoidance.py``).
2. **Algorithm 6's slowing rule.** For every pair closer than ``D`` (and, by default, only
   if the pair is closing), one robot is slowed to ``|v| <= slow_speed`` (MIN_SPEED) according
   to the resultant of attraction and repulsion, see :class:`AvoidanceConfig` (``yield_rule``,
   ``resultant``) and errata NAV-A6-RULE / NAV-A6-SUM.
3. **Safety layer** (not in the thesis; it is what makes the requirement "robots never come
   closer than twice their radius" hold). See :func:`avoid_collisions` for the proof.
4. **Right-hand rule** (not in the thesis): a robot the safety layer stopped turns right and
   creeps around what blocks it, and the safety layer runs again (``unblock``), so that no
   cluster stays deadlocked at the clearance.

Neighbours come from a grid of cells as wide as the pair radius (numpy sorts the cells), so
the cost is O(R log R + pairs), about linear in the number of robots at bounded density
(teams of at most 48 robots compare all pairs directly, which is cheaper). Both searches
give the same pairs in the same order, so the repulsions add up in the same order at any
team size.

Examples
--------
Two robots driving head-on at full speed, 0.6 m apart:

>>> import numpy as np
>>> import perimctl as pc
>>> poses = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, np.pi]])
>>> out = pc.avoid_collisions(poses, [0.5, 0.5], [0.0, 0.0], robot=pc.RobotParams(),
...                           config=pc.AvoidanceConfig(), dt=0.1)
>>> bool(out.slowed.sum() == 1), bool(np.all(out.w < 0))   # one yields, both veer right
(True, True)
>>> nxt = pc.unicycle_step(poses, out.v, out.w, 0.1)
>>> bool(np.hypot(*(nxt[0, :2] - nxt[1, :2])) >= 0.42)
True
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from .._kernels.avoidance import (
    AvoidParams,
    _avoid_core,
    avoid_params,
    neighbour_pairs,
    pair_radius,
)
from .._settings import setting
from ..errors import InputError
from ..registry import register
from .robot import RobotParams

__all__ = [
    "AvoidanceBase",
    "AvoidanceConfig",
    "AvoidanceResult",
    "CollisionAvoidance",
    "avoid_collisions",
    "min_interrobot_distance",
]


@runtime_checkable
class CollisionAvoidance(Protocol):
    """A collision-avoidance layer between the robots' nominal and final commands.

    Methods
    -------
    adjust(poses, commands, goals, parked, dt) -> (R, 2) array
        ``poses`` (R, 3) of the whole team, their saturated nominal ``commands`` (R, 2),
        ``goals`` (R, 2) (the reference or entry point each robot is attracted to; NaN rows:
        no goal), ``parked`` (R,) bool (idle robots that must stand still) and the step
        ``dt``. Returns the commands to hold during the step.

    The built-in layer is :class:`perimctl.AvoidanceConfig` (Algorithm 6 with the proven
    clearance layer of :func:`perimctl.avoid_collisions`), for unicycle teams. A layer with
    a state per run derives from :class:`AvoidanceBase`, which declares its ``reset``.
    """

    def adjust(
        self,
        poses: NDArray[np.float64],
        commands: NDArray[np.float64],
        goals: NDArray[np.float64],
        parked: NDArray[np.bool_],
        dt: float,
    ) -> NDArray[np.float64]: ...


class AvoidanceBase(ABC):
    """Base of the collision-avoidance layers: the whole interface a world uses.

    A subclass implements :meth:`adjust` (as :meth:`CollisionAvoidance.adjust`) and
    overrides :meth:`reset` when it keeps a state per run. :meth:`of` turns an object with
    only the protocol's ``adjust`` into one of these.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> class Keep(pc.AvoidanceBase):
    ...     def adjust(self, poses, commands, goals, parked, dt):
    ...         return commands
    >>> layer = pc.AvoidanceBase.of(Keep())
    >>> layer.reset(), layer.adjust(np.zeros((1, 3)), np.ones((1, 2)), np.zeros((1, 2)),
    ...                             np.zeros(1, bool), 0.05).tolist()
    (None, [[1.0, 1.0]])
    """

    def reset(self) -> None:  # noqa: B027
        """Forget the state of a previous run (called when a run starts). Default: none."""

    @abstractmethod
    def adjust(
        self,
        poses: NDArray[np.float64],
        commands: NDArray[np.float64],
        goals: NDArray[np.float64],
        parked: NDArray[np.bool_],
        dt: float,
    ) -> NDArray[np.float64]:
        """The commands to hold during the step (see :class:`CollisionAvoidance`)."""

    @staticmethod
    def of(part: Any) -> AvoidanceBase:
        """``part`` as an :class:`AvoidanceBase` (itself, or a protocol object).

        Raises
        ------
        InputError
            When ``part`` has no ``adjust`` method.
        """
        if isinstance(part, AvoidanceBase):
            return part
        if not isinstance(part, CollisionAvoidance):
            raise InputError(
                "avoidance", "must be an AvoidanceConfig, a CollisionAvoidance or None"
            )
        return _ProtocolAvoidance(part)


class _ProtocolAvoidance(AvoidanceBase):
    """A :class:`CollisionAvoidance` protocol object behind the declared default hooks."""

    def __init__(self, part: Any) -> None:
        self.part = part

    def adjust(
        self,
        poses: NDArray[np.float64],
        commands: NDArray[np.float64],
        goals: NDArray[np.float64],
        parked: NDArray[np.bool_],
        dt: float,
    ) -> NDArray[np.float64]:
        return self.part.adjust(poses, commands, goals, parked, dt)


@dataclass(frozen=True)
class PotentialKeys:
    """``[navigation.avoidance]`` keys of the potential field (``kind = "potential"``, the
    default): the fields of :class:`AvoidanceConfig`, which checks their values."""

    distance: float = setting(1.0, "range d of the repulsion", unit="m")
    repel_speed: float = setting(0.25, "shaping: repulsion speed", unit="m/s")
    turn_gain: float = setting(3.0, "shaping: turn gain")
    keep_right: float = setting(0.8, "shaping: keep-right bias")
    attraction_gain: float = setting(1.0, "shaping: attraction to the reference")
    slow_speed: float = setting(
        0.05, "MIN_SPEED of Algorithm 6 (> 0: a robot yielding at 0 can deadlock)", unit="m/s"
    )
    yield_rule: Literal["larger", "smaller"] = setting(
        "larger", "which robot of a close pair slows: larger resultant (Algorithm 6) or smaller"
    )
    resultant: Literal["vector", "scalar"] = setting(
        "vector", "forces added as vectors, or scalar as Algorithm 6 prints"
    )
    closing_only: bool = setting(True, "avoid only approaching pairs")
    margin: float = setting(
        0.02, "extra clearance above 2 radii kept by the safety layer", unit="m"
    )
    priority: bool = setting(True, "Algorithm 6 slowing of one robot of a close pair")
    safety: bool = setting(True, "the proven clearance layer")
    unblock: bool = setting(
        True, "right-hand rule: a robot the clearance layer stops turns right and creeps around"
    )


@register(
    "avoidance", "potential", keys=PotentialKeys,
    summary="the thesis's potential field (Algorithm 6) and a proven clearance layer",
)  # fmt: skip
@dataclass(frozen=True)
class AvoidanceConfig:
    """Tuning of the collision-avoidance module (Sec. 3.3.3, Algorithm 6).

    Parameters
    ----------
    distance : float
        Interaction distance ``d`` (Algorithm 6's ``delta``) in m: pairs closer than this
        repel and are subject to the slowing rule (default 1.0 m). Must exceed
        ``2 radius + margin`` (checked by :func:`avoid_collisions`).
    repel_speed : float
        Repulsive velocity (m/s) at the clearance distance; it falls to 0 at ``distance``.
        It is what separates a jammed cluster: clusters are shown to untangle for
        ``repel_speed`` in [0.05, 0.5] m/s with ``turn_gain`` in [0.5, 5] (any
        ``keep_right``, ``priority``, ``closing_only``, ``yield_rule``; property test in
        ``tests/test_deadlock.py``); with weaker shaping (0 disables the field) only the
        clearance layer and the right-hand rule act and a cluster can stay jammed.
    turn_gain : float
        rad/s of turn per m/s of lateral repulsion.
    keep_right : float
        Counter-clockwise rotation (rad, in ``[0, pi/2)``) of the repulsion that makes
        robots pass each other on the right (0 disables it).
    attraction_gain : float
        ``k_att`` in 1/s of the attraction ``F_A = k_att (goal - p)`` used in the resultant.
    slow_speed : float
        MIN_SPEED of Algorithm 6 (m/s, > 0): the yielding robot's ``|v|`` is limited to it.
        Zero is refused: a yielding robot would stand still, and one that yields to a
        neighbour waiting for it would never move again (a deadlock the right-hand rule
        cannot see, as the clearance layer did not stop it).
    yield_rule : {"larger", "smaller"}
        Which robot of a close pair slows: ``"larger"`` (default) is Algorithm 6 as printed
        (lines 7-11: ``R_j`` slows when ``R_i``'s resultant is smaller), i.e. the robot with
        the larger resultant -- the one farther from its goal, typically a robot in transit --
        yields, so a robot already tracking keeps its perimeter. ``"smaller"`` is the common
        paraphrase "the robot with the smaller resultant slows". See erratum NAV-A6-RULE.
    resultant : {"vector", "scalar"}
        ``"vector"`` (default): ``|F_A + sum F_R|`` (force vectors). ``"scalar"``: Algorithm 6
        lines 2-6 as printed, ``dist(p, goal) + dist(p_i, p_j)`` (erratum NAV-A6-SUM).
    closing_only : bool
        Apply the slowing rule only to pairs whose nominal motion closes their distance
        (``(p_i - p_j) . (v_i h_i - v_j h_j) < 0``; default True; the thesis slows every
        pair within ``delta``, which needlessly slows robots patrolling side by side).
    margin : float
        Extra clearance (m, >= 0) kept by the safety layer beyond ``2 radius``.
    priority : bool
        Top-down priority of the avoidance layer (Sec. 3.3.2): the nominal ``w`` is scaled
        by ``1 - level`` of the closest *closing* neighbour (``level`` rises from 0 at
        ``distance`` to 1 at the clearance), so that near the clearance the nominal steering
        does not cancel the avoidance turn and deadlock a head-on pair, while robots moving
        side by side or apart keep their nominal steering (default True).
    safety : bool
        Enable the safety layer (default True). Disabling it voids the guarantee; it exists
        to show that the potential field alone does not give one.
    unblock : bool
        Right-hand rule (default True; needs ``safety``): a robot whose requested speed
        the safety layer cut to almost nothing -- a neighbour or a parked robot stands in
        its way -- turns clockwise at ``w_max`` and creeps forward (``max(slow_speed,
        v_max / 10)``, again limited by the safety layer) instead, so it turns until the
        way ahead is free and passes the blocking robots on their right. Without it,
        repulsions that cancel in a cluster (likeliest with ``keep_right`` near pi/2,
        where the repulsion is almost tangential, or with ``repel_speed`` or
        ``turn_gain`` 0) and the faded nominal steering of ``priority`` can leave robots
        pressed together at the clearance for good (see ``tests/test_avoidance.py``).
        The guarantee is unaffected: the layer runs again on the new requests.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.AvoidanceConfig(distance=1.5).yield_rule
    'larger'
    >>> pc.AvoidanceConfig(yield_rule="bigger")
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: avoidance.yield_rule: must be 'larger' or 'smaller', got 'bigger'
    """

    distance: float = 1.0
    repel_speed: float = 0.25
    turn_gain: float = 3.0
    keep_right: float = 0.8
    attraction_gain: float = 1.0
    slow_speed: float = 0.05
    yield_rule: Literal["larger", "smaller"] = "larger"
    resultant: Literal["vector", "scalar"] = "vector"
    closing_only: bool = True
    margin: float = 0.02
    priority: bool = True
    safety: bool = True
    unblock: bool = True

    def __post_init__(self) -> None:
        def num(name: str, *, positive: bool) -> None:
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise InputError(f"avoidance.{name}", f"must be a number, got {value!r}") from None
            bad = value <= 0.0 if positive else value < 0.0
            if not math.isfinite(value) or bad:
                rel = "> 0" if positive else ">= 0"
                raise InputError(f"avoidance.{name}", f"must be a finite number {rel}, got {value}")
            object.__setattr__(self, name, value)

        num("distance", positive=True)
        # slow_speed > 0: a yielding robot at MIN_SPEED = 0 stands still, and a robot that
        # yields to a neighbour waiting for it never moves again (a deadlock)
        num("slow_speed", positive=True)
        for name in ("repel_speed", "turn_gain", "attraction_gain", "margin"):
            num(name, positive=False)
        num("keep_right", positive=False)
        if self.keep_right >= math.pi / 2:
            raise InputError("avoidance.keep_right", f"must be < pi/2, got {self.keep_right}")
        for name, allowed in (
            ("yield_rule", ("larger", "smaller")),
            ("resultant", ("vector", "scalar")),
        ):
            if getattr(self, name) not in allowed:
                raise InputError(
                    f"avoidance.{name}",
                    f"must be {allowed[0]!r} or {allowed[1]!r}, got {getattr(self, name)!r}",
                )

    def check_reach(self, robot: RobotParams) -> None:
        """Raise if the interaction distance does not exceed the clearance ``2 radius + margin``.

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.AvoidanceConfig(distance=0.4).check_reach(pc.RobotParams())
        Traceback (most recent call last):
        ...
        perimctl.errors.InputError: avoidance.distance: 0.4 m must exceed 2*radius + margin = 0.42 m
        """
        d_safe = robot.min_separation + self.margin
        if self.distance <= d_safe:
            raise InputError(
                "avoidance.distance",
                f"{self.distance} m must exceed 2*radius + margin = {d_safe} m",
            )


@dataclass(frozen=True)
class AvoidanceResult:
    """Commands after collision avoidance, plus what each layer did.

    Attributes
    ----------
    v, w : ndarray, shape (R,)
        Final commands (within the robot limits). The safety guarantee holds when they are
        integrated with :func:`unicycle_step` over the same ``dt``.
    repulsion : ndarray, shape (R, 2)
        Summed potential-field repulsion (m/s, world frame).
    resultant : ndarray, shape (R,)
        ``|F_A + sum F_R|`` per robot (m/s; with ``resultant="scalar"`` the per-pair scalar
        sums are compared instead and this holds ``|goal - p|``).
    slowed : ndarray of bool, shape (R,)
        Robots slowed by Algorithm 6's rule.
    limited : ndarray of bool, shape (R,)
        Robots whose ``v`` the safety layer reduced.
    pairs : ndarray of int, shape (P, 2)
        Neighbour pairs examined (``i < j``), within ``max(distance, 2 r + margin + 2 v_max dt)``.
    pair_distance : ndarray, shape (P,)
        Their current distances (m).
    violated : bool
        True if some pair was already closer than ``2 radius + margin`` on input (then the
        layer only forbids further approach of that pair; the guarantee needs a safe start).
    """

    v: NDArray[np.float64]
    w: NDArray[np.float64]
    repulsion: NDArray[np.float64]
    resultant: NDArray[np.float64]
    slowed: NDArray[np.bool_]
    limited: NDArray[np.bool_]
    pairs: NDArray[np.int64] = field(repr=False)
    pair_distance: NDArray[np.float64] = field(repr=False)
    violated: bool = False

    @property
    def min_distance(self) -> float:
        """Smallest current distance among the examined pairs (``inf`` if none)."""
        return float(self.pair_distance.min()) if self.pair_distance.size else math.inf


def min_interrobot_distance(positions: ArrayLike) -> float:
    """Smallest centre-to-centre distance in a team (``inf`` for fewer than two robots).

    Parameters
    ----------
    positions : array_like, shape (R, 2) or (R, 3)
        Positions (or poses; only the first two columns are used).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.min_interrobot_distance([[0, 0], [3, 4], [10, 0]])
    5.0
    """
    xy = np.asarray(positions, dtype=float)
    if xy.ndim != 2 or xy.shape[1] < 2:
        raise InputError("positions", f"must have shape (R, 2) or (R, 3), got {xy.shape}")
    if xy.shape[0] < 2:
        return math.inf
    dist, _ = cKDTree(xy[:, :2]).query(xy[:, :2], k=2)
    return float(dist[:, 1].min())


def avoid_collisions(
    poses: ArrayLike,
    v: ArrayLike,
    w: ArrayLike,
    *,
    goals: ArrayLike | None = None,
    parked: ArrayLike | None = None,
    robot: RobotParams,
    config: AvoidanceConfig,
    dt: float,
) -> AvoidanceResult:
    """Adjust nominal commands so robots avoid each other (Algorithm 6 + safety layer).

    Parameters
    ----------
    poses : array_like, shape (R, 3)
        Current poses.
    v, w : array_like, shape (R,)
        Nominal commands from the tracker (the attraction to the goal).
    goals : array_like, shape (R, 2), optional
        Each robot's goal point (reference point or entry point); a row of NaN means "no
        goal" (unassigned robot: zero attraction). None: no robot has a goal.
    parked : array_like of bool, shape (R,), optional
        Robots that must stand still (unassigned robots): their commands are forced to
        ``v = w = 0`` and the others avoid them (the whole gap of a pair then goes to the
        moving robot).
    robot : RobotParams
        Limits and radius.
    config : AvoidanceConfig
        Tuning.
    dt : float
        The step (s) over which the commands will be held and integrated exactly.

    Returns
    -------
    AvoidanceResult

    Notes
    -----
    **Safety guarantee.** Let ``d_safe = 2 radius + margin`` and suppose every pair starts at
    ``d_ij >= d_safe``. Over a step, robot ``k`` integrated exactly (:func:`unicycle_step`)
    with constant ``(v_k, w_k)`` moves by ``Delta_k = v_k c_k`` with the known vector
    ``c_k = dt sinc(w_k dt/2) (cos(theta_k + w_k dt/2), sin(theta_k + w_k dt/2))``,
    ``|c_k| <= dt``: the displacement is *linear in* ``v_k`` once ``w_k`` is fixed. The layer
    keeps the final ``w`` and chooses ``v`` as follows.

    * Pairs farther than ``d_safe + 2 v_max dt``: ``|r'| >= d_ij - |Delta_i| - |Delta_j|
      >= d_ij - 2 v_max dt > d_safe`` by the triangle inequality, since ``|v_k| <= v_max``
      after saturation. They need nothing.
    * Closer pairs (all found by the neighbour search): with ``n = (p_i - p_j)/d_ij`` and
      ``r' = p_i' - p_j'``, Cauchy-Schwarz gives ``|r'| >= n . r' = d_ij + v_i (n . c_i)
      - v_j (n . c_j)``. The gap ``g_ij = d_ij - d_safe >= 0`` is split into budgets
      ``b_i + b_j = g_ij``, ``b >= 0`` (in proportion to the two robots' intended approach
      speeds, half each if neither approaches), and the layer imposes on each robot, for
      each close neighbour, ``v_k (m . c_k) >= -b_k`` with ``m`` the unit vector pointing
      from the neighbour to the robot (``m = n`` for ``i``, ``-n`` for ``j``). Adding the
      two constraints of a pair: ``n . r' >= d_ij - g_ij = d_safe``, hence ``|r'| >=
      d_safe``. By induction, no pair ever comes closer than ``d_safe > 2 radius``.

    Each constraint is a bound on ``v_k`` alone (an interval containing 0, as the budget
    is >= 0), so intersecting them over neighbours and clipping ``v_k`` into the interval
    is always feasible, never increases ``|v_k|`` (limits stay satisfied) and only
    restricts motion *towards* neighbours: moving apart or sideways stays free, so the layer
    does not freeze robots that touch the clearance. Pairs already below ``d_safe`` get a
    zero budget (no further approach) and set ``violated``. The guarantee is exact up to
    floating-point rounding, which ``margin`` absorbs.

    Examples
    --------
    A robot driving straight at a parked one stops at the clearance distance:

    >>> import numpy as np
    >>> import perimctl as pc
    >>> poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    >>> cfg = pc.AvoidanceConfig(repel_speed=0.0, slow_speed=0.5, keep_right=0.0)
    >>> out = pc.avoid_collisions(poses, [0.5, 0.0], [0.0, 0.0], robot=pc.RobotParams(),
    ...                           config=cfg, dt=1.0)
    >>> out.v.round(3), out.limited
    (array([0.08, 0.  ]), array([ True, False]))
    >>> pc.unicycle_step(poses, out.v, out.w, 1.0)[:, 0].round(3)   # gap 0.42 m = 2r + margin
    array([0.08, 0.5 ])
    """
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError("poses", f"must have shape (R, 3), got {p.shape}")
    n_rob = p.shape[0]
    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    if v.shape != (n_rob,) or w.shape != (n_rob,):
        raise InputError("commands", f"v and w must have shape ({n_rob},)")
    if not (np.isfinite(p).all() and np.isfinite(v).all() and np.isfinite(w).all()):
        raise InputError("poses/commands", "contain NaN or infinite values")
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise InputError("dt", f"must be a number, got {dt!r}") from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise InputError("dt", f"must be a finite number > 0, got {dt}")
    config.check_reach(robot)
    if goals is None:
        g = np.full((n_rob, 2), np.nan)
    else:
        g = np.asarray(goals, dtype=float)
        if g.shape != (n_rob, 2):
            raise InputError("goals", f"must have shape ({n_rob}, 2), got {g.shape}")
    if parked is None:
        still = np.zeros(n_rob, dtype=bool)
    else:
        still = np.asarray(parked, dtype=bool).reshape(-1)
        if still.shape != (n_rob,):
            raise InputError("parked", f"must have shape ({n_rob},), got {still.shape}")

    return _avoid_arrays(p, v, w, g, still, robot=robot, config=config, dt=dt)


def _avoid_arrays(
    p: NDArray,
    v: NDArray,
    w: NDArray,
    goals: NDArray,
    still: NDArray,
    *,
    robot: RobotParams,
    config: AvoidanceConfig,
    dt: float,
    params: AvoidParams | None = None,
) -> AvoidanceResult:
    """:func:`avoid_collisions` on validated arrays (neighbour search + :func:`_avoid_core`)."""
    n_rob = p.shape[0]
    p = np.ascontiguousarray(p, dtype=np.float64)
    pairs = neighbour_pairs(p[:, :2], pair_radius(robot, config, dt))
    out_v, out_w = np.empty(n_rob), np.empty(n_rob)
    repulsion = np.empty((n_rob, 2))
    resultant = np.empty(n_rob)
    slowed = np.empty(n_rob, dtype=np.bool_)
    limited = np.empty(n_rob, dtype=np.bool_)
    dist = np.empty(pairs.shape[0])
    violated = _avoid_core(
        p, np.ascontiguousarray(v, dtype=np.float64), np.ascontiguousarray(w, dtype=np.float64),
        np.ascontiguousarray(goals, dtype=np.float64), np.ascontiguousarray(still, dtype=np.bool_),
        pairs, dt, params or avoid_params(robot, config),
        out_v, out_w, repulsion, resultant, slowed, limited, dist,
    )  # fmt: skip
    return AvoidanceResult(
        v=out_v,
        w=out_w,
        repulsion=repulsion,
        resultant=resultant,
        slowed=slowed,
        limited=limited,
        pairs=pairs,
        pair_distance=dist,
        violated=bool(violated),
    )
