"""Tracking controllers: commands that drive a robot onto its moving reference (Sec. 3.3.4).

A :class:`Controller` is one part of the simulation loop (:class:`perimctl.World`): given
the poses of the robots that are tracking and their references (pose and feed-forward
velocities, Eq. 3.23-3.24), it returns their commands. Two reference implementations:

* :class:`TangentLinearController` -- the thesis's controller: the error dynamics
  linearised about the reference (Eq. 3.14-3.18) with pole-placement gains scheduled on
  ``(v_d, w_d)`` (Eq. 3.21-3.22, :class:`perimctl.GainSchedule`);
* :class:`DeLucaController` -- the nonlinear law of De Luca, Oriolo and Vendittelli with
  the same gains, for which the Lyapunov decrease of Eq. 3.26 holds;
* :class:`DesignedController` -- the law the design pipeline derives for any vehicle with a
  symbolic model (:func:`perimctl.control.design.design_tracking`): the drone's, the
  car's, or a user's own model.

:class:`ControllerBase` declares the whole interface a world uses, with defaults:
:meth:`~ControllerBase.reset` at the start of a run, :meth:`~ControllerBase.observe` after
every perimeter update, and a ``command`` that receives the rows' team indices
(``robots``) and a :class:`TrackingContext` (each row's perimeter and reference
parameter). Every built-in law derives from it; a law that reads the perimeters (the
boundary's motion, a guiding vector field on the curve, :mod:`perimctl.navigation.moving`)
overrides the hooks it needs. A user's object with only :meth:`Controller.command` works
too: :meth:`ControllerBase.of` gives it the default hooks (and calls its ``command``
with the three arguments of the protocol).

The simulator runs the thesis's two laws through its compiled kernel; any other law runs
as Python, once per step for the whole tracking subset of the team.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> ctrl = pc.TangentLinearController()
>>> poses = np.array([[2.1, 0.0, np.pi / 2]])
>>> ref = np.array([[2.0, 0.0, np.pi / 2, 0.3, 0.15]])    # x_d, y_d, theta_d, v_d, w_d
>>> ctrl.command(poses, ref, 0.05).round(4).tolist()
[[0.3, 0.4758]]
>>> isinstance(ctrl, pc.Controller)
True
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..control import GainSchedule, control_law, tracking_error
from ..errors import InputError

if TYPE_CHECKING:
    from ..perimeter import Perimeter, PerimeterEvent

__all__ = [
    "Controller",
    "ControllerBase",
    "DeLucaController",
    "DesignedController",
    "PerimeterAwareController",
    "TangentLinearController",
    "TrackingContext",
]


@runtime_checkable
class Controller(Protocol):
    """Tracking law of the robots that follow their perimeter's reference.

    Methods
    -------
    command(poses, references, dt) -> (k, 2) array
        ``poses`` are the ``(k, 3)`` poses of the ``k`` tracking robots; ``references``
        their ``(k, 5)`` references ``x_d, y_d, theta_d, v_d, w_d`` (pose and feed-forward
        velocities of the reference point, Eq. 3.23-3.24); ``dt`` the step (s). Returns the
        commands in the vehicle's input space (:attr:`perimctl.VehicleModel.input_names`);
        the vehicle saturates them. A law that needs more (the rows' team indices, their
        perimeters, hooks at the start of a run and after perimeter updates) derives from
        :class:`ControllerBase`, which declares them.
    """

    def command(
        self, poses: NDArray[np.float64], references: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class TrackingContext:
    """What a :class:`ControllerBase` knows about its rows at a step.

    Attributes
    ----------
    t : float
        Time of the step (s).
    perimeters : Mapping[str, Perimeter]
        The perimeters at ``t`` by name.
    names : tuple of str
        The perimeter each row tracks (its robot's assignment).
    params : ndarray, shape (k,)
        Each row's reference parameter ``u`` in ``[0, 1)`` on its perimeter (the
        reference point of the ``references`` rows, advanced to ``t + dt``).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=40), name="A", degree=3)
    >>> ctx = pc.TrackingContext(0.0, {"A": per}, ("A",), np.array([0.25]))
    >>> ctx.perimeter(0).name
    'A'
    """

    t: float
    perimeters: Mapping[str, Perimeter]
    names: tuple[str, ...]
    params: NDArray[np.float64]

    def __post_init__(self) -> None:
        params = np.asarray(self.params, dtype=float).reshape(-1)
        if params.size != len(self.names):
            raise InputError(
                "context.params", f"has {params.size} rows for {len(self.names)} names"
            )
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "names", tuple(self.names))

    def perimeter(self, row: int) -> Perimeter:
        """The perimeter row ``row`` tracks."""
        return self.perimeters[self.names[row]]

    def groups(self) -> list[tuple[str, NDArray[np.int64]]]:
        """``(name, rows)`` of the rows of each tracked perimeter (first-seen order)."""
        order: dict[str, list[int]] = {}
        for i, name in enumerate(self.names):
            order.setdefault(name, []).append(i)
        return [(name, np.asarray(rows, dtype=np.int64)) for name, rows in order.items()]


class ControllerBase(ABC):
    """Base of the tracking laws: the whole interface a world uses, declared with defaults.

    A subclass implements :meth:`command` and overrides the hooks it needs; the world
    calls :meth:`reset` when a run starts, :meth:`observe` after every perimeter update,
    and :meth:`command` for the tracking rows at every step. :meth:`of` turns an object
    that has only the :class:`Controller` protocol's ``command(poses, references, dt)``
    into one of these (with the default hooks).

    Attributes
    ----------
    schedule : GainSchedule
        The gain schedule of the built-in parts (the nominal commands the world's
        compiled navigation computes beside the law; a subclass that uses the thesis's
        gains sets it to its own).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> class Stop(pc.ControllerBase):
    ...     def command(self, poses, references, dt, *, robots, context):
    ...         return np.zeros((len(poses), 2))
    >>> law = pc.ControllerBase.of(Stop())
    >>> law.reset(), law.command(np.zeros((2, 3)), np.zeros((2, 5)), 0.05, robots=np.arange(2),
    ...                          context=None).shape
    (None, (2, 2))
    """

    schedule: GainSchedule = GainSchedule()

    # the hooks are declared no-ops on purpose (a law overrides those it needs)
    def reset(self) -> None:  # noqa: B027
        """Forget the state of a previous run (called when a run starts). Default: none."""

    def observe(  # noqa: B027
        self, t: float, perimeters: Mapping[str, Perimeter], events: Sequence[PerimeterEvent]
    ) -> None:
        """See the perimeters after an update at time ``t``.

        Called once at the start of a run (no events) and after every update; ``events``
        are the merges and splits of that update. Default: nothing.
        """

    def thesis_rows(self, schedule: GainSchedule, *, nonlinear: bool) -> NDArray[np.int64]:
        """Team indices whose commands are the thesis's law with ``schedule`` on a unicycle.

        The world's compiled navigation computes the tangent-linear law (or De Luca's, with
        ``nonlinear``) for every robot; the rows a law names here take those commands and
        :meth:`command` is not asked for them (a mixed team's unicycles). Default: none.
        """
        return np.zeros(0, dtype=np.int64)

    @abstractmethod
    def command(
        self,
        poses: NDArray[np.float64],
        references: NDArray[np.float64],
        dt: float,
        *,
        robots: NDArray[np.int64],
        context: TrackingContext,
    ) -> NDArray[np.float64]:
        """Commands of the tracking rows (before saturation).

        Parameters
        ----------
        poses, references, dt
            As :meth:`Controller.command`.
        robots : ndarray of int, shape (k,)
            The team indices of the rows.
        context : TrackingContext
            Each row's perimeter and reference parameter.
        """

    @staticmethod
    def of(part: Any) -> ControllerBase:
        """``part`` as a :class:`ControllerBase` (itself, or an object with only the
        :class:`Controller` protocol behind the default hooks).

        Raises
        ------
        InputError
            When ``part`` has no ``command(poses, references, dt)`` method.
        """
        if isinstance(part, ControllerBase):
            return part
        if not (isinstance(part, Controller) and callable(part.command)):
            raise InputError("controller", "must have a command(poses, references, dt) method")
        return _ProtocolController(part)


class _ProtocolController(ControllerBase):
    """A :class:`Controller` protocol object behind the declared default hooks."""

    def __init__(self, part: Any) -> None:
        self.part = part

    def command(
        self,
        poses: NDArray[np.float64],
        references: NDArray[np.float64],
        dt: float,
        *,
        robots: NDArray[np.int64],
        context: TrackingContext,
    ) -> NDArray[np.float64]:
        return self.part.command(poses, references, dt)


#: The name this base had while only the perimeter-reading laws derived from it.
PerimeterAwareController = ControllerBase


def _check(poses: NDArray[np.float64], references: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    p = np.asarray(poses, dtype=float)
    r = np.asarray(references, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError("poses", f"must have shape (k, 3), got {p.shape}")
    if r.shape != (p.shape[0], 5):
        raise InputError("references", f"must have shape ({p.shape[0]}, 5), got {r.shape}")
    return p, r


@dataclass(frozen=True)
class TangentLinearController(ControllerBase):
    """The thesis's tangent-linearisation tracking controller (Eq. 3.13, 3.15, 3.21-3.22).

    ``v = v_d cos(e_theta) + k1 e_x``, ``w = w_d + k2 e_y + k3 e_theta`` with the error in
    the robot frame (Eq. 3.10) and the gains of :class:`perimctl.GainSchedule` at the
    reference's ``(v_d, w_d)``.

    Parameters
    ----------
    schedule : GainSchedule
        Pole placement (damping ``xi``, natural frequency ``wn``) and the floor on ``v_d``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> c = pc.TangentLinearController(pc.GainSchedule(xi=0.7, wn=1.0))
    >>> c.command(np.zeros((1, 3)), np.array([[0.0, 0.1, 0.0, 0.4, 0.0]]), 0.05).round(3)
    array([[0.4 , 0.25]])
    """

    schedule: GainSchedule = field(default_factory=GainSchedule)

    nonlinear = False  #: the linear law (class constant; see DeLucaController)

    def __post_init__(self) -> None:
        if not isinstance(self.schedule, GainSchedule):
            raise InputError("controller.schedule", "must be a GainSchedule")

    def command(
        self,
        poses: NDArray[np.float64],
        references: NDArray[np.float64],
        dt: float,
        *,
        robots: NDArray[np.int64] | None = None,
        context: TrackingContext | None = None,
    ) -> NDArray[np.float64]:
        """Commands ``(v, w)`` of the tracking robots (before saturation; the law needs
        neither the rows' team indices nor their context)."""
        p, r = _check(poses, references)
        err = tracking_error(p, r[:, :3])
        gains = self.schedule(r[:, 3], r[:, 4])
        v, w = control_law(err, r[:, 3], r[:, 4], gains, nonlinear=self.nonlinear)
        return np.column_stack([np.atleast_1d(v), np.atleast_1d(w)])


@dataclass(frozen=True)
class DeLucaController(TangentLinearController):
    """The nonlinear tracking law of De Luca, Oriolo and Vendittelli (Lyapunov Eq. 3.26).

    Same gains as :class:`TangentLinearController`; ``u2 = -k2 sinc(e_theta) e_y - k3
    e_theta`` instead of the linearised ``-k2 e_y - k3 e_theta``. It reduces to the linear
    law as ``e_theta -> 0``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> lin, nl = pc.TangentLinearController(), pc.DeLucaController()
    >>> ref = np.array([[0.0, 0.1, 0.5, 0.4, 0.0]])
    >>> bool(np.allclose(lin.command(np.zeros((1, 3)), ref, 0.05),
    ...                  nl.command(np.zeros((1, 3)), ref, 0.05)))
    False
    """

    nonlinear = True


class DesignedController(ControllerBase):
    """The tracking law the design pipeline derives for a vehicle (any model).

    ``u~ = u~*(s, kappa) - K(s, kappa) (z - z*)``: the path-frame state ``z`` of the robot
    relative to its reference, the feed-forward ``u~*`` of the spline's speed ``s = v_d``
    and curvature ``kappa = w_d / v_d`` (Eq. 3.23-3.24) and the scheduled gains of
    :meth:`perimctl.control.design.TrackingDesign.gains`, rotated back to world inputs; the
    vehicle saturates the result.

    Parameters
    ----------
    vehicle : object
        A vehicle with ``spec()`` (its :class:`perimctl.control.design.VehicleSpec`) and
        ``model_state(poses, robots)`` (its states; e.g. :class:`perimctl.Drone`,
        :class:`perimctl.Car`).
    xi, wn : float
        Damping and natural frequency of the dominant poles (as the unicycle's schedule).
    kappa_max : float, optional
        Largest scheduled curvature (1/m; default 1.5, or 90 % of a car's tightest turn).
    design : TrackingDesign, optional
        A design made beforehand (then ``xi``, ``wn``, ``kappa_max`` are not used).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> ctrl = pc.DesignedController(pc.Drone(v_max=0.5))
    >>> ref = np.array([[0.0, 0.0, 0.0, 0.3, 0.0]])     # on the x axis at 0.3 m/s
    >>> ctrl.command(np.array([[0.0, 0.1, 0.0]]), ref, 0.05).round(4).tolist()
    [[0.3714, -0.07]]
    """

    def __init__(
        self,
        vehicle: Any,
        *,
        xi: float = 0.7,
        wn: float = 1.0,
        kappa_max: float | None = None,
        design: Any = None,
    ) -> None:
        from ..control.design import TrackingDesign, design_tracking

        if not (callable(getattr(vehicle, "spec", None))
                and callable(getattr(vehicle, "model_state", None))):  # fmt: skip
            raise InputError("controller.vehicle", "needs spec() and model_state(poses, robots)")
        self.vehicle = vehicle
        if design is None:
            spec = vehicle.spec()
            if kappa_max is None:
                kappa_max = 1.5
                if hasattr(vehicle, "min_turn_radius"):
                    kappa_max = min(kappa_max, 0.9 / float(vehicle.min_turn_radius()))
            design = design_tracking(spec, xi=xi, wn=wn, kappa_max=kappa_max, n_s=7, n_kappa=13)
        if not isinstance(design, TrackingDesign):
            raise InputError("controller.design", "must be a TrackingDesign")
        self.design = design

    def command(
        self,
        poses: NDArray[np.float64],
        references: NDArray[np.float64],
        dt: float,
        *,
        robots: Any = None,
        context: TrackingContext | None = None,
    ) -> NDArray[np.float64]:
        """Commands in the vehicle's inputs (before saturation)."""
        p, r = _check(poses, references)
        if p.shape[0] == 0:
            return np.zeros((0, self.design.spec.m))
        x = self.vehicle.model_state(p, robots)
        return self.design.command(x, r, dt)
