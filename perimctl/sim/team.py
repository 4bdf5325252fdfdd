"""The robot team of a simulation: start poses, names, colours, body size and vehicle model.

A team shares one vehicle model, or is *mixed* (:meth:`Team.mixed`): one model per robot
(:class:`perimctl.Fleet`) and one footprint radius per robot.

Examples
--------
>>> import perimctl as pc
>>> team = pc.Team([[5.0, 0.0, 3.14], [-5.0, 0.0, 0.0]], names=("red", "green"))
>>> team.names, team.colours, team.size
(('red', 'green'), ('C0', 'C1'), 2)
>>> team.vehicle
Unicycle(v_max=0.5, w_max=0.39269908169872414, saturation='scale', input_names=('v', 'w'))
>>> pc.Team([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
Traceback (most recent call last):
...
perimctl.errors.InputError: team.poses: robots robot0 and robot1 start 0.1 m apart, ...
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from ..errors import InputError
from ..navigation import Fleet, RobotParams, Unicycle, VehicleBase, VehicleModel

__all__ = ["Team"]


@dataclass(frozen=True)
class Team:
    """The robots of a :class:`perimctl.World`.

    Parameters
    ----------
    poses : array_like, shape (R, 3)
        Start poses ``(x, y, theta)`` (m, m, rad); robots start at least two radii apart.
    names : sequence of str, optional
        Unique robot names (default ``robot0``, ``robot1``, ...).
    colours : sequence of str, optional
        Matplotlib colours for the figures (default ``C0``, ``C1``, ...).
    radius : float
        Radius of the disc circumscribing a robot (m); collision avoidance keeps centres at
        least ``2 radius`` apart.
    fov_radius : float
        Field-of-view radius (m); its disc area is the split significance threshold lambda
        of Sec. 3.1.3.4 unless the perimeter set says otherwise.
    vehicle : VehicleModel
        Kinematics and limits, shared by the team (default :class:`perimctl.Unicycle` with
        the thesis's limits), or a :class:`perimctl.Fleet` of one model per robot.
    radii : sequence of float, optional
        Footprint radius of every robot (m; default ``radius`` for all). With radii,
        ``radius`` is their largest and start discs are checked pairwise (``r_i + r_j``).

    Raises
    ------
    InputError
        On bad shapes, non-finite poses, duplicate names or robots starting too close.
    """

    poses: NDArray[np.float64]
    names: tuple[str, ...] = ()
    colours: tuple[str, ...] = ()
    radius: float = 0.2
    fov_radius: float = 1.0
    vehicle: Any = field(default_factory=Unicycle)
    radii: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        p = np.array(self.poses, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
            raise InputError("team.poses", f"must have shape (R, 3) with R >= 1, got {p.shape}")
        if not np.isfinite(p).all():
            raise InputError("team.poses", "contain NaN or infinite values")
        p.setflags(write=False)
        object.__setattr__(self, "poses", p)
        n = p.shape[0]
        names = tuple(str(s) for s in self.names) or tuple(f"robot{i}" for i in range(n))
        colours = tuple(str(c) for c in self.colours) or tuple(f"C{i}" for i in range(n))
        for key, vals in (("names", names), ("colours", colours)):
            if len(vals) != n:
                raise InputError(
                    f"team.{key}", f"must have one entry per robot ({n}), got {len(vals)}"
                )
        if len(set(names)) != n:
            dup = sorted({s for s in names if names.count(s) > 1})
            raise InputError("team.names", f"duplicate names {dup}")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "colours", colours)
        if not isinstance(self.vehicle, VehicleModel):
            raise InputError(
                "team.vehicle",
                "must be a VehicleModel (input_names, v_max, saturate(), step())",
            )
        if self.radii:
            rr = tuple(RobotParams(radius=float(r)).radius for r in self.radii)
            if len(rr) != n:
                raise InputError(
                    "team.radii", f"must have one entry per robot ({n}), got {len(rr)}"
                )
            object.__setattr__(self, "radii", rr)
            object.__setattr__(self, "radius", max(rr))
        if isinstance(self.vehicle, Fleet) and len(self.vehicle.vehicles) != n:
            raise InputError(
                "team.vehicle", f"the fleet has {len(self.vehicle.vehicles)} models for {n} robots"
            )
        body = RobotParams(radius=self.radius, fov_radius=self.fov_radius)
        object.__setattr__(self, "radius", body.radius)
        object.__setattr__(self, "fov_radius", body.fov_radius)
        v_max = self.vehicle.v_max
        if not isinstance(v_max, int | float) or not math.isfinite(v_max) or v_max <= 0:
            raise InputError("team.vehicle.v_max", f"must be a finite number > 0, got {v_max!r}")
        if n > 1:
            sep = 2.0 * self.radius
            pairs = cKDTree(p[:, :2]).query_pairs(sep * (1.0 - 1e-12), output_type="ndarray")
            if len(pairs) and self.radii:  # own footprints: r_i + r_j
                ra = np.asarray(self.radii)
                dd = np.hypot(*(p[pairs[:, 0], :2] - p[pairs[:, 1], :2]).T)
                pairs = pairs[dd < (ra[pairs[:, 0]] + ra[pairs[:, 1]]) * (1.0 - 1e-12)]
            if len(pairs):
                i, j = sorted(int(k) for k in pairs[np.lexsort(pairs.T[::-1])][0])
                d = math.hypot(*(p[i, :2] - p[j, :2]))
                if self.radii:
                    sep = self.radii[i] + self.radii[j]
                raise InputError(
                    "team.poses",
                    f"robots {names[i]} and {names[j]} start {d:.3g} m apart, closer than "
                    f"2 radii ({sep:.3g} m)",
                )

    @classmethod
    def mixed(
        cls,
        poses: ArrayLike,
        vehicles: Sequence[Any],
        *,
        radii: Sequence[float] = (),
        names: Sequence[str] = (),
        colours: Sequence[str] = (),
        fov_radius: float = 1.0,
    ) -> Team:
        """A team with one vehicle model (and optionally one footprint) per robot.

        Examples
        --------
        >>> import perimctl as pc
        >>> t = pc.Team.mixed([[0, 0, 0], [2, 0, 0]], [pc.Drone(v_max=1.0), pc.Car()],
        ...                   radii=(0.3, 0.25))
        >>> t.kinds, t.speeds.tolist(), t.radius
        (('drone', 'car'), [1.0, 0.5], 0.3)
        """
        p = np.asarray(poses, dtype=float)
        rad = tuple(radii) or (0.2,) * len(p)
        return cls(p, names=tuple(names), colours=tuple(colours), radius=max(rad),
                   fov_radius=fov_radius, vehicle=Fleet(vehicles), radii=rad)  # fmt: skip

    @property
    def is_mixed(self) -> bool:
        """Whether the robots have their own vehicle models (a :class:`perimctl.Fleet`)."""
        return isinstance(self.vehicle, Fleet)

    @property
    def vehicles(self) -> tuple[Any, ...]:
        """The vehicle model of every robot (the fleet's, or the team's one model ``R`` times).

        Examples
        --------
        >>> import perimctl as pc
        >>> team = pc.Team([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
        ...                vehicle=pc.Fleet([pc.Unicycle(), pc.Drone()]))
        >>> [type(v).__name__ for v in team.vehicles]
        ['Unicycle', 'Drone']
        """
        if isinstance(self.vehicle, Fleet):
            return tuple(self.vehicle.vehicles)
        return (self.vehicle,) * self.size

    @property
    def kinds(self) -> tuple[str, ...]:
        """Vehicle model name of every robot."""
        if isinstance(self.vehicle, Fleet):
            return self.vehicle.kinds
        return (str(VehicleBase.of(self.vehicle).kind),) * self.size

    @property
    def speeds(self) -> NDArray[np.float64]:
        """``(R,)`` top speed of every robot."""
        if isinstance(self.vehicle, Fleet):
            return self.vehicle.speeds
        return np.full(self.size, self.v_max)

    @property
    def footprints(self) -> NDArray[np.float64]:
        """``(R,)`` footprint radius of every robot."""
        return (
            np.asarray(self.radii, dtype=float) if self.radii else np.full(self.size, self.radius)
        )

    def allocation_speeds(self) -> Any:
        """The ``v_max`` the allocation uses: one float, or every robot's own speed."""
        s = self.speeds
        return self.v_max if np.all(s == s[0]) else s

    def models(self) -> tuple[dict[str, Any], ...]:
        """Model name, input names, limits and footprint of every robot (for the run summary)."""
        fp, kinds = self.footprints, self.kinds
        out = []
        for i, v in enumerate(self.vehicles):
            lim = VehicleBase.of(v).limits()
            out.append({"model": kinds[i], "inputs": [str(n) for n in v.input_names],
                        "limits": dict(lim), "radius": float(fp[i])})  # fmt: skip
        return tuple(out)

    @property
    def size(self) -> int:
        """Number of robots ``R``."""
        return int(self.poses.shape[0])

    @property
    def v_max(self) -> float:
        """Top speed of the vehicle (m/s)."""
        return float(self.vehicle.v_max)

    def robot_params(self) -> RobotParams:
        """Limits and body of a unicycle team as the :class:`perimctl.RobotParams` record.

        Raises
        ------
        InputError
            If the vehicle is not a :class:`perimctl.Unicycle`.
        """
        if not isinstance(self.vehicle, Unicycle):
            raise InputError("team.vehicle", "RobotParams describe unicycle teams only")
        return self.vehicle.robot(radius=self.radius, fov_radius=self.fov_radius)

    @classmethod
    def from_robot(
        cls,
        poses: ArrayLike,
        robot: RobotParams,
        *,
        names: Sequence[str] = (),
        colours: Sequence[str] = (),
    ) -> Team:
        """A unicycle team with the limits and body of a :class:`perimctl.RobotParams`."""
        vehicle = Unicycle(v_max=robot.v_max, w_max=robot.w_max, saturation=robot.saturation)
        return cls(
            np.asarray(poses, dtype=float),
            names=tuple(names),
            colours=tuple(colours),
            radius=robot.radius,
            fov_radius=robot.fov_radius,
            vehicle=vehicle,
        )
