"""Transit planners: how a robot travels to its perimeter's entry point (Sec. 3.3.2-3.3.3).

A :class:`TransitPlanner` is one part of the simulation loop (:class:`perimctl.World`):
every step it gives the commands of the robots in transit, which drive to their *entry
point* (the closest point of their assigned perimeter, Sec. 3.1.3.1). The thesis's robots
drive straight at it (:class:`StraightLineTransit`, the reference implementation); a planner
that keeps clear of the hazard regions sees every current perimeter.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> plan = pc.StraightLineTransit(speed=0.5, heading_gain=1.5)
>>> poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, np.pi]])
>>> goals = np.array([[3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])    # entry point x, y, tangent
>>> plan.command(poses, goals, dt=0.05, perimeters=()).round(3).tolist()
[[0.5, 0.0], [0.0, -4.712]]
>>> isinstance(plan, pc.TransitPlanner)
True
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["StraightLineTransit", "TransitBase", "TransitPlanner"]


@runtime_checkable
class TransitPlanner(Protocol):
    """Commands of the robots driving to their entry points.

    Methods
    -------
    command(poses, goals, *, dt, perimeters) -> (k, 2) array
        ``poses`` are the ``(k, 3)`` poses of the ``k`` robots in transit, ``goals`` their
        ``(k, 3)`` entry points ``x, y`` with the perimeter's tangent direction there,
        ``dt`` the step (s) and ``perimeters`` every current perimeter (the hazard regions,
        :class:`perimctl.Perimeter`). Returns commands in the vehicle's input space; the
        vehicle saturates them. A robot switches to tracking once within ``d_in`` of its
        entry point (:class:`perimctl.TrackerConfig`). A planner that needs more (the
        rows' team indices, the vehicle's top speed, a region constraint, path lengths for
        the allocation, a reset per run) derives from :class:`TransitBase`, which declares
        them.
    """

    def command(
        self,
        poses: NDArray[np.float64],
        goals: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
    ) -> NDArray[np.float64]: ...


class TransitBase(ABC):
    """Base of the transit planners: the whole interface a world uses, with defaults.

    A subclass implements :meth:`command` and overrides the hooks it needs. :meth:`of`
    turns an object with only the :class:`TransitPlanner` protocol's ``command`` into one
    of these (with the default hooks).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> class Wait(pc.TransitBase):
    ...     def command(self, poses, goals, *, dt, perimeters, robots=None, v_max=0.5):
    ...         return np.zeros((len(poses), 2))
    >>> plan = pc.TransitBase.of(Wait())
    >>> plan.allocation_distances() is None
    True
    >>> plan.keep_out(np.zeros((1, 3)), np.ones((1, 2)), np.ones((1, 2)), dt=0.05,
    ...               perimeters=(), radius=0.2, robots=np.arange(1)).tolist()
    [[1.0, 1.0]]
    """

    # the hooks are declared no-ops on purpose (a planner overrides those it needs)
    def reset(self) -> None:  # noqa: B027
        """Forget the paths of a previous run (called when a run starts). Default: none."""

    @abstractmethod
    def command(
        self,
        poses: NDArray[np.float64],
        goals: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        robots: NDArray[np.int64],
        v_max: float,
    ) -> NDArray[np.float64]:
        """Commands of the rows in transit (before saturation).

        Parameters
        ----------
        poses, goals, dt, perimeters
            As :meth:`TransitPlanner.command`.
        robots : ndarray of int, shape (k,)
            The team indices of the rows.
        v_max : float
            The vehicle's top speed (m/s).
        """

    def keep_out(
        self,
        poses: NDArray[np.float64],
        planned: NDArray[np.float64],
        adjusted: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        radius: float,
        robots: NDArray[np.int64],
    ) -> NDArray[np.float64]:
        """The region constraint of the safety layer, after collision avoidance.

        ``planned`` are the rows' commands before avoidance, ``adjusted`` after it;
        returns the commands to execute (e.g. a stop where avoidance would push a robot
        into a region). Default: ``adjusted`` unchanged.
        """
        return adjusted

    def allocation_distances(self) -> Callable[..., NDArray[np.float64]] | None:
        """Path lengths the allocation ranks the robots by, or None (straight lines).

        A planner whose paths bend around the regions returns its
        ``travel_distances(positions, entry_points, perimeters)``; the default allocation
        of a world then uses them (thesis Eq. 3.5-3.7 with path lengths). Default: None.
        """
        return None

    @staticmethod
    def of(part: Any) -> TransitBase:
        """``part`` as a :class:`TransitBase` (itself, or a :class:`TransitPlanner`
        protocol object behind the default hooks).

        Raises
        ------
        InputError
            When ``part`` has no ``command`` method.
        """
        if isinstance(part, TransitBase):
            return part
        if not (isinstance(part, TransitPlanner) and callable(part.command)):
            raise InputError(
                "transit", "must have a command(poses, goals, *, dt, perimeters) method"
            )
        return _ProtocolTransit(part)


class _ProtocolTransit(TransitBase):
    """A :class:`TransitPlanner` protocol object behind the declared default hooks."""

    def __init__(self, part: Any) -> None:
        self.part = part

    def command(
        self,
        poses: NDArray[np.float64],
        goals: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        robots: NDArray[np.int64],
        v_max: float,
    ) -> NDArray[np.float64]:
        return self.part.command(poses, goals, dt=dt, perimeters=perimeters)


@dataclass(frozen=True)
class StraightLineTransit(TransitBase):
    """Go-to-goal along the straight line to the entry point (the thesis's transit).

    With the heading error ``alpha`` to the goal (wrapped to ``[-pi, pi)``):
    ``v = speed max(cos alpha, 0)`` (turn on the spot while facing away) and
    ``w = heading_gain alpha``.

    Parameters
    ----------
    speed : float or None
        Cruise speed (m/s); None: the vehicle's ``v_max``.
    heading_gain : float
        Steering gain (1/s).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.StraightLineTransit(heading_gain=0)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: transit.heading_gain: must be a finite number > 0, got 0
    """

    speed: float | None = None
    heading_gain: float = 1.5

    def __post_init__(self) -> None:
        for name in ("speed", "heading_gain"):
            value = getattr(self, name)
            if value is None:
                continue
            ok = isinstance(value, int | float) and math.isfinite(value) and value > 0
            if not ok:
                raise InputError(f"transit.{name}", f"must be a finite number > 0, got {value!r}")
            object.__setattr__(self, name, float(value))

    def command(
        self,
        poses: NDArray[np.float64],
        goals: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any] = (),
        robots: NDArray[np.int64] | None = None,
        v_max: float = 0.5,
    ) -> NDArray[np.float64]:
        """Go-to-goal commands ``(v, w)`` (``v_max`` is the cruise speed when ``speed`` is None)."""
        p = np.asarray(poses, dtype=float)
        g = np.asarray(goals, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise InputError("poses", f"must have shape (k, 3), got {p.shape}")
        if g.shape != p.shape:
            raise InputError("goals", f"must have shape {p.shape}, got {g.shape}")
        speed = v_max if self.speed is None else min(self.speed, v_max)
        # same operations as the compiled kernel (perimctl._kernels.navigation)
        heading = np.arctan2(g[:, 1] - p[:, 1], g[:, 0] - p[:, 0])
        alpha = (heading - p[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
        return np.column_stack([speed * np.maximum(np.cos(alpha), 0.0), self.heading_gain * alpha])
