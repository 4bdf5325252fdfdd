"""Mixed teams: robots of different vehicle models in one :class:`perimctl.World`.

The thesis's perimeter representation and allocation do not depend on the vehicle
(Sec. 5.2); this module lets each robot have its own:

* :class:`Fleet` -- a :class:`VehicleModel` made of one model per robot (unicycle, drone,
  car, or any model with ``spec()``): saturation and motion dispatched per model;
* :class:`FleetController` -- each robot's tracking law: the thesis's controller for
  unicycles, the design pipeline's (:class:`perimctl.DesignedController`) for the others;
* :class:`FleetTransit` -- each robot's transit of its kind: a unicycle turns on the spot
  and drives straight (:class:`perimctl.StraightLineTransit`), a drone flies straight at the
  entry point, a car drives forward steering at it within its steering limits;
  :class:`HazardAwareFleetTransit` -- the same laws steering at the points of the
  hazard-aware planner's paths (:class:`perimctl.HazardAwareTransit`) instead;
* :class:`FootprintAvoidance` -- collision avoidance between robots of different
  footprints: every pair keeps the sum of its own radii plus a margin, by slowing both
  robots of a pair just enough over the step (a :class:`perimctl.CollisionAvoidance`).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> fleet = pc.Fleet([pc.Unicycle(), pc.Drone(v_max=0.8), pc.Car()])
>>> fleet.kinds, fleet.speeds.tolist()
(('unicycle', 'drone', 'car'), [0.5, 0.8, 0.5])
>>> fleet.saturate(np.array([[1.0, 1.0], [1.0, 1.0], [-1.0, 9.0]])).round(3).tolist()
[[0.393, 0.393], [0.566, 0.566], [0.0, 1.5]]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .avoidance import AvoidanceBase
from .controller import (
    ControllerBase,
    DeLucaController,
    DesignedController,
    TangentLinearController,
)
from .transit import StraightLineTransit, TransitBase
from .vehicle import (
    Car,
    Drone,
    StepReach,
    Unicycle,
    VehicleBase,
    VehicleModel,
    _commands,
    _Extra,
    _ground_reach,
)

__all__ = [
    "CarTransit",
    "DroneTransit",
    "Fleet",
    "FleetController",
    "FleetTransit",
    "FootprintAvoidance",
    "HazardAwareFleetTransit",
    "fleet_parts",
]


class Fleet(VehicleBase):
    """One vehicle model per robot (a mixed team's :class:`VehicleModel`).

    Robots given the *same* model object share it (one group; a model that keeps states per
    robot, such as :class:`perimctl.Car`, keeps them for its group in team order).

    Parameters
    ----------
    vehicles : sequence of VehicleModel
        One per robot, in team order.

    Attributes
    ----------
    input_names : tuple of str
        ``("u1", "u2")``: the meaning of a command row depends on the robot's model.
    v_max : float
        The fastest robot's top speed.
    """

    input_names: tuple[str, str] = ("u1", "u2")
    kind = "mixed"
    designed_parts = True  #: each robot gets the parts of its own model

    def __init__(self, vehicles: Sequence[Any]) -> None:
        vs = tuple(vehicles)
        if not vs:
            raise InputError("fleet.vehicles", "needs one vehicle per robot")
        for i, v in enumerate(vs):
            if isinstance(v, Fleet) or not isinstance(v, VehicleModel):
                raise InputError(f"fleet.vehicles[{i}]", "must be a VehicleModel")
        self.vehicles = vs
        groups: dict[int, list[int]] = {}
        for i, v in enumerate(vs):
            groups.setdefault(id(v), []).append(i)
        self.groups: tuple[tuple[Any, NDArray[np.int64]], ...] = tuple(
            (vs[idx[0]], np.array(idx, dtype=np.int64)) for idx in groups.values()
        )
        for v, idx in self.groups:  # a model with states per robot keeps its group's
            extra = getattr(v, "_extra", None)  # (asked first for a subset, it must know)
            if isinstance(extra, _Extra):
                extra.size = int(idx.size)
        self.v_max = float(max(float(v.v_max) for v in vs))

    @classmethod
    def uniform(cls, vehicle: Any, n: int) -> Fleet:
        """``n`` robots sharing one model (one group)."""
        return cls([vehicle] * int(n))

    @property
    def kinds(self) -> tuple[str, ...]:
        """Model name of every robot (``getattr(model, "kind", class name)``)."""
        return tuple(str(getattr(v, "kind", type(v).__name__)) for v in self.vehicles)

    @property
    def speeds(self) -> NDArray[np.float64]:
        """``(R,)`` top speed of every robot."""
        return np.array([float(v.v_max) for v in self.vehicles])

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each robot's commands within its own model's limits."""
        c = _commands(commands)
        out = np.empty_like(c)
        for v, idx in self.groups:
            out[idx] = np.asarray(v.saturate(c[idx]), dtype=float)
        return out

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]:
        """Each robot moved by its own model."""
        c = _commands(commands)
        p = np.asarray(poses, dtype=float)
        out = np.empty_like(p)
        for v, idx in self.groups:
            out[idx] = np.asarray(v.step(p[idx], c[idx], dt), dtype=float)
        return out

    def check_reach(self) -> None:
        """Raise unless every model declares ``step_reach`` (what collision avoidance needs).

        Raises
        ------
        InputError
            One line naming the first robot whose model cannot bound its motion.
        """
        for i, v in enumerate(self.vehicles):
            if not callable(getattr(v, "step_reach", None)):
                kind = getattr(v, "kind", type(v).__name__)
                raise InputError(
                    "avoidance",
                    f"robot {i} ({kind}): {type(v).__name__} has no step_reach(poses, commands, "
                    "dt), so the clearance layer cannot bound its motion over a step",
                )

    def step_reach(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> StepReach:
        """Each robot's reach over the next step from its model (:class:`StepReach`)."""
        self.check_reach()
        c = _commands(commands)
        p = np.asarray(poses, dtype=float)
        n = p.shape[0]
        parts = {f: np.zeros((n, 2)) for f in ("drift", "rate", "hold", "hold_rate", "coast")}
        scales = np.zeros((n, 2), dtype=bool)
        for v, idx in self.groups:
            r = v.step_reach(p[idx], c[idx], dt)
            for f, arr in parts.items():
                arr[idx] = np.asarray(getattr(r, f), dtype=float)
            scales[idx] = np.asarray(r.scales, dtype=bool)
        return StepReach(scales=scales, **parts)

    def commit(self) -> None:
        """Make every model's states of the last step current."""
        for v, _ in self.groups:
            VehicleBase.of(v).commit()

    def reset(self) -> None:
        """Reset every model's states (start of a run)."""
        for v, _ in self.groups:
            VehicleBase.of(v).reset()

    def split(
        self, robots: NDArray[np.int64]
    ) -> list[tuple[Any, NDArray[np.int64], NDArray[np.int64]]]:
        """``(model, rows of robots, local indices in the model's group)`` per group."""
        robots = np.asarray(robots, dtype=np.int64)
        out = []
        for v, idx in self.groups:
            pos = np.full(len(self.vehicles), -1, dtype=np.int64)
            pos[idx] = np.arange(idx.size)
            rows = np.flatnonzero(pos[robots] >= 0)
            if rows.size:
                out.append((v, rows, pos[robots[rows]]))
        return out


class FleetController(ControllerBase):
    """Each robot's tracking law: the thesis's for unicycles, the pipeline's for the others.

    Parameters
    ----------
    fleet : Fleet
    schedule : GainSchedule, optional
        Gains of the unicycles (default :class:`perimctl.GainSchedule`); its ``xi`` and
        ``wn`` are also the design parameters of the other models.
    nonlinear : bool
        De Luca's nonlinear law for the unicycles.
    """

    def __init__(self, fleet: Fleet, *, schedule: Any = None, nonlinear: bool = False) -> None:
        from ..control import GainSchedule

        sched = GainSchedule() if schedule is None else schedule
        self.fleet = fleet
        self.schedule = sched
        self.nonlinear = bool(nonlinear)
        self.parts: dict[int, Any] = {}
        designs: list[tuple[Any, Any]] = []  # equal models share one design
        for v, _ in fleet.groups:
            if isinstance(v, Unicycle):
                cls = DeLucaController if nonlinear else TangentLinearController
                self.parts[id(v)] = cls(sched)
                continue
            same = [d for m, d in designs if type(m) is type(v) and m == v]
            ctrl = DesignedController(v, xi=sched.xi, wn=sched.wn,
                                      design=same[0] if same else None)  # fmt: skip
            designs.append((v, ctrl.design))
            self.parts[id(v)] = ctrl

    def thesis_rows(self, schedule: Any, *, nonlinear: bool) -> NDArray[np.int64]:
        """The unicycles' rows when their law is the thesis's with ``schedule`` and
        ``nonlinear`` (the world's compiled navigation then computes them)."""
        if schedule != self.schedule or nonlinear != self.nonlinear:
            return np.zeros(0, dtype=np.int64)
        rows = [idx for v, idx in self.fleet.groups if isinstance(v, Unicycle)]
        return np.sort(np.concatenate(rows)) if rows else np.zeros(0, dtype=np.int64)

    def command(
        self,
        poses: NDArray[np.float64],
        references: NDArray[np.float64],
        dt: float,
        *,
        robots: Any = None,
        context: Any = None,
    ) -> NDArray[np.float64]:
        """Commands of the tracking robots ``robots`` (team indices of the rows)."""
        p = np.asarray(poses, dtype=float)
        r = np.asarray(references, dtype=float)
        rob = np.arange(p.shape[0]) if robots is None else np.asarray(robots, dtype=np.int64)
        out = np.zeros((p.shape[0], 2))
        for v, rows, local in self.fleet.split(rob):
            part = self.parts[id(v)]
            if isinstance(part, DesignedController):
                out[rows] = part.command(p[rows], r[rows], dt, robots=local)
            else:
                out[rows] = part.command(p[rows], r[rows], dt)
        return out


@dataclass(frozen=True)
class DroneTransit:
    """A drone's transit: straight at the entry point at ``speed``, slowing within ``1/gain`` m.

    ``v = min(speed, gain d) (goal - p) / d``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.DroneTransit(speed=0.5).command(np.zeros((1, 3)), np.array([[3.0, 4.0, 0.0]]),
    ...                                    dt=0.05, perimeters=()).tolist()
    [[0.3, 0.4]]
    """

    speed: float = 0.5
    gain: float = 1.0

    def command(self, poses: NDArray[np.float64], goals: NDArray[np.float64], *, dt: float,
                perimeters: Sequence[Any] = ()) -> NDArray[np.float64]:  # fmt: skip
        """Velocity commands ``(v_x, v_y)``."""
        p, g = np.asarray(poses, float), np.asarray(goals, float)
        d = g[:, :2] - p[:, :2]
        dist = np.hypot(d[:, 0], d[:, 1])
        speed = np.minimum(self.speed, self.gain * dist)
        return d * (speed / np.maximum(dist, 1e-12))[:, None]


@dataclass(frozen=True)
class CarTransit:
    """A car's transit: forward only, steering at the entry point (pure pursuit).

    The steering target is ``atan(2 L sin(alpha) / d)`` (the arc through the goal, clipped to
    the steering limit) with ``alpha`` the bearing of the goal; the steering rate drives the
    angle to it (``gain (target - delta)``, the car saturates it); the speed is ``speed``
    while facing the goal and 40 % of it while turning round (it cannot turn on the spot).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> car = pc.Car()
    >>> pc.CarTransit(car, speed=0.5).command(np.zeros((1, 3)), np.array([[3.0, 0.0, 0.0]]),
    ...                                       dt=0.05, perimeters=()).tolist()
    [[0.5, 0.0]]
    """

    car: Car
    speed: float = 0.5
    gain: float = 4.0

    def command(self, poses: NDArray[np.float64], goals: NDArray[np.float64], *, dt: float,
                perimeters: Sequence[Any] = (),
                robots: Any = None) -> NDArray[np.float64]:  # fmt: skip
        """Commands ``(v, sigma)``."""
        p, g = np.asarray(poses, float), np.asarray(goals, float)
        dx, dy = g[:, 0] - p[:, 0], g[:, 1] - p[:, 1]
        dist = np.hypot(dx, dy)
        alpha = (np.arctan2(dy, dx) - p[:, 2] + math.pi) % (2 * math.pi) - math.pi
        L, dmax = self.car.wheelbase, self.car.steer_max
        target = np.clip(np.arctan2(2.0 * L * np.sin(alpha), np.maximum(dist, 1e-9)), -dmax, dmax)
        target = np.where(np.abs(alpha) > math.pi / 2, np.sign(alpha) * dmax, target)
        delta = self.car.model_state(p, robots)[:, 3]
        v = self.speed * np.where(np.abs(alpha) < math.pi / 2, 0.4 + 0.6 * np.cos(alpha), 0.4)
        return np.column_stack([v, self.gain * (target - delta)])


class FleetTransit(TransitBase):
    """Each robot's transit of its kind (see the module docstring).

    Parameters
    ----------
    fleet : Fleet
    speed : float, optional
        Cruise speed (default: each robot's top speed; never above it).
    heading_gain : float
        The unicycles' steering gain (:class:`perimctl.StraightLineTransit`).
    """

    def __init__(self, fleet: Fleet, *, speed: float | None = None,
                 heading_gain: float = 1.5) -> None:  # fmt: skip
        self.fleet = fleet
        self.parts: dict[int, Any] = {}
        for v, _ in fleet.groups:
            sp = float(v.v_max) if speed is None else min(float(speed), float(v.v_max))
            if isinstance(v, Unicycle):
                self.parts[id(v)] = StraightLineTransit(speed=sp, heading_gain=heading_gain)
            elif isinstance(v, Drone):
                self.parts[id(v)] = DroneTransit(speed=sp)
            elif isinstance(v, Car):
                self.parts[id(v)] = CarTransit(v, speed=sp)
            else:
                raise InputError(
                    "transit", f"no built-in transit for {type(v).__name__}: give a transit planner"
                )

    def command(self, poses: NDArray[np.float64], goals: NDArray[np.float64], *, dt: float,
                perimeters: Sequence[Any] = (), robots: Any = None,
                v_max: float = 0.5) -> NDArray[np.float64]:  # fmt: skip
        """Commands of the robots in transit ``robots`` (team indices of the rows; each
        robot drives at its own model's speed, ``v_max`` is not used)."""
        p, g = np.asarray(poses, float), np.asarray(goals, float)
        rob = np.arange(p.shape[0]) if robots is None else np.asarray(robots, dtype=np.int64)
        out = np.zeros((p.shape[0], 2))
        for v, rows, local in self.fleet.split(rob):
            part = self.parts[id(v)]
            if isinstance(part, CarTransit):
                out[rows] = part.command(p[rows], g[rows], dt=dt, perimeters=perimeters,
                                         robots=local)  # fmt: skip
            elif isinstance(part, StraightLineTransit):
                out[rows] = part.command(p[rows], g[rows], dt=dt, perimeters=perimeters,
                                         v_max=float(v.v_max))  # fmt: skip
            else:
                out[rows] = part.command(p[rows], g[rows], dt=dt, perimeters=perimeters)
        return out


class HazardAwareFleetTransit(FleetTransit):
    """Hazard-aware transit for every built-in vehicle: each robot's law of its kind
    (:class:`FleetTransit`) steers at the pure-pursuit points of the planner's paths
    (:meth:`perimctl.HazardAwareTransit.aims`) instead of straight at the entry point.

    A unicycle's commands are the planner's own (:meth:`perimctl.HazardAwareTransit.command`);
    a drone flies at the point (slowing on its last ``1/gain`` m, :class:`DroneTransit`); a
    car steers at it (:class:`CarTransit`). The planner's reports, counts, path lengths for
    the allocation (:meth:`travel_distances`) and region constraint (:meth:`keep_out`) are
    the team's. A :class:`perimctl.World` of a non-unicycle team builds it around the
    scenario's ``navigation.transit = "hazard_aware"`` planner.

    Parameters
    ----------
    fleet : Fleet
    planner : HazardAwareTransit
        Plans the paths; its ``speed`` (None: each robot's top speed) and ``heading_gain``
        (the unicycles') are the followers'.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> fleet = pc.Fleet([pc.Drone(), pc.Car()])
    >>> plan = pc.HazardAwareFleetTransit(fleet, pc.HazardAwareTransit())
    >>> disc = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(0.0, 0.0)), name="D", degree=5)
    >>> goal = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(6.0, 0.0)), name="G", degree=5)
    >>> poses = np.array([[-3.0, 0.0, 0.0], [-3.0, 0.1, 0.0]])
    >>> entry = np.array([[5.0, 0.0, np.pi / 2], [5.0, 0.0, np.pi / 2]])
    >>> cmd = plan.command(poses, entry, dt=0.05, perimeters=[disc, goal], robots=np.arange(2))
    >>> bool(abs(cmd[0, 1]) > 0.1), plan.n_plans    # the drone veers round the disc
    (True, 2)
    """

    def __init__(self, fleet: Fleet, planner: Any) -> None:
        from .planning import HazardAwareTransit

        if not isinstance(planner, HazardAwareTransit):
            raise InputError("transit", "must be a HazardAwareTransit")
        super().__init__(fleet, speed=planner.speed, heading_gain=planner.heading_gain)
        self.planner = planner

    def reset(self) -> None:
        """Forget the planner's paths and reports (a :class:`perimctl.World` run starts)."""
        self.planner.reset()

    @property
    def reports(self) -> tuple[Any, ...]:
        """The planner's reports (:attr:`perimctl.HazardAwareTransit.reports`)."""
        return self.planner.reports

    @property
    def n_plans(self) -> int:
        """Paths planned since the last reset."""
        return self.planner.n_plans

    @property
    def n_kept_out(self) -> int:
        """Commands :meth:`keep_out` stopped since the last reset."""
        return self.planner.n_kept_out

    @property
    def n_kept_out_avoidance(self) -> int:
        """Of :attr:`n_kept_out`, the commands collision avoidance had changed."""
        return self.planner.n_kept_out_avoidance

    def travel_distances(self, positions: NDArray[np.float64], entry_points: NDArray[np.float64],
                         perimeters: Sequence[Any]) -> NDArray[np.float64]:  # fmt: skip
        """The planned path lengths (:meth:`perimctl.HazardAwareTransit.travel_distances`)."""
        return self.planner.travel_distances(positions, entry_points, perimeters)

    def allocation_distances(self) -> Any:
        """:meth:`travel_distances` (the planner's path lengths rank the robots)."""
        return self.travel_distances

    def command(self, poses: NDArray[np.float64], goals: NDArray[np.float64], *, dt: float,
                perimeters: Sequence[Any] = (), robots: Any = None,
                v_max: float = 0.5) -> NDArray[np.float64]:  # fmt: skip
        """Commands of the robots in transit ``robots``: their own laws towards the aims."""
        p, g = np.asarray(poses, float), np.asarray(goals, float)
        rob = np.arange(p.shape[0]) if robots is None else np.asarray(robots, dtype=np.int64)
        aims = self.planner.aims(p, g, dt=dt, perimeters=perimeters, robots=rob)
        return super().command(p, np.column_stack([aims, g[:, 2]]), dt=dt,
                               perimeters=perimeters, robots=rob)  # fmt: skip

    def keep_out(
        self,
        poses: NDArray[np.float64],
        planned: NDArray[np.float64],
        adjusted: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        radius: float,
        robots: NDArray[np.int64] | None = None,
    ) -> NDArray[np.float64]:
        """The region constraint (:meth:`perimctl.HazardAwareTransit.keep_out`) per kind.

        Over the step a unicycle and a car move ``v dt`` along the heading (the unicycle's
        midpoint heading), a drone ``(v_x, v_y) dt``; a stopped unicycle or car keeps its
        turn or steering rate, a stopped drone is commanded zero velocity (with a velocity
        lag it still coasts: the constraint then holds only within that drift).
        """
        out = np.array(adjusted, dtype=float)
        p = np.asarray(poses, dtype=float)
        if not len(p) or not perimeters:
            return out
        rob = np.arange(p.shape[0]) if robots is None else np.asarray(robots, dtype=np.int64)
        nxt = p[:, :2].copy()
        drone = np.zeros(len(p), dtype=bool)
        for v, rows, _ in self.fleet.split(rob):
            c = out[rows]
            if isinstance(v, Drone):
                drone[rows] = True
                nxt[rows] += c * dt
                continue
            th = p[rows, 2] + (0.5 * c[:, 1] * dt if isinstance(v, Unicycle) else 0.0)
            nxt[rows] += (c[:, 0] * dt)[:, None] * np.column_stack([np.cos(th), np.sin(th)])
        moving = np.flatnonzero(np.where(drone, np.hypot(out[:, 0], out[:, 1]), out[:, 0]) != 0.0)
        by_avoid = np.any(out != np.asarray(planned), axis=1)
        stop = self.planner.keep_out_stops(p, nxt[moving], moving, by_avoid,
                                           perimeters=perimeters, radius=radius, robots=rob)
        out[stop[drone[stop]]] = 0.0
        out[stop[~drone[stop]], 0] = 0.0
        return out


@dataclass(frozen=True)
class FootprintAvoidance(AvoidanceBase):
    """Collision avoidance between robots of different footprints, kinds and dynamics.

    Every pair keeps ``r_i + r_j + margin`` between centres (or, if already closer, does not
    get closer) at every step. Each robot's command is scaled by a factor ``alpha_k`` in
    ``[0, 1]`` (a drone's whole velocity, a ground robot's ``v``; ground robots keep their
    turn command, so they can turn away); a pair whose outcome breaks the rule has both
    robots slowed by the largest common factor that keeps it (bisection), repeated until
    no pair breaks it, at worst both stop.

    Parameters
    ----------
    radii : sequence of float
        Footprint radius of every robot (m).
    kinds : sequence of str
        Model name per robot (``fleet.kinds`` of a :class:`Fleet`).
    margin : float
        Extra clearance (m).
    vehicles : Fleet or sequence of VehicleModel, optional
        One model per robot, whose states (a drone's lagged velocity) bound its motion over
        the step; give it for a team with lagged drones. Every model must declare
        ``step_reach`` (:class:`perimctl.navigation.vehicle.StepReach`); one that does not is
        refused. Without models, ``kinds`` must be built-in names and every ``"drone"`` is
        taken to be lag-free.

    Notes
    -----
    **Clearance.** Each model gives its displacement over the step, from its current states,
    as ``Delta_k(alpha) = drift_k + alpha rate_k dt`` (:class:`StepReach`): for a unicycle
    or a car ``alpha v dt (cos theta, sin theta)``; for a drone without lag ``alpha c dt``;
    for a drone with velocity lag ``T`` and velocity state ``u_0``, ``T (1 - a) u_0 + alpha
    c (dt - T (1 - a))`` with ``a = exp(-dt / T)`` (the exact first-order response). The
    lagged drone keeps moving with the command at zero, so keeping the *positions* apart
    over one step is not enough: it may be too close to stop. The layer therefore keeps apart
    each robot's *coasting segment*, from its position ``p_k`` to ``p_k + T u_k`` (where it
    comes to rest with zero commands from then on: ``integral_0^inf u_k e^{-t/T} dt =
    T u_k``, a straight segment; a single point for a kinematic robot). With ``D(S_i, S_j)``
    the distance between the two segments and ``d = r_i + r_j + margin``, it requires after
    the step ``D(S_i', S_j') >= min(D(S_i, S_j), d)`` (with both segments points and no
    drift: the distance of the predicted positions, the rule of lag-free robots). This is
    always feasible: with ``alpha_i = alpha_j = 0`` each new segment lies on the old one
    (``p + T (1 - a) u_0`` to ``p + T u_0``), so ``D`` cannot shrink; the positions lie on
    their segments, so ``|p_i' - p_j'| >= D(S_i', S_j') >= d`` at every step from a start
    that satisfies it. Robots at rest start with point segments, so a drone's lag costs
    nothing until it moves. Pairs farther than ``d`` plus both robots' largest excursion
    (``|rate| dt + |drift| + |hold| + |hold_rate| + |coast|``) cannot break the rule and are
    not examined. The straight prediction of ground robots differs from their arc by at most
    ``|v| dt |w| dt / 2`` per step (see :meth:`perimctl.Unicycle.step_reach`).

    Examples
    --------
    A drone with a 0.3 s velocity lag flies at 0.5 m/s straight at a hovering one, 0.7 m
    away: even commanded to stop at once it would coast 0.15 m, so it is slowed now.

    >>> import numpy as np
    >>> import perimctl as pc
    >>> fleet = pc.Fleet([pc.Drone(lag=0.3), pc.Drone()])
    >>> for _ in range(40):  # up to speed
    ...     _ = fleet.step(np.zeros((2, 3)), np.array([[0.5, 0.0], [0.0, 0.0]]), 0.05)
    ...     fleet.commit()
    >>> av = pc.FootprintAvoidance((0.25, 0.25), fleet.kinds, margin=0.05, vehicles=fleet)
    >>> poses = np.array([[0.0, 0.0, 0.0], [0.7, 0.0, 0.0]])
    >>> out = av.adjust(poses, np.array([[0.5, 0.0], [0.0, 0.0]]), np.zeros((2, 2)),
    ...                 np.zeros(2, bool), 0.05)
    >>> bool(out[0, 0] < 0.5)
    True
    >>> pc.FootprintAvoidance((0.2,), ("boat",))
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: avoidance: robot 0 (boat): no vehicle model to bound its motion
    """

    radii: tuple[float, ...]
    kinds: tuple[str, ...]
    margin: float = 0.05
    vehicles: Any = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        vehicles = self.vehicles
        object.__setattr__(self, "kinds", tuple(str(k) for k in self.kinds))
        if vehicles is not None and not isinstance(vehicles, Fleet):
            vehicles = Fleet(vehicles)
        if vehicles is None:
            for i, k in enumerate(self.kinds):
                if k not in _BUILTIN_KINDS:
                    raise InputError(
                        "avoidance",
                        f"robot {i} ({k}): no vehicle model to bound its motion",
                    )
        else:
            if len(vehicles.vehicles) != len(self.radii):
                raise InputError(
                    "avoidance.vehicles",
                    f"{len(vehicles.vehicles)} models for {len(self.radii)} robots",
                )
            vehicles.check_reach()
        object.__setattr__(self, "vehicles", vehicles)

    def _reach(self, poses: NDArray[np.float64], cmd: NDArray[np.float64],
               dt: float) -> StepReach:  # fmt: skip
        if self.vehicles is not None:
            return self.vehicles.step_reach(poses, cmd, dt)
        r = _ground_reach(poses, cmd)  # kinds only: lag-free drones, kinematic ground robots
        holo = np.array([k == "drone" for k in self.kinds])
        rate = np.where(holo[:, None], cmd, r.rate)
        scales = r.scales | holo[:, None]
        return StepReach(r.drift, rate, r.hold, r.hold_rate, r.coast, scales)

    def adjust(
        self,
        poses: NDArray[np.float64],
        commands: NDArray[np.float64],
        goals: NDArray[np.float64],
        parked: NDArray[np.bool_],
        dt: float,
    ) -> NDArray[np.float64]:
        """The commands with the slowing factors applied (see the class)."""
        p = np.asarray(poses, float)
        c = np.array(commands, float)
        still = np.asarray(parked, bool)
        c[still] = 0.0
        R = p.shape[0]
        reach_k = self._reach(p, c, dt)
        vel = np.asarray(reach_k.rate, float)
        rad = np.asarray(self.radii, float)
        alpha = np.ones(R)
        reach = rad[:, None] + rad[None, :] + self.margin
        dp = p[None, :, :2] - p[:, None, :2]  # p_j - p_i
        d0 = np.hypot(dp[..., 0], dp[..., 1])
        speed = np.hypot(vel[:, 0], vel[:, 1])
        coasts = reach_k.coasts
        ext = np.zeros(R)  # the farthest a robot's coasting segment can be from it (m)
        for a in (reach_k.drift, reach_k.hold, reach_k.hold_rate, reach_k.coast):
            ext = ext + np.hypot(a[:, 0], a[:, 1])
        near = d0 < reach + (speed[:, None] + speed[None, :]) * dt + (ext[:, None] + ext[None, :])
        ii, jj = np.nonzero(np.triu(near, 1))
        pairs = list(zip(ii.tolist(), jj.tolist(), strict=True))
        need = {}
        for i, j in pairs:
            if coasts[i] or coasts[j]:
                gap = _segment_gap(p[i, :2], reach_k.coast[i], p[j, :2], reach_k.coast[j])
            else:
                gap = d0[i, j]
            need[i, j] = min(gap, reach[i, j]) - 1e-12

        def holds(i: int, j: int, a_i: float, a_j: float) -> bool:
            if not (coasts[i] or coasts[j]):
                rel = dp[i, j] + (a_j * vel[j] - a_i * vel[i]) * dt
                return float(np.hypot(rel[0], rel[1])) >= need[i, j]
            # coasting segments after the step, relative to p_i
            rel = dp[i, j] + (reach_k.drift[j] + a_j * vel[j] * dt) - (
                reach_k.drift[i] + a_i * vel[i] * dt)  # fmt: skip
            t_i = reach_k.hold[i] + a_i * reach_k.hold_rate[i]
            t_j = reach_k.hold[j] + a_j * reach_k.hold_rate[j]
            return _segment_gap(np.zeros(2), t_i, rel, t_j) >= need[i, j]

        for _ in range(R + 1):
            changed = False
            for i, j in pairs:
                if holds(i, j, alpha[i], alpha[j]):
                    continue
                lo, hi = 0.0, min(alpha[i], alpha[j])  # common factor of the pair: bisection
                dv = (vel[j] - vel[i]) * dt
                lagged = coasts[i] or coasts[j]
                for _ in range(30):
                    mid = 0.5 * (lo + hi)
                    if lagged:
                        ok = holds(i, j, mid, mid)
                    else:
                        q = dp[i, j] + mid * dv
                        ok = float(np.hypot(q[0], q[1])) >= need[i, j]
                    if ok:
                        lo = mid
                    else:
                        hi = mid
                alpha[i] = alpha[j] = lo
                changed = True
            if not changed:
                break
        # what the passes left (a robot slowed for one pair breaking another): stop both
        # robots of a pair that still breaks the rule; with both factors 0 a pair always
        # keeps it, so this ends within R rounds
        for _ in range(R + 1):
            bad = [(i, j) for i, j in pairs if not holds(i, j, alpha[i], alpha[j])]
            if not bad:
                break
            for i, j in bad:
                alpha[i] = alpha[j] = 0.0
        c = np.where(reach_k.scales, c * alpha[:, None], c)
        c[still] = 0.0
        return c


#: Model names :class:`FootprintAvoidance` can bound from the name alone.
_BUILTIN_KINDS = ("unicycle", "drone", "car")


def _segment_gap(a: NDArray[np.float64], ta: NDArray[np.float64], b: NDArray[np.float64],
                 tb: NDArray[np.float64]) -> float:  # fmt: skip
    """Distance between the plane segments ``a + s ta`` and ``b + t tb`` (``s, t`` in [0, 1]).

    Zero if they cross; otherwise the smallest distance of an end point to the other segment
    (in the plane, the closest points of two disjoint segments include an end point). A
    crossing is taken only when the two crossing points it names coincide: for nearly
    parallel segments on one line (two robots coasting head-on) the parameters ``s, t``
    are ratios of rounding errors and may fall in ``[0, 1]`` while the segments are apart.

    Examples
    --------
    >>> import numpy as np
    >>> from perimctl.navigation.fleet import _segment_gap
    >>> _segment_gap(np.zeros(2), np.array([1.0, 1.0]), np.array([1.0, 0.0]),
    ...              np.array([-1.0, 1.0]))  # an X: they cross
    0.0
    >>> a, ta = np.zeros(2), np.array([2.14e-4, 4.66e-4])  # head-on, 0.48 m apart
    >>> b, tb = np.array([0.20056, 0.43601]), np.array([-1.348e-4, -2.930e-4])
    >>> round(_segment_gap(a, ta, b, tb), 4)
    0.4791
    """
    ax, ay, tax, tay = float(a[0]), float(a[1]), float(ta[0]), float(ta[1])
    bx, by, tbx, tby = float(b[0]), float(b[1]), float(tb[0]), float(tb[1])
    den = tax * tby - tay * tbx
    if den != 0.0:
        ex, ey = bx - ax, by - ay
        s = (ex * tby - ey * tbx) / den
        t = (ex * tay - ey * tax) / den
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            gap = math.hypot(ax + s * tax - bx - t * tbx, ay + s * tay - by - t * tby)
            if gap <= 1e-9:
                return 0.0
    return min(
        _point_gap(ax, ay, bx, by, tbx, tby),
        _point_gap(ax + tax, ay + tay, bx, by, tbx, tby),
        _point_gap(bx, by, ax, ay, tax, tay),
        _point_gap(bx + tbx, by + tby, ax, ay, tax, tay),
    )


def _point_gap(px: float, py: float, ax: float, ay: float, tx: float, ty: float) -> float:
    """Distance of the point ``(px, py)`` to the segment ``a + s t``, ``s`` in [0, 1]."""
    ll = tx * tx + ty * ty
    s = 0.0 if ll == 0.0 else min(max(((px - ax) * tx + (py - ay) * ty) / ll, 0.0), 1.0)
    return math.hypot(px - ax - s * tx, py - ay - s * ty)


def fleet_parts(
    fleet: Fleet,
    *,
    radii: Sequence[float],
    schedule: Any = None,
    nonlinear: bool = False,
    transit_speed: float | None = None,
    heading_gain: float = 1.5,
    avoidance: bool = True,
    margin: float = 0.05,
) -> tuple[FleetController, FleetTransit, FootprintAvoidance | None]:
    """The default controller, transit and avoidance of a mixed team."""
    ctrl = FleetController(fleet, schedule=schedule, nonlinear=nonlinear)
    transit = FleetTransit(fleet, speed=transit_speed, heading_gain=heading_gain)
    av = FootprintAvoidance(
        tuple(float(r) for r in radii), fleet.kinds, margin=margin, vehicles=fleet
    )
    return ctrl, transit, (av if avoidance else None)
