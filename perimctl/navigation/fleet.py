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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .controller import DeLucaController, DesignedController, TangentLinearController
from .transit import StraightLineTransit
from .vehicle import Car, Drone, Unicycle, VehicleModel, _commands

__all__ = [
    "CarTransit",
    "DroneTransit",
    "Fleet",
    "FleetController",
    "FleetTransit",
    "FootprintAvoidance",
    "fleet_parts",
]


class Fleet:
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

    def commit(self) -> None:
        """Make every model's states of the last step current."""
        for v, _ in self.groups:
            fn = getattr(v, "commit", None)
            if callable(fn):
                fn()

    def reset(self) -> None:
        """Reset every model's states (start of a run)."""
        for v, _ in self.groups:
            fn = getattr(v, "reset", None)
            if callable(fn):
                fn()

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


class FleetController:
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

    def command(
        self,
        poses: NDArray[np.float64],
        references: NDArray[np.float64],
        dt: float,
        *,
        robots: Any = None,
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


class FleetTransit:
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
                perimeters: Sequence[Any] = (),
                robots: Any = None) -> NDArray[np.float64]:  # fmt: skip
        """Commands of the robots in transit ``robots`` (team indices of the rows)."""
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


@dataclass(frozen=True)
class FootprintAvoidance:
    """Collision avoidance between robots of different footprints and kinds.

    Every pair keeps ``r_i + r_j + margin`` between centres (or, if already closer, does not
    get closer): over a step each robot is predicted to move straight with its commanded
    planar velocity (a drone's command, a ground robot's ``v`` along its heading); a pair
    whose prediction breaks the rule has both robots slowed by the largest common factor
    that keeps it (repeated until no pair breaks it, at worst both stop). Ground robots keep
    their turn command, so they can turn away.

    Parameters
    ----------
    radii : sequence of float
        Footprint radius of every robot (m).
    kinds : sequence of str
        ``"drone"`` (commands are ``(v_x, v_y)``) or a ground model (``(v, .)``) per robot.
    margin : float
        Extra clearance (m).
    """

    radii: tuple[float, ...]
    kinds: tuple[str, ...]
    margin: float = 0.05

    def _velocity(
        self, poses: NDArray[np.float64], cmd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        holo = np.array([k == "drone" for k in self.kinds])
        th = poses[:, 2]
        ground = np.column_stack([cmd[:, 0] * np.cos(th), cmd[:, 0] * np.sin(th)])
        return np.where(holo[:, None], cmd, ground)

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
        R = p.shape[0]
        vel = self._velocity(p, c)
        rad = np.asarray(self.radii, float)
        alpha = np.ones(R)
        reach = rad[:, None] + rad[None, :] + self.margin
        dp = p[None, :, :2] - p[:, None, :2]  # p_j - p_i
        d0 = np.hypot(dp[..., 0], dp[..., 1])
        speed = np.hypot(vel[:, 0], vel[:, 1])
        near = d0 < reach + (speed[:, None] + speed[None, :]) * dt
        ii, jj = np.nonzero(np.triu(near, 1))
        for _ in range(R + 1):
            changed = False
            for i, j in zip(ii.tolist(), jj.tolist(), strict=True):
                need = min(d0[i, j], reach[i, j]) - 1e-12
                rel = dp[i, j] + (alpha[j] * vel[j] - alpha[i] * vel[i]) * dt
                if float(np.hypot(rel[0], rel[1])) >= need:
                    continue
                lo, hi = 0.0, min(alpha[i], alpha[j])  # common factor of the pair: bisection
                dv = (vel[j] - vel[i]) * dt
                for _ in range(30):
                    mid = 0.5 * (lo + hi)
                    q = dp[i, j] + mid * dv
                    if float(np.hypot(q[0], q[1])) >= need:
                        lo = mid
                    else:
                        hi = mid
                alpha[i] = alpha[j] = lo
                changed = True
            if not changed:
                break
        holo = np.array([k == "drone" for k in self.kinds])
        c[holo] *= alpha[holo, None]
        c[~holo, 0] *= alpha[~holo]
        c[np.asarray(parked, bool)] = 0.0
        return c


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
    av = FootprintAvoidance(tuple(float(r) for r in radii), fleet.kinds, margin=margin)
    return ctrl, transit, (av if avoidance else None)
