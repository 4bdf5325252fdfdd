"""The built-in vehicle models as :class:`VehicleSpec`: unicycle, drone and car.

* :func:`unicycle_spec` -- the thesis's differential-drive robot (Eq. 3.8-3.9), with the gain
  structure of Eq. 3.15 (``k1 = k3`` tied as Eq. 3.21 chooses), so the pipeline's closed form
  is the thesis's (corrected) Eq. 3.21-3.22;
* :func:`drone_spec` -- a multirotor at fixed altitude as a holonomic single integrator
  commanded in velocity, ``|v| <= v_max``; with ``lag > 0`` the velocity follows the command
  through a first-order lag of time constant ``lag`` (two more states);
* :func:`car_spec` -- a kinematic bicycle with the rear-axle midpoint as reference point:
  ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = v tan(delta) / L``,
  ``delta' = sigma``; forward only (``0 <= v <= v_max``), ``|delta| <= delta_max``,
  ``|sigma| <= sigma_max`` (steering angle and steering rate).

Every parameter has a finite range, :data:`MODEL_BOUNDS` (a drone's ``lag`` may also be 0).

Examples
--------
>>> from perimctl.control.design import car_spec
>>> spec = car_spec(wheelbase=0.3)
>>> spec.state_names, spec.input_names, spec.input_bounds[0]
(('x', 'y', 'theta', 'delta'), ('v', 'sigma'), (0.0, 0.5))
"""

from __future__ import annotations

import math

import casadi as ca

from ..gains import ControlDesignError
from .spec import VehicleSpec

__all__ = [
    "MODEL_BOUNDS",
    "MODEL_DEFAULTS",
    "car_spec",
    "drone_spec",
    "model_spec",
    "unicycle_spec",
]

#: Default parameters of each built-in model (documented by ``perimctl design --help``).
MODEL_DEFAULTS: dict[str, dict[str, float]] = {
    "unicycle": {"v_max": 0.5, "w_max": math.pi / 8},
    "drone": {"v_max": 0.5, "lag": 0.0},
    "car": {"v_max": 0.5, "wheelbase": 0.3, "steer_max": 0.6, "steer_rate_max": 1.5},
}


#: Closed range ``(lo, hi)`` of every model parameter (units of :data:`MODEL_DEFAULTS`);
#: a drone's ``lag`` may also be 0 (no lag). Beyond them the design's numerics (the
#: controllability test, the pole placement) lose their meaning in floating point.
MODEL_BOUNDS: dict[str, tuple[float, float]] = {
    "v_max": (1e-3, 1000.0),
    "w_max": (1e-3, 100.0),
    "lag": (1e-3, 10.0),
    "wheelbase": (1e-2, 10.0),
    "steer_max": (1e-2, 1.5),
    "steer_rate_max": (1e-3, 100.0),
}


def _bounded(name: str, value: float, *, zero: bool = False) -> float:
    """``value`` as a float inside ``MODEL_BOUNDS[name]`` (or 0 with ``zero``), else an error."""
    lo, hi = MODEL_BOUNDS[name]
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ControlDesignError(name, f"must be a number, got {value!r}") from None
    if isinstance(value, bool) or not (lo <= v <= hi or (zero and v == 0.0)):
        where = f">= 0: 0 or in [{lo:g}, {hi:g}]" if zero else f"in [{lo:g}, {hi:g}]"
        raise ControlDesignError(name, f"must be a finite number {where}, got {value!r}")
    return v


def unicycle_spec(*, v_max: float = 0.5, w_max: float = math.pi / 8) -> VehicleSpec:
    """The thesis's unicycle (Eq. 3.8-3.9) with the gain structure of Eq. 3.15, 3.21.

    Parameters
    ----------
    v_max : float
        Speed limit ``|v| <= v_max`` (m/s), in [0.001, 1000].
    w_max : float
        Turn-rate limit ``|w| <= w_max`` (rad/s), in [0.001, 100].

    Examples
    --------
    >>> from perimctl.control.design import unicycle_spec
    >>> unicycle_spec().structure
    (('k1', 0, 0), (0, 'k2', 'k1'))
    """
    v_max, w_max = _bounded("v_max", v_max), _bounded("w_max", w_max)
    x, y, th, v, w = (ca.SX.sym(n) for n in ("x", "y", "theta", "v", "w"))
    return VehicleSpec(
        "unicycle",
        state=ca.vertcat(x, y, th),
        inputs=ca.vertcat(v, w),
        f=ca.vertcat(v * ca.cos(th), v * ca.sin(th), w),
        state_roles=("x", "y", "heading"),
        input_roles=("speed", "other"),
        tracked=ca.vertcat(x, y),
        input_bounds=((-v_max, v_max), (-w_max, w_max)),
        v_max=v_max,
        structure=(("k1", 0, 0), (0, "k2", "k1")),
    )


def drone_spec(*, v_max: float = 0.5, lag: float = 0.0) -> VehicleSpec:
    """A multirotor at fixed altitude: holonomic, velocity-commanded, ``|v| <= v_max``.

    Parameters
    ----------
    v_max : float
        Speed limit (m/s), a bound on the norm of the commanded velocity, in [0.001, 1000].
    lag : float
        Time constant (s) of a first-order lag between commanded and actual velocity
        (0: none, the velocity is the command; else in [0.001, 10]). The closed loop keeps
        the lag's own poles (``-1/lag``, ``-1.01/lag``: distinct) beside the dominant pair;
        at top speed on a curve a lagged drone must command slightly more than ``v_max``
        (``s sqrt(1 + (kappa s lag)^2)``), so its envelope should end below ``v_max``.

    Examples
    --------
    >>> from perimctl.control.design import drone_spec
    >>> drone_spec(lag=0.2).state_names
    ('x', 'y', 'vx', 'vy')
    """
    v_max, lag = _bounded("v_max", v_max), _bounded("lag", lag, zero=True)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    bounds = ((-v_max, v_max), (-v_max, v_max))
    if lag == 0.0:
        vx, vy = ca.SX.sym("vx"), ca.SX.sym("vy")
        return VehicleSpec(
            "drone",
            state=ca.vertcat(x, y),
            inputs=ca.vertcat(vx, vy),
            f=ca.vertcat(vx, vy),
            state_roles=("x", "y"),
            input_roles=("vx", "vy"),
            tracked=ca.vertcat(x, y),
            input_bounds=bounds,
            v_max=v_max,
            norm_bound=(0, 1, v_max),
        )
    vx, vy, cx, cy = (ca.SX.sym(n) for n in ("vx", "vy", "cx", "cy"))
    return VehicleSpec(
        "drone",
        state=ca.vertcat(x, y, vx, vy),
        inputs=ca.vertcat(cx, cy),
        f=ca.vertcat(vx, vy, (cx - vx) / lag, (cy - vy) / lag),
        state_roles=("x", "y", "vx", "vy"),
        input_roles=("vx", "vy"),
        tracked=ca.vertcat(x, y),
        input_bounds=bounds,
        v_max=v_max,
        norm_bound=(0, 1, v_max),
        state_bounds=((-math.inf, math.inf),) * 2 + ((-v_max, v_max),) * 2,
        extra_poles=(-1.0 / lag, -1.01 / lag),  # the velocity loop keeps its own speed
    )


def car_spec(
    *,
    wheelbase: float = 0.3,
    v_max: float = 0.5,
    steer_max: float = 0.6,
    steer_rate_max: float = 1.5,
) -> VehicleSpec:
    """A car-like robot: kinematic bicycle, forward only, steering angle and rate limits.

    Parameters
    ----------
    wheelbase : float
        Distance ``L`` between the axles (m), in [0.01, 10].
    v_max : float
        Top speed (m/s), in [0.001, 1000]; the car drives forward only (``0 <= v <= v_max``).
    steer_max : float
        Steering-angle limit ``|delta| <= steer_max`` (rad), in [0.01, 1.5] (below pi/2).
    steer_rate_max : float
        Steering-rate limit ``|sigma| <= steer_rate_max`` (rad/s), in [0.001, 100].

    Raises
    ------
    ControlDesignError
        For a parameter outside its range (:data:`MODEL_BOUNDS`), naming it.

    Examples
    --------
    >>> from perimctl.control.design import car_spec
    >>> try:
    ...     car_spec(wheelbase=0)
    ... except ValueError as err:
    ...     print(err)
    wheelbase: must be a finite number in [0.01, 10], got 0
    """
    L = _bounded("wheelbase", wheelbase)
    v_max, rate = _bounded("v_max", v_max), _bounded("steer_rate_max", steer_rate_max)
    steer = _bounded("steer_max", steer_max)
    x, y, th, d, v, sg = (ca.SX.sym(n) for n in ("x", "y", "theta", "delta", "v", "sigma"))
    return VehicleSpec(
        "car",
        state=ca.vertcat(x, y, th, d),
        inputs=ca.vertcat(v, sg),
        f=ca.vertcat(v * ca.cos(th), v * ca.sin(th), v * ca.tan(d) / L, sg),
        state_roles=("x", "y", "heading", "other"),
        input_roles=("speed", "other"),
        tracked=ca.vertcat(x, y),
        input_bounds=((0.0, v_max), (-rate, rate)),
        v_max=v_max,
        state_bounds=((-math.inf, math.inf),) * 3 + ((-steer, steer),),
    )


def model_spec(model: str, **params: float) -> VehicleSpec:
    """The built-in model ``"unicycle"``, ``"drone"`` or ``"car"`` with its parameters.

    Examples
    --------
    >>> from perimctl.control.design import model_spec
    >>> model_spec("drone", v_max=1.0).v_max
    1.0
    >>> model_spec("boat")
    Traceback (most recent call last):
    ...
    perimctl.control.gains.ControlDesignError: model: must be one of unicycle, drone, car, ...
    """
    makers = {"unicycle": unicycle_spec, "drone": drone_spec, "car": car_spec}
    if model not in makers:
        raise ControlDesignError("model", f"must be one of {', '.join(makers)}, got {model!r}")
    allowed = set(MODEL_DEFAULTS[model])
    for k in params:
        if k not in allowed:
            raise ControlDesignError(
                k,
                f"is not a parameter of the {model} model (allowed: {', '.join(sorted(allowed))})",
            )
    return makers[model](**params)  # type: ignore[operator]
