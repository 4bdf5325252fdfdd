"""A vehicle model given symbolically: the input of the generic design pipeline.

A :class:`VehicleSpec` is the kinematics ``x' = f(x, u)`` of a planar vehicle as CasADi
expressions, with

* the *role* of every state and input under a planar rigid motion of the world frame
  (``"x"``, ``"y"``: position; ``"heading"``: an angle; ``"vx"``, ``"vy"``: a world-frame
  vector, in this order; ``"speed"`` and ``"other"``: invariant scalars, ``"speed"``
  marking a ground speed). The roles are how the pipeline writes the tracking error in
  the frame of the path without any algebra by hand;
* the tracked point ``h(x)`` (the point that must follow the path);
* the input limits (box bounds per input and, optionally, a bound on the norm of a
  vector input) and the top ground speed.

The thesis's unicycle (Eq. 3.8-3.9) in this form:

Examples
--------
>>> import casadi as ca
>>> from perimctl.control.design import VehicleSpec
>>> x, y, th, v, w = (ca.SX.sym(n) for n in ("x", "y", "theta", "v", "w"))
>>> spec = VehicleSpec(
...     "unicycle", state=ca.vertcat(x, y, th), inputs=ca.vertcat(v, w),
...     f=ca.vertcat(v * ca.cos(th), v * ca.sin(th), w),
...     state_roles=("x", "y", "heading"), input_roles=("speed", "other"),
...     tracked=ca.vertcat(x, y), input_bounds=((-0.5, 0.5), (-0.39, 0.39)), v_max=0.5)
>>> spec.n, spec.m, spec.state_names
(3, 2, ('x', 'y', 'theta'))
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca

from ..gains import ControlDesignError

__all__ = ["INPUT_ROLES", "STATE_ROLES", "VehicleSpec"]

#: Roles a state can have (how it transforms under a planar rigid motion).
STATE_ROLES = ("x", "y", "heading", "vx", "vy", "speed", "other")
#: Roles an input can have.
INPUT_ROLES = ("vx", "vy", "speed", "other")


def _names(v: ca.SX) -> tuple[str, ...]:
    return tuple(v[i].name() for i in range(v.shape[0]))


def _pairs(roles: tuple[str, ...], what: str) -> None:
    for i, r in enumerate(roles):
        if r == "vx" and (i + 1 >= len(roles) or roles[i + 1] != "vy"):
            raise ControlDesignError(what, f"role 'vx' at {i} must be followed by 'vy'")
        if r == "vy" and (i == 0 or roles[i - 1] != "vx"):
            raise ControlDesignError(what, f"role 'vy' at {i} must follow 'vx'")


@dataclass(frozen=True, eq=False)
class VehicleSpec:
    """Kinematics, roles, tracked point and limits of a planar vehicle (symbolic).

    Parameters
    ----------
    name : str
        Model name (``"unicycle"``, ``"drone"``, ``"car"``, ...).
    state : casadi.SX, shape (n, 1)
        Symbols of the state ``x`` (each a plain symbol).
    inputs : casadi.SX, shape (m, 1)
        Symbols of the input ``u``.
    f : casadi.SX, shape (n, 1)
        ``x' = f(x, u)`` in the symbols above only (numeric parameters already in).
    state_roles, input_roles : tuple of str
        One role per state (:data:`STATE_ROLES`) and per input (:data:`INPUT_ROLES`). The
        state must contain exactly one ``"x"`` and one ``"y"``.
    tracked : casadi.SX, shape (2, 1)
        The point ``h(x)`` that must follow the path (world coordinates).
    input_bounds : tuple of (lo, hi)
        Box limits of every input (``-inf``/``inf`` for none).
    v_max : float
        Top ground speed (m/s): the upper end of the design envelope's speed range and the
        speed of the allocation's transit-time estimate.
    norm_bound : tuple of (int, int, float), optional
        ``(i, j, r)``: the inputs ``i`` and ``j`` form a vector whose norm is at most ``r``
        (a drone's speed limit).
    state_bounds : tuple of (lo, hi), optional
        Limits of the states (e.g. a car's steering angle), one pair per state.
    structure : tuple of tuple, optional
        Gain structure for the closed form, ``m`` rows of ``n`` entries: ``0`` for a fixed
        zero, a name for a free gain (the same name twice ties two entries). Without one
        (or where CasADi cannot solve the coefficient matching) the gains come from
        ``control.place`` / ``control.acker``.
    extra_poles : tuple of float, optional
        Closed-loop poles (1/s, negative reals) after the dominant pair (default ``-2 xi wn,
        -3 xi wn, ...``; distinct: ``control.place`` handles a repeated pole poorly): e.g. a
        drone's velocity lag keeps its own fast poles instead of being slowed down (which would
        need high gains and cost gain margin).
    nominal : callable(s, kappa) -> (z, u), optional
        Closed form of the nominal motion in the path frame (path-frame states and inputs
        while moving at speed ``s`` on a curve of curvature ``kappa``). Without it the
        pipeline derives it (symbolic Newton steps checked exact, else numeric roots).
    guess : callable(s, kappa) -> list of float, optional
        Start of the numeric search of the nominal motion (states then inputs); the default
        follows the roles (``"speed"`` and ``"vx"`` entries ``s``, the rest 0).

    Raises
    ------
    ControlDesignError
        For shapes, roles or limits that do not fit (one line naming the field).
    """

    name: str
    state: ca.SX
    inputs: ca.SX
    f: ca.SX
    state_roles: tuple[str, ...]
    input_roles: tuple[str, ...]
    tracked: ca.SX
    input_bounds: tuple[tuple[float, float], ...]
    v_max: float
    norm_bound: tuple[int, int, float] | None = None
    state_bounds: tuple[tuple[float, float], ...] | None = None
    structure: tuple[tuple[Any, ...], ...] | None = None
    extra_poles: tuple[float, ...] | None = None
    nominal: Callable[[Any, Any], tuple[Any, Any]] | None = None
    guess: Callable[[float, float], list[float]] | None = None
    input_names: tuple[str, ...] = field(init=False)
    state_names: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        for key in ("state", "inputs", "f", "tracked"):
            if not isinstance(getattr(self, key), ca.SX):
                raise ControlDesignError(f"{self.name}.{key}", "must be a casadi.SX expression")
        n, m = self.state.shape[0], self.inputs.shape[0]
        if self.state.shape[1] != 1 or self.inputs.shape[1] != 1 or n < 1 or m < 1:
            raise ControlDesignError(f"{self.name}.state", "state and inputs must be columns")
        if not (self.state.is_valid_input() and self.inputs.is_valid_input()):
            raise ControlDesignError(f"{self.name}.state", "state and inputs must be symbols")
        if self.f.shape != (n, 1):
            raise ControlDesignError(f"{self.name}.f", f"must have shape ({n}, 1)")
        if self.tracked.shape != (2, 1):
            raise ControlDesignError(f"{self.name}.tracked", "must have shape (2, 1)")
        free = ca.symvar(ca.vertcat(self.f, self.tracked))
        known = {s.name() for s in ca.symvar(ca.vertcat(self.state, self.inputs))}
        extra = sorted(s.name() for s in free if s.name() not in known)
        if extra:
            raise ControlDesignError(f"{self.name}.f", f"depends on unknown symbols {extra}")
        sr, ir = tuple(self.state_roles), tuple(self.input_roles)
        if len(sr) != n or any(r not in STATE_ROLES for r in sr):
            raise ControlDesignError(
                f"{self.name}.state_roles", f"need {n} roles from {STATE_ROLES}, got {sr}"
            )
        if len(ir) != m or any(r not in INPUT_ROLES for r in ir):
            raise ControlDesignError(
                f"{self.name}.input_roles", f"need {m} roles from {INPUT_ROLES}, got {ir}"
            )
        if sr.count("x") != 1 or sr.count("y") != 1 or sr.count("heading") > 1:
            raise ControlDesignError(
                f"{self.name}.state_roles", "need one 'x', one 'y' and at most one 'heading'"
            )
        _pairs(sr, f"{self.name}.state_roles")
        _pairs(ir, f"{self.name}.input_roles")
        if len(self.input_bounds) != m:
            raise ControlDesignError(f"{self.name}.input_bounds", f"need {m} (lo, hi) pairs")
        for i, (lo, hi) in enumerate(self.input_bounds):
            if not (lo < hi) or math.isnan(lo) or math.isnan(hi):
                raise ControlDesignError(f"{self.name}.input_bounds[{i}]", "need lo < hi")
        if not (math.isfinite(self.v_max) and self.v_max > 0):
            raise ControlDesignError(f"{self.name}.v_max", "must be a finite number > 0")
        if self.extra_poles is not None:
            ep = tuple(float(p) for p in self.extra_poles)
            if len(ep) != max(0, n - 2) or not all(math.isfinite(p) and p < 0 for p in ep):
                raise ControlDesignError(
                    f"{self.name}.extra_poles", f"need {max(0, n - 2)} negative real poles"
                )
            object.__setattr__(self, "extra_poles", ep)
        if self.state_bounds is not None and len(self.state_bounds) != n:
            raise ControlDesignError(f"{self.name}.state_bounds", f"need {n} (lo, hi) pairs")
        if self.structure is not None:
            rows = tuple(tuple(r) for r in self.structure)
            if len(rows) != m or any(len(r) != n for r in rows):
                raise ControlDesignError(f"{self.name}.structure", f"must be {m} rows of {n}")
            object.__setattr__(self, "structure", rows)
        object.__setattr__(self, "state_roles", sr)
        object.__setattr__(self, "input_roles", ir)
        object.__setattr__(self, "input_names", _names(self.inputs))
        object.__setattr__(self, "state_names", _names(self.state))

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.state.shape[0])

    @property
    def m(self) -> int:
        """Number of inputs."""
        return int(self.inputs.shape[0])

    def role_index(self, role: str) -> int | None:
        """Index of the first state with ``role`` (None if none)."""
        return self.state_roles.index(role) if role in self.state_roles else None
