"""Even spacing of the robots that share a perimeter: a controller on their reference speeds.

With the thesis's loop every robot's reference runs along its perimeter at the same speed
:math:`v_0` (``controller.reference_speed``), so robots that share a perimeter keep
whatever arc-length gaps they arrived with; two robots close together leave most of the
boundary unseen for a whole lap. The spacing controller of the boundary-tracking
literature (the consensus on neighbour gaps of Zhang and Leonard, "Cooperative filters and
control for cooperative exploration", IEEE TAC 2010, and Susca, Bullo and Martinez,
"Monitoring environmental boundaries with a robotic sensor network", IEEE TCST 2008)
changes each reference speed with the difference of the gaps ahead and behind:

.. math::  v_i = v_0 \\left(1 + \\operatorname{clip}\\left(k \\frac{n}{2}
           (g_i^{+} - g_i^{-}), -m, m\\right)\\right),

with :math:`g^\\pm` the gaps to the next robot ahead and behind as fractions of the lap,
:math:`n` the robots on the perimeter, gain :math:`k` and bound :math:`m`. The gaps then
follow a discrete Laplacian, :math:`\\dot g_i \\propto (g_{i+1} - g_i) - (g_i - g_{i-1})`
near the balance, and converge to :math:`1/n` each; :math:`v_i` never leaves
:math:`[v_0 (1 - m), v_0 (1 + m)]`, which :class:`perimctl.World` requires to stay below
the vehicle's top speed (robots must be able to catch up with their references). Evenly
spaced robots leave each boundary point unseen for at most :math:`L / (n v_0)` minus the
time in view (:mod:`perimctl.sim.idleness`).

The gaps use the curve parameter (chord-length, about arc length). :math:`v_i` is robot
:math:`i`'s reference speed in the navigation kernel for the step: its reference advances
by :math:`v_i \\, dt` along the curve and the tracking law's feed-forward
(Eq. 3.23-3.24) uses the same :math:`v_i`, so the reference and its feed-forward stay
consistent.

Examples
--------
Three references bunched on one perimeter (travel: increasing parameter): the one with
the big gap ahead speeds up, the one with it behind slows down.

>>> import numpy as np
>>> from perimctl.sim.spacing import SpacingConfig, spacing_speeds
>>> v = spacing_speeds(np.array([0.0, 0.1, 0.2]), 0.3, SpacingConfig())
>>> np.round(v, 3).tolist()
[0.21, 0.3, 0.39]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validate import positive as _positive
from ..errors import InputError

__all__ = ["SpacingConfig", "spacing_reference_speeds", "spacing_speeds"]


@dataclass(frozen=True, kw_only=True)
class SpacingConfig:
    """The even-spacing controller (module docs).

    Parameters
    ----------
    gain : float
        :math:`k`: relative speed change per unit of gap imbalance (> 0).
    max_change : float
        :math:`m`: largest relative change of a reference speed (in (0, 1)).

    Examples
    --------
    >>> from perimctl.sim.spacing import SpacingConfig
    >>> SpacingConfig(max_change=1.5)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: spacing.max_change: must be in (0, 1), got 1.5
    """

    gain: float = 0.5
    max_change: float = 0.3

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _positive("spacing.gain", self.gain))
        m = self.max_change
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not 0 < m < 1:
            raise InputError("spacing.max_change", f"must be in (0, 1), got {m!r}")
        object.__setattr__(self, "max_change", float(m))


def spacing_speeds(params: NDArray[np.float64], speed: float, config: SpacingConfig) -> NDArray:
    """Reference speeds of ``n`` robots on one perimeter at curve parameters ``params``.

    The law of the module docstring; the one-perimeter case of
    :func:`spacing_reference_speeds` (the law is written there once).

    Parameters
    ----------
    params : (n,) array
        Reference parameters in [0, 1) (direction of travel: increasing).
    speed : float
        :math:`v_0`.
    config : SpacingConfig

    Returns
    -------
    (n,) array
        :math:`v_i`, in the order of ``params``.
    """
    u = np.asarray(params, dtype=float).reshape(-1)
    return spacing_reference_speeds(u, np.zeros(u.size, dtype=np.int64), speed, config)


def spacing_reference_speeds(
    params: NDArray[np.float64],
    perimeter_of: NDArray[np.int64],
    speed: float,
    config: SpacingConfig,
) -> NDArray[np.float64]:
    """Reference speed of every robot: the law of the module docstring within each perimeter.

    ``perimeter_of``: each robot's perimeter index (-1: not tracking). A robot alone on
    its perimeter, or not tracking, keeps ``speed``.

    Examples
    --------
    >>> import numpy as np
    >>> from perimctl.sim.spacing import SpacingConfig, spacing_reference_speeds
    >>> u = np.array([0.0, 0.5, 0.1, 0.3])
    >>> v = spacing_reference_speeds(u, np.array([0, 1, 0, -1]), 0.3, SpacingConfig())
    >>> np.round(v, 3).tolist()  # 0 and 2 share perimeter 0: 2 has the big gap ahead
    [0.21, 0.3, 0.39, 0.3]
    """
    out = np.full(params.size, float(speed))
    pid = np.asarray(perimeter_of)
    on = np.flatnonzero(pid >= 0)
    if on.size < 2:
        return out
    # every group at once: sorted by perimeter, then parameter (stable: ties by robot
    # index), gaps to the cyclic next and previous in the group
    u = np.mod(np.asarray(params, dtype=float)[on], 1.0)
    order = np.lexsort((u, pid[on]))
    g, s = pid[on][order], u[order]
    first = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
    size = np.diff(np.r_[first, g.size])
    start = np.repeat(first, size)
    pos = np.arange(g.size) - start
    n = np.repeat(size, size)
    ahead = np.mod(s[start + (pos + 1) % n] - s, 1.0)
    behind = ahead[start + (pos - 1) % n]
    e = config.gain * 0.5 * n * (ahead - behind)
    v = float(speed) * (1.0 + np.clip(e, -config.max_change, config.max_change))
    out[on[order]] = np.where(n >= 2, v, float(speed))
    return out
