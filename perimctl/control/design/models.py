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

__all__ = ["MODEL_DEFAULTS", "car_spec", "drone_spec", "model_spec", "unicycle_spec"]

#: Default parameters of each built-in model (documented by ``perimctl design --help``).
MODEL_DEFAULTS: dict[str, dict[str, float]] = {
    "unicycle": {"v_max": 0.5, "w_max": math.pi / 8},
    "drone": {"v_max": 0.5, "lag": 0.0},
    "car": {"v_max": 0.5, "wheelbase": 0.3, "steer_max": 0.6, "steer_rate_max": 1.5},
}


def _positive(name: str, value: float, *, zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not zero):
        raise ControlDesignError(
            name, f"must be a finite number {'>=' if zero else '>'} 0, got {value!r}"
        )
    return v


def unicycle_spec(*, v_max: float = 0.5, w_max: float = math.pi / 8) -> VehicleSpec:
    """The thesis's unicycle (Eq. 3.8-3.9) with the gain structure of Eq. 3.15, 3.21.

    Examples
    --------
    >>> from perimctl.control.design import unicycle_spec
    >>> unicycle_spec().structure
    (('k1', 0, 0), (0, 'k2', 'k1'))
    """
    v_max, w_max = _positive("v_max", v_max), _positive("w_max", w_max)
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
        Speed limit (m/s), a bound on the norm of the commanded velocity.
    lag : float
        Time constant (s) of a first-order lag between commanded and actual velocity
        (0: none, the velocity is the command). The closed loop keeps the lag's own
        poles (``-1/lag``, ``-1.01/lag``: distinct) beside the dominant pair; at top speed
        on a curve a lagged drone must command slightly more than ``v_max``
        (``s sqrt(1 + (kappa s lag)^2)``), so its envelope should end below ``v_max``.

    Examples
    --------
    >>> from perimctl.control.design import drone_spec
    >>> drone_spec(lag=0.2).state_names
    ('x', 'y', 'vx', 'vy')
    """
    v_max, lag = _positive("v_max", v_max), _positive("lag", lag, zero=True)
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
        Distance ``L`` between the axles (m).
    v_max : float
        Top speed (m/s); the car drives forward only (``0 <= v <= v_max``).
    steer_max : float
        Steering-angle limit ``|delta| <= steer_max`` (rad, below pi/2).
    steer_rate_max : float
        Steering-rate limit ``|sigma| <= steer_rate_max`` (rad/s).

    Examples
    --------
    >>> from perimctl.control.design import car_spec
    >>> car_spec(steer_max=2.0)
    Traceback (most recent call last):
    ...
    perimctl.control.gains.ControlDesignError: steer_max: must lie in (0, pi/2), got 2
    """
    L = _positive("wheelbase", wheelbase)
    v_max, rate = _positive("v_max", v_max), _positive("steer_rate_max", steer_rate_max)
    steer = float(steer_max)
    if not (math.isfinite(steer) and 0 < steer < math.pi / 2):
        raise ControlDesignError("steer_max", f"must lie in (0, pi/2), got {steer_max:g}")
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
