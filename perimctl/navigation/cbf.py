"""A control-barrier-function (CBF) safety filter for unicycle teams.

The filter sits where the thesis's potential field sits (a
:class:`perimctl.CollisionAvoidance`): it takes the nominal commands ``u_i = (v_i, w_i)``
of every robot and returns the closest commands, in a weighted norm, under which no pair
of robots leaves its safe set. Beside it, ``dense=True`` is the Robotarium-style baseline
(a row for every pair, dense matrices, the same solver and constraints).

**Look-ahead point.** A unicycle's position cannot move sideways, so the barrier is
written for the point ``l`` (``config.lookahead``) ahead of the wheel axle::

    p_i = (x_i + l cos th_i,  y_i + l sin th_i),
    dp_i/dt = J(th_i) u_i,   J(th) = [[cos th, -l sin th],
                                      [sin th,  l cos th]]   (det J = l > 0).

The robot's body disc (radius ``r``, centred on ``(x, y)``) lies in the disc of radius
``r + l`` around ``p``, so with the *safe distance* ``D = 2 (r + l) + margin`` the barrier
of a pair

    h_ij = |p_i - p_j|^2 - D^2 >= 0   implies   |c_i - c_j| >= D - 2 l = 2 r + margin,

``c`` the body centres. **Constraint** (one row per neighbour pair, the continuous-time
CBF condition ``dh/dt >= -gamma h``)::

    2 (p_i - p_j)^T (J_i u_i - J_j u_j) >= -gamma h_ij.

**QP** (one per step, sparse, solved by OSQP through :mod:`qpsolvers`)::

    min_u  sum_i || W (u_i - u_i_nominal) ||^2,   W = diag(weights)
    s.t.   the rows above,   |v_i| <= v_max,  |w_i| <= w_max,
           v_i = w_i = 0 for parked robots.

It is strictly convex (``W > 0``), so its optimum is unique, and every step below that
avoids the solver returns exactly that optimum:

* **Neighbours only, exactly.** With ``s = sqrt(v_max^2 + l^2 w_max^2)`` (the fastest a
  look-ahead point moves), ``|2 (p_i - p_j)^T (J_i u_i - J_j u_j)| <= 4 rho s`` at
  ``rho = |p_i - p_j|``; the row is implied by the bounds when ``gamma (rho^2 - D^2) >=
  4 rho s``, i.e. for ``rho >= (2 s + sqrt(4 s^2 + gamma^2 D^2)) / gamma`` (with
  ``tighten``, the root of the same quadratic with ``E_ij / dt`` below added:
  :meth:`CBFConfig.reach`). That is the default neighbour radius (``distance=None``), so
  the sparse QP has the optimum of the all-pairs QP. More generally each row whose minimum
  over the box of bounds already meets it is dropped (the feasible set is unchanged).
* **Decoupled robots** (no row left): ``u = clip(u_nominal)`` (the box projection in a
  diagonal norm).
* **Groups** of robots linked by rows (connected components) whose clipped nominal
  commands meet all their rows keep them (the optimum without the rows is feasible).
* **A lone pair** (a group of one row ``a^T u >= b``, ``u`` the pair's 4 commands): the
  closed form ``u = u_nom + max(0, b - a^T u_nom) W^-2 a / (a^T W^-2 a)`` (the projection
  on a half-space in the ``W`` norm), kept when it lies within the bounds (then it is the
  QP's optimum too; ``tests/test_cbf.py`` checks it against the solver).
* All other groups go into one sparse QP (block diagonal); if OSQP fails on it, each group
  is solved alone so that only the failing groups fall back.

**Infeasibility.** A row no admissible command meets (``max`` over the box of the left side
below ``-gamma h``: coincident look-ahead points, a pair overlapping more than the robots
can separate at rate ``gamma |h|``, or parked robots) is relaxed to 0.999 of that maximum
(the pair separates as fast as it can) and the step is counted as infeasible; if the
solver still fails, the group's robots fall back (below).

**Discrete time.** The condition above is continuous-time, but the commands are held over
a step ``dt``, during which each look-ahead point moves on an arc; ``h`` can then dip below
the first-order prediction ``h + dt dh/dt >= (1 - gamma dt) h`` by ``O(dt^2)``. Along the
step ``d^2h/dt^2 = 2 |r'|^2 + 2 r . r'' >= -2 |r| |r''|`` (``r = p_i - p_j``), and a point
moving on a circle at speed ``|p'| <= s`` and turn rate ``|w| <= w_max`` has ``|p''| = |p'|
|w|``, so (Taylor with the integral remainder)::

    h(dt) >= h + dt dh/dt - E_ij,   E_ij = dt^2 (rho + (s_i + s_j) dt) (s_i + s_j) w_max,

``s_k = s`` for a free robot, 0 for a parked one. With ``tighten`` (default) every row asks
for ``E_ij / dt`` more, ``2 (p_i - p_j)^T (J_i u_i - J_j u_j) >= -gamma h_ij + E_ij / dt``,
hence ``h(dt) >= (1 - gamma dt) h``: with ``gamma dt <= 1`` (required) a pair in its safe
set stays in it and one outside does not get worse, over the exactly integrated step, not
only in the limit ``dt -> 0``. The price: standing robots keep ``h >= E_ij / (gamma dt)``
(about 5 mm beyond ``D`` at the defaults and ``dt = 0.05`` s), and the default neighbour
radius grows accordingly. Independently of that, the filter integrates its answer exactly
(:func:`perimctl.unicycle_step`) and checks every pair that could leave the safe set in one
step (``rho < D + 2 s dt``): a pair fails if ``h'_ij < min(h_ij, 0)`` (it leaves the safe
set, or, outside it, gets worse) or its body distance ``|c'_i - c'_j| < min(|c_i - c_j|,
2 r + margin)``. Robots of failing pairs have their commands halved, down to 1/16, then
zero, until no pair fails (each round lowers the factor of a moving robot; a pair of
standing robots keeps its poses exactly, so it cannot fail: the loop ends and the result
is safe by construction). That catches the solver's tolerance, relaxed rows, the body
condition of pairs outside their safe set, and, with ``tighten=False``, the dips. These
robots, and those of a failed solve, are the *fallback* robots, counted.

**Solver settings** (fixed, :data:`OSQP_SETTINGS`): ``eps_abs = eps_rel = 1e-6`` (rows and
commands are O(1)), ``polish=True`` (an active-set refinement after ADMM that gives the
optimum to rounding when it identifies the active rows; a QP with no active row is not
polished and is accurate to the ADMM tolerance, a few 1e-5 in the benchmark's dense
baseline), ``max_iter = 20000``. On the 30 QPs of a dense 1024-robot team, against solves
to 1e-10: with 1e-6 polishing succeeded on all and the answers agreed to 2e-16, in 75
iterations (1e-9: 125 iterations, 1.6 times the time; 1e-4: polishing failed on a third,
errors up to 6e-4). No warm start by default: qpsolvers builds a fresh OSQP workspace per
call, so only a primal start can be passed, and the previous step's commands as that
start left the iterations unchanged on the sparse QPs (16-1024 robots) and raised them on
the dense 256-robot baseline (250 -> 625); ``CBFSafetyFilter(warm_start=True)`` keeps the
option. OSQP's C code prints "Polishing not needed" on stdout for a QP without an active
row whatever ``verbose`` says (only the dense baseline meets such QPs: the sparse path
sends the solver only groups whose nominal commands miss a row).

Examples
--------
Two robots driving head-on at full speed, 1 m apart (look-ahead points 0.8 m apart, ``h =
0.8^2 - 0.62^2``), may close at most at ``gamma h / (2 * 0.8)`` = 0.32 m/s together by the
continuous-time condition, a little less with the step's term ``E / dt``:

>>> import numpy as np
>>> import perimctl as pc
>>> from perimctl.navigation.cbf import CBFConfig, cbf_filter
>>> poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, np.pi]])
>>> u = [[0.5, 0.0], [0.5, 0.0]]
>>> robot = pc.RobotParams()
>>> cbf_filter(poses, u, robot=robot, config=CBFConfig(tighten=False), dt=0.05).commands[:, 0]
array([0.1598..., 0.1598...])
>>> out = cbf_filter(poses, u, robot=robot, config=CBFConfig(), dt=0.05)
>>> out.commands[:, 0].round(4), out.status, out.rows
(array([0.1545, 0.1545]), 'closed_form', 1)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.avoidance import neighbour_pairs
from ..errors import InputError
from .avoidance import AvoidanceBase
from .robot import RobotParams, unicycle_step

__all__ = [
    "OSQP_SETTINGS",
    "CBFConfig",
    "CBFResult",
    "CBFSafetyFilter",
    "CBFStats",
    "cbf_filter",
]

#: OSQP's settings for every solve (tolerances fixed so that runs are reproducible).
OSQP_SETTINGS: dict[str, Any] = {
    "eps_abs": 1e-6,
    "eps_rel": 1e-6,
    "polish": True,
    "max_iter": 20000,
}

#: Solvers the filter knows fixed settings for.
_SOLVERS = ("osqp",)
#: A relaxed row asks for this fraction of the best separation rate the bounds allow.
_RELAX = 0.999
#: Fallback factors: halved from 1 down to this, then zero.
_MIN_SCALE = 1.0 / 16.0


@dataclass(frozen=True, kw_only=True)
class CBFConfig:
    """Tuning of the CBF safety filter (``[navigation.avoidance] kind = "cbf"``).

    Parameters
    ----------
    gamma : float
        Class-K gain (1/s, > 0) of ``dh/dt >= -gamma h``: how fast a pair may approach its
        safe distance (``h`` decays at most like ``exp(-gamma t)``). ``gamma dt <= 1`` is
        required at run time. Default 2.
    margin : float
        Extra clearance (m, >= 0) beyond two body radii: bodies are kept ``2 r + margin``
        apart. Default 0.02 m.
    lookahead : float
        Distance ``l`` (m, > 0) of the look-ahead point ahead of the axle. A larger ``l``
        gives the filter more sideways authority (``l w``) but a larger safe distance
        ``D = 2 (r + l) + margin``. Default 0.1 m.
    distance : float or None
        Pairs whose look-ahead points are farther apart than this (m) get no constraint;
        must exceed ``D``. Default None: the radius beyond which every row is implied by
        the bounds (``(2 s + sqrt(4 s^2 + gamma^2 D^2)) / gamma``), so that nothing is
        lost. A smaller value makes the filter less conservative than the all-pairs QP;
        pairs that can leave the safe set within a step (``rho < D + 2 s dt``) are always
        constrained and checked, so the guarantee holds for any value.
    weights : tuple of 2 floats
        ``W = diag(weights)`` (> 0) of ``||W (u - u_nominal)||^2`` for ``(v, w)`` (s/m and
        s/rad). The default ``(1, 0.1)`` equals ``(1, l)`` at the default ``l``: then
        ``||W du|| = ||J du||``, the change of the look-ahead point's velocity (the
        single-integrator barrier certificate of the look-ahead point).
    solver : {"osqp"}
        The QP solver (through :mod:`qpsolvers`), with the settings of
        :data:`OSQP_SETTINGS`.
    tighten : bool
        Add the step's worst second-order dip ``E_ij / dt`` to every row (default True; see
        *Discrete time* in the module notes), so that the QP's answer itself keeps ``h_ij
        >= (1 - gamma dt) h_ij`` over the exactly integrated step and the discrete-time
        check seldom has to scale commands. False: the continuous-time rows as written
        (the check then scales commands whenever a pair pressed at its safe distance
        turns).

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.navigation.cbf import CBFConfig
    >>> cfg = CBFConfig(gamma=4.0)
    >>> robot = pc.RobotParams()
    >>> round(cfg.safe_distance(robot), 3), round(cfg.reach(robot, dt=0.05), 3)
    (0.62, 0.92)
    >>> CBFConfig(lookahead=0)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: avoidance.lookahead: must be a finite number > 0, got 0.0
    """

    gamma: float = 2.0
    margin: float = 0.02
    lookahead: float = 0.1
    distance: float | None = None
    weights: tuple[float, float] = (1.0, 0.1)
    solver: Literal["osqp"] = "osqp"
    tighten: bool = True

    def __post_init__(self) -> None:
        def num(name: str, value: Any, *, positive: bool) -> float:
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise InputError(f"avoidance.{name}", f"must be a number, got {value!r}")
            value = float(value)
            bad = value <= 0.0 if positive else value < 0.0
            if not math.isfinite(value) or bad:
                rel = "> 0" if positive else ">= 0"
                raise InputError(f"avoidance.{name}", f"must be a finite number {rel}, got {value}")
            return value

        for name, positive in (("gamma", True), ("margin", False), ("lookahead", True)):
            object.__setattr__(self, name, num(name, getattr(self, name), positive=positive))
        if self.distance is not None:
            object.__setattr__(self, "distance", num("distance", self.distance, positive=True))
        w = self.weights
        if isinstance(w, str) or not hasattr(w, "__len__") or len(w) != 2:
            raise InputError("avoidance.weights", f"must be two numbers (v, w), got {w!r}")
        object.__setattr__(self, "weights", tuple(num("weights", x, positive=True) for x in w))
        if not isinstance(self.tighten, bool | np.bool_):
            raise InputError("avoidance.tighten", f"must be true or false, got {self.tighten!r}")
        object.__setattr__(self, "tighten", bool(self.tighten))
        if self.solver not in _SOLVERS:
            raise InputError(
                "avoidance.solver",
                f"must be one of {', '.join(map(repr, _SOLVERS))}, got {self.solver!r}",
            )

    def safe_distance(self, robot: RobotParams) -> float:
        """``D = 2 (radius + lookahead) + margin`` (m), the look-ahead points' clearance."""
        return 2.0 * (robot.radius + self.lookahead) + self.margin

    def point_speed(self, robot: RobotParams) -> float:
        """``s = sqrt(v_max^2 + l^2 w_max^2)`` (m/s), the look-ahead point's top speed."""
        return math.hypot(robot.v_max, self.lookahead * robot.w_max)

    def reach(self, robot: RobotParams, dt: float) -> float:
        """The neighbour radius (m) at step ``dt``: ``distance``, or else the distance
        beyond which every row is implied by the bounds (see the module notes)."""
        if self.distance is not None:
            return self.distance
        s, big_d, g = self.point_speed(robot), self.safe_distance(robot), self.gamma
        c1 = c0 = 0.0
        if self.tighten:  # E_ij / dt <= c1 rho + c0
            c1 = 2.0 * s * robot.w_max * dt
            c0 = 4.0 * s * s * robot.w_max * dt * dt
        k = 4.0 * s + c1
        return (k + math.sqrt(k * k + 4.0 * g * (g * big_d * big_d + c0))) / (2.0 * g)

    def check_reach(self, robot: RobotParams) -> None:
        """Raise if ``distance`` does not exceed the safe distance ``D``.

        Examples
        --------
        >>> import perimctl as pc
        >>> from perimctl.navigation.cbf import CBFConfig
        >>> CBFConfig(distance=0.5).check_reach(pc.RobotParams())
        Traceback (most recent call last):
        ...
        perimctl.errors.InputError: avoidance.distance: 0.5 m must exceed the safe distance 2*(radius + lookahead) + margin = 0.62 m
        """  # noqa: E501
        big_d = self.safe_distance(robot)
        if self.distance is not None and self.distance <= big_d:
            raise InputError(
                "avoidance.distance",
                f"{self.distance:g} m must exceed the safe distance "
                f"2*(radius + lookahead) + margin = {big_d:g} m",
            )


@dataclass(frozen=True)
class CBFResult:
    """The commands of one filter step and what it did.

    Attributes
    ----------
    commands : ndarray, shape (R, 2)
        ``(v, w)`` to hold over the step: finite, within the limits, zero for parked robots.
    pairs : ndarray of int, shape (P, 2)
        Pairs examined (``i < j``): neighbours within the radius (all pairs when dense).
    barrier : ndarray, shape (P,)
        Their ``h_ij = |p_i - p_j|^2 - D^2`` at the input poses (m^2).
    rows : int
        Barrier constraints left after dropping those the bounds imply (dense: all pairs).
    qp_robots : int
        Robots in the QP given to the solver (0: no solver call this step).
    status : {"nominal", "closed_form", "solved", "failed"}
        ``"nominal"``: the (clipped) nominal commands met every row; ``"closed_form"``: lone
        pairs solved in closed form, no solver; ``"solved"``: the solver answered;
        ``"failed"``: it did not (for some group), whose robots fell back.
    iterations : int
        Solver iterations (ADMM), 0 without a solver call.
    violation : float
        Largest violation ``max(0, b - a^T u)`` of a (possibly relaxed) row by the
        solver's or the closed form's answer, before the discrete-time check (m^2/s).
    relaxed : int
        Rows that no admissible command could meet, relaxed (see the module notes).
    scale : ndarray, shape (R,)
        Factor the discrete-time check applied to each robot's commands (1: none).
    fallback : ndarray of bool, shape (R,)
        Robots whose commands are a fallback (failed solve, or scaled by the check).
    outside : int
        Pairs already outside their safe set (``h < 0``) on input.
    """

    commands: NDArray[np.float64]
    pairs: NDArray[np.int64] = field(repr=False)
    barrier: NDArray[np.float64] = field(repr=False)
    rows: int
    qp_robots: int
    status: str
    iterations: int
    violation: float
    relaxed: int
    scale: NDArray[np.float64] = field(repr=False)
    fallback: NDArray[np.bool_] = field(repr=False)
    outside: int

    @property
    def min_barrier(self) -> float:
        """Smallest ``h_ij`` among the examined pairs (``inf`` if none).

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> from perimctl.navigation.cbf import CBFConfig, cbf_filter
        >>> out = cbf_filter(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.zeros((2, 2)),
        ...                  robot=pc.RobotParams(), config=CBFConfig(), dt=0.05)
        >>> round(out.min_barrier, 4), out.pairs.tolist()   # 1^2 - 0.62^2
        (0.6156, [[0, 1]])
        """
        return float(self.barrier.min()) if self.barrier.size else math.inf


@dataclass(frozen=True)
class CBFStats:
    """Counters of a :class:`CBFSafetyFilter` since its last :meth:`~CBFSafetyFilter.reset`.

    Attributes
    ----------
    steps : int
        Filter steps.
    solved : int
        Steps on which the solver was called and answered for every group.
    direct : int
        Steps answered without the solver (nominal commands safe, or lone pairs in closed
        form).
    infeasible : int
        Steps with a row no admissible command meets (relaxed), or a failed solve.
    fallbacks : int
        Steps on which some commands are not the QP's optimum for the rows as posed:
        infeasible steps and steps where the discrete-time check scaled commands.
    fallback_robots : int
        Robot-steps whose commands fell back (failed solve, or scaled by the check).
    max_violation : float
        Largest row violation by an answer before the check (m^2/s).
    outside : int
        Pair-steps already outside the safe set on input.
    min_barrier : float
        Smallest ``h_ij`` seen (m^2; ``inf`` if no pair was ever examined).

    Examples
    --------
    >>> from perimctl.navigation.cbf import CBFStats
    >>> CBFStats()
    CBFStats(steps=0, solved=0, direct=0, infeasible=0, fallbacks=0, fallback_robots=0, max_violation=0.0, outside=0, min_barrier=inf)
    """  # noqa: E501

    steps: int = 0
    solved: int = 0
    direct: int = 0
    infeasible: int = 0
    fallbacks: int = 0
    fallback_robots: int = 0
    max_violation: float = 0.0
    outside: int = 0
    min_barrier: float = math.inf

    def add(self, res: CBFResult) -> CBFStats:
        """These counters with the step ``res`` added."""
        fell = bool(res.fallback.any())
        infeasible = res.relaxed > 0 or res.status == "failed"
        return CBFStats(
            steps=self.steps + 1,
            solved=self.solved + (res.status == "solved"),
            direct=self.direct + (res.status in ("nominal", "closed_form")),
            infeasible=self.infeasible + infeasible,
            fallbacks=self.fallbacks + (fell or infeasible),
            fallback_robots=self.fallback_robots + int(res.fallback.sum()),
            max_violation=max(self.max_violation, res.violation),
            outside=self.outside + res.outside,
            min_barrier=min(self.min_barrier, res.min_barrier),
        )


class CBFSafetyFilter(AvoidanceBase):
    """The CBF safety filter as a :class:`perimctl.CollisionAvoidance` (see the module).

    Parameters
    ----------
    config : CBFConfig
        Tuning.
    robot : RobotParams
        Limits and body radius of the (uniform) unicycle team.
    warm_start : bool
        Start OSQP from the previous step's commands (default False: it did not help,
        see the module notes).

    Attributes
    ----------
    stats : CBFStats
        Counters since the last :meth:`reset`.
    last : CBFResult or None
        The last step's result.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> from perimctl.navigation.cbf import CBFConfig, CBFSafetyFilter
    >>> av = CBFSafetyFilter(CBFConfig(), pc.RobotParams())
    >>> isinstance(av, pc.CollisionAvoidance)
    True
    >>> poses = np.array([[0.0, 0.0, 0.0], [0.7, 0.0, 0.0]])   # robot 1 parked ahead
    >>> cmd = np.array([[0.5, 0.0], [0.0, 0.0]])
    >>> for _ in range(100):
    ...     u = av.adjust(poses, cmd, np.zeros((2, 2)), np.array([False, True]), 0.05)
    ...     poses = pc.unicycle_step(poses, u[:, 0], u[:, 1], 0.05)
    >>> bool(poses[1, 0] - poses[0, 0] >= 0.42), av.stats.steps, av.stats.fallbacks
    (True, 100, 0)
    >>> av.reset(); av.stats.steps
    0
    """

    def __init__(
        self,
        config: CBFConfig | None = None,
        robot: RobotParams | None = None,
        *,
        warm_start: bool = False,
    ) -> None:
        self.config = CBFConfig() if config is None else config
        self.robot = RobotParams() if robot is None else robot
        if not isinstance(self.config, CBFConfig):
            raise InputError("avoidance", "config must be a CBFConfig")
        if not isinstance(self.robot, RobotParams):
            raise InputError("avoidance", "robot must be a RobotParams")
        self.config.check_reach(self.robot)
        self.warm_start = bool(warm_start)
        self.stats = CBFStats()
        self.last: CBFResult | None = None

    def __repr__(self) -> str:
        return f"CBFSafetyFilter({self.config!r}, {self.robot!r})"

    def reset(self) -> None:
        """Clear the counters and the warm start (the simulator calls it at every run)."""
        self.stats = CBFStats()
        self.last = None

    def adjust(
        self,
        poses: NDArray[np.float64],
        commands: NDArray[np.float64],
        goals: NDArray[np.float64],
        parked: NDArray[np.bool_],
        dt: float,
    ) -> NDArray[np.float64]:
        """The filtered commands, shape (R, 2) (``goals`` are not used)."""
        warm = None
        if self.warm_start and self.last is not None:
            warm = self.last.commands
        res = cbf_filter(
            poses, commands, robot=self.robot, config=self.config, parked=parked, dt=dt,
            warm_start=warm,
        )  # fmt: skip
        self.last = res
        self.stats = self.stats.add(res)
        return res.commands


# ------------------------------------------------------------------------ the filter ----


def cbf_filter(
    poses: ArrayLike,
    commands: ArrayLike,
    *,
    robot: RobotParams,
    config: CBFConfig,
    parked: ArrayLike | None = None,
    dt: float,
    dense: bool = False,
    warm_start: ArrayLike | None = None,
) -> CBFResult:
    """One step of the CBF safety filter (equations in the module docstring).

    Parameters
    ----------
    poses : array_like, shape (R, 3)
        Current poses ``(x, y, theta)``.
    commands : array_like, shape (R, 2)
        Nominal ``(v, w)`` (beyond the limits is allowed: the QP's bounds apply).
    robot : RobotParams
        Limits and body radius.
    config : CBFConfig
        Tuning.
    parked : array_like of bool, shape (R,), optional
        Robots that must stand still (bounds ``0..0``).
    dt : float
        The step (s) the commands are held for (``config.gamma * dt <= 1``).
    dense : bool
        The Robotarium-style baseline: a row for every pair (no neighbour search, no
        dropped rows, no decomposition or closed form), dense matrices, one QP, the same
        solver and settings; the same relaxation and discrete-time check.
    warm_start : array_like, shape (R, 2), optional
        Primal start of the solver (e.g. the previous step's commands).

    Returns
    -------
    CBFResult

    Raises
    ------
    InputError
        On bad shapes, non-finite values, ``dt <= 0``, ``gamma dt > 1`` or a ``distance``
        not beyond the safe distance.

    Examples
    --------
    Robots driving apart (or far from each other) keep their commands:

    >>> import numpy as np
    >>> import perimctl as pc
    >>> from perimctl.navigation.cbf import CBFConfig, cbf_filter
    >>> poses = np.array([[0.0, 0.0, np.pi], [0.7, 0.0, 0.0], [9.0, 9.0, 0.0]])
    >>> u = np.array([[0.5, 0.1], [0.4, -0.2], [0.5, 0.0]])
    >>> out = cbf_filter(poses, u, robot=pc.RobotParams(), config=CBFConfig(), dt=0.05)
    >>> bool(np.array_equal(out.commands, u)), out.status, out.pairs.tolist()
    (True, 'nominal', [[0, 1]])

    The dense baseline gives the same commands on a crowded team:

    >>> rng = np.random.default_rng(1)
    >>> poses = np.column_stack([np.mgrid[0:3, 0:3].reshape(2, -1).T * 0.9,
    ...                          rng.uniform(-np.pi, np.pi, 9)])
    >>> u = np.column_stack([np.full(9, 0.5), rng.uniform(-0.3, 0.3, 9)])
    >>> a = cbf_filter(poses, u, robot=pc.RobotParams(), config=CBFConfig(), dt=0.05)
    >>> b = cbf_filter(poses, u, robot=pc.RobotParams(), config=CBFConfig(), dt=0.05,
    ...                dense=True)
    >>> a.status, b.status, bool(np.abs(a.commands - b.commands).max() < 1e-6)
    ('solved', 'solved', True)
    """
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError("poses", f"must have shape (R, 3), got {p.shape}")
    n = p.shape[0]
    u_nom = np.asarray(commands, dtype=float)
    if u_nom.shape != (n, 2):
        raise InputError("commands", f"must have shape ({n}, 2), got {u_nom.shape}")
    if not (np.isfinite(p).all() and np.isfinite(u_nom).all()):
        raise InputError("poses/commands", "contain NaN or infinite values")
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise InputError("dt", f"must be a number, got {dt!r}") from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise InputError("dt", f"must be a finite number > 0, got {dt}")
    if config.gamma * dt > 1.0:
        raise InputError(
            "avoidance.gamma",
            f"gamma * dt = {config.gamma * dt:g} must be <= 1 (gamma {config.gamma:g} 1/s, "
            f"dt {dt:g} s)",
        )
    config.check_reach(robot)
    if parked is None:
        still = np.zeros(n, dtype=bool)
    else:
        still = np.asarray(parked, dtype=bool).reshape(-1)
        if still.shape != (n,):
            raise InputError("parked", f"must have shape ({n},), got {still.shape}")
    warm = None
    if warm_start is not None:
        warm = np.asarray(warm_start, dtype=float)
        if warm.shape != (n, 2) or not np.isfinite(warm).all():
            warm = None  # (a stale start from another team is simply not used)
    return _filter(p, u_nom, still, robot, config, dt, bool(dense), warm)


def _lookahead(p: NDArray, l: float) -> NDArray:
    """Look-ahead points ``(x + l cos th, y + l sin th)``, shape (R, 2)."""
    return p[:, :2] + l * np.column_stack((np.cos(p[:, 2]), np.sin(p[:, 2])))


def _filter(
    p: NDArray,
    u_nom: NDArray,
    still: NDArray,
    robot: RobotParams,
    cfg: CBFConfig,
    dt: float,
    dense: bool,
    warm: NDArray | None,
) -> CBFResult:
    """:func:`cbf_filter` on validated arrays."""
    n = p.shape[0]
    l, gamma = cfg.lookahead, cfg.gamma
    big_d = cfg.safe_distance(robot)
    s = cfg.point_speed(robot)
    check_radius = (big_d + 2.0 * s * dt) * (1.0 + 1e-9)
    ub = np.empty((n, 2))
    ub[:, 0], ub[:, 1] = robot.v_max, robot.w_max
    ub[still] = 0.0
    u0 = np.clip(u_nom, -ub, ub)
    c, sn = np.cos(p[:, 2]), np.sin(p[:, 2])
    pt = p[:, :2] + l * np.column_stack((c, sn))  # (as _lookahead)
    if dense:
        ii, jj = np.triu_indices(n, 1)
        pairs = np.column_stack((ii, jj)).astype(np.int64)
    else:
        pairs = neighbour_pairs(pt, max(cfg.reach(robot, dt), check_radius) * (1.0 + 1e-9))
    if pairs.shape[0] == 0:  # nobody near anybody: the clipped nominal commands
        u0 += 0.0  # (-0.0 -> 0.0)
        none = np.empty(0)
        return CBFResult(
            commands=u0, pairs=pairs, barrier=none, rows=0, qp_robots=0, status="nominal",
            iterations=0, violation=0.0, relaxed=0, scale=np.ones(n),
            fallback=np.zeros(n, dtype=bool), outside=0,
        )  # fmt: skip
    i, j = pairs[:, 0], pairs[:, 1]
    dp = pt[i] - pt[j]
    rho2 = dp[:, 0] ** 2 + dp[:, 1] ** 2
    h = rho2 - big_d * big_d
    outside = int(np.count_nonzero(h < 0.0))

    # rows a_i . u_i + a_j . u_j >= b, a_i = 2 dp^T J_i, a_j = -2 dp^T J_j
    a_i = 2.0 * np.column_stack(
        (dp[:, 0] * c[i] + dp[:, 1] * sn[i], l * (dp[:, 1] * c[i] - dp[:, 0] * sn[i]))
    )
    a_j = -2.0 * np.column_stack(
        (dp[:, 0] * c[j] + dp[:, 1] * sn[j], l * (dp[:, 1] * c[j] - dp[:, 0] * sn[j]))
    )
    b = -gamma * h
    if cfg.tighten:  # + E_ij / dt, E_ij = dt^2 (rho + (s_i + s_j) dt) (s_i + s_j) w_max
        s_free = np.where(still, 0.0, s)
        s_ij = s_free[i] + s_free[j]
        b = b + dt * (np.sqrt(rho2) + s_ij * dt) * s_ij * robot.w_max
    best = (np.abs(a_i) * ub[i]).sum(axis=1) + (np.abs(a_j) * ub[j]).sum(axis=1)
    keep = np.ones(len(b), dtype=bool) if dense else -best < b  # else implied by the bounds
    hopeless = best < b  # no admissible command meets the row
    free = ~(still[i] & still[j])
    relaxed = int(np.count_nonzero(hopeless & free))
    b = np.where(hopeless, _RELAX * best, b)
    if not dense:
        keep &= best > 0.0  # a row with no free variable constrains nothing
    ri, rj, ra_i, ra_j, rb = i[keep], j[keep], a_i[keep], a_j[keep], b[keep]
    rows = int(keep.sum())

    u = u0.copy()
    status, iterations, violation = "nominal", 0, 0.0
    failed = np.zeros(n, dtype=bool)
    qp_robots = 0
    if dense:
        if n > 0 and rows > 0:
            x, ok, iterations = _solve(
                np.arange(n), ri, rj, ra_i, ra_j, rb, u_nom, ub, cfg, warm, dense=True
            )
            qp_robots = n
            status = "solved" if ok else "failed"
            if ok:
                u = x
            else:
                failed[:] = True
    elif rows:
        ok_row = _lhs(ra_i, ra_j, u0[ri], u0[rj]) >= rb
        if not ok_row.all():
            u, status, iterations, qp_robots = _solve_groups(
                ri, rj, ra_i, ra_j, rb, ok_row, u_nom, u0, ub, cfg, warm, failed
            )
    if rows:
        lhs = _lhs(ra_i, ra_j, u[ri], u[rj])
        miss = np.where(failed[ri] | failed[rj], 0.0, rb - lhs)
        violation = max(float(miss.max()), 0.0)
    u = np.clip(u, -ub, ub) + 0.0  # (solver tolerance; -0.0 -> 0.0)

    # --- discrete-time check at the exactly integrated poses, and the fallback --------
    near = rho2 < check_radius * check_radius
    scale = _check(p, u, pairs[near], h[near], robot.min_separation + cfg.margin, l, big_d, dt)
    return CBFResult(
        commands=u,
        pairs=pairs,
        barrier=h,
        rows=rows,
        qp_robots=qp_robots,
        status=status,
        iterations=iterations,
        violation=violation,
        relaxed=relaxed,
        scale=scale,
        fallback=failed | (scale < 1.0),
        outside=outside,
    )


def _lhs(a_i: NDArray, a_j: NDArray, u_i: NDArray, u_j: NDArray) -> NDArray:
    """``a_i . u_i + a_j . u_j`` row by row."""
    return (a_i * u_i).sum(axis=1) + (a_j * u_j).sum(axis=1)


def _solve_groups(
    ri: NDArray,
    rj: NDArray,
    ra_i: NDArray,
    ra_j: NDArray,
    rb: NDArray,
    ok_row: NDArray,
    u_nom: NDArray,
    u0: NDArray,
    ub: NDArray,
    cfg: CBFConfig,
    warm: NDArray | None,
    failed: NDArray,
) -> tuple[NDArray, str, int, int]:
    """The sparse path: groups of linked robots; nominal, closed form, or one QP."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    u = u0.copy()
    nodes, inv = np.unique(np.concatenate((ri, rj)), return_inverse=True)
    li, lj = inv[: len(ri)], inv[len(ri) :]
    m = len(nodes)
    graph = coo_matrix((np.ones(len(li)), (li, lj)), shape=(m, m))
    _, label = connected_components(graph, directed=False)
    comp = label[li]
    n_comp = int(label.max()) + 1
    bad = np.zeros(n_comp, dtype=bool)
    bad[comp[~ok_row]] = True  # groups whose clipped nominal commands miss a row
    count = np.bincount(comp, minlength=n_comp)
    status = "nominal"
    # lone pairs: the projection on the half-space, kept if within the bounds
    lone = np.flatnonzero(bad[comp] & (count[comp] == 1))
    if lone.size:
        w2 = np.asarray(cfg.weights) ** 2
        # (parked robots' commands are fixed at 0: their columns leave the projection)
        free_i, free_j = ub[ri[lone]] > 0.0, ub[rj[lone]] > 0.0
        ai, aj = ra_i[lone] * free_i, ra_j[lone] * free_j
        ni, nj = u_nom[ri[lone]] * free_i, u_nom[rj[lone]] * free_j
        norm = (ai * ai / w2).sum(axis=1) + (aj * aj / w2).sum(axis=1)
        lam = (rb[lone] - _lhs(ai, aj, ni, nj)) / norm  # > 0: u0 misses the row
        lam = np.maximum(lam, 0.0)
        xi = ni + lam[:, None] * ai / w2
        xj = nj + lam[:, None] * aj / w2
        inside = (np.abs(xi) <= ub[ri[lone]]).all(axis=1) & (np.abs(xj) <= ub[rj[lone]]).all(axis=1)
        done = lone[inside]
        u[ri[done]], u[rj[done]] = xi[inside], xj[inside]
        bad[comp[done]] = False
        if done.size:
            status = "closed_form"
    if not bad.any():
        return u, status, 0, 0
    qp_nodes = np.flatnonzero(bad[label])  # local indices of robots in QP groups
    qp_rows = np.flatnonzero(bad[comp])
    robots = nodes[qp_nodes]
    x, ok, iterations = _solve(
        robots, ri[qp_rows], rj[qp_rows], ra_i[qp_rows], ra_j[qp_rows], rb[qp_rows],
        u_nom, ub, cfg, warm,
    )  # fmt: skip
    if ok:
        u[robots] = x[robots]
        return u, "solved", iterations, len(robots)
    # one failure: solve each group alone, so that only the failing groups fall back
    for g in np.flatnonzero(bad):
        g_rob = nodes[label == g]
        g_rows = qp_rows[comp[qp_rows] == g]
        x, ok, it = _solve(
            g_rob, ri[g_rows], rj[g_rows], ra_i[g_rows], ra_j[g_rows], rb[g_rows],
            u_nom, ub, cfg, warm,
        )  # fmt: skip
        iterations += it
        if ok:
            u[g_rob] = x[g_rob]
        else:
            failed[g_rob] = True  # u stays the clipped nominal; the check scales it
    return u, "failed" if failed.any() else "solved", iterations, len(robots)


def _solve(
    robots: NDArray,
    ri: NDArray,
    rj: NDArray,
    ra_i: NDArray,
    ra_j: NDArray,
    rb: NDArray,
    u_nom: NDArray,
    ub: NDArray,
    cfg: CBFConfig,
    warm: NDArray | None,
    *,
    dense: bool = False,
) -> tuple[NDArray, bool, int]:
    """Solve the QP of ``robots`` and rows; ``(u (R, 2) with those rows set, ok, iters)``."""
    import qpsolvers
    from scipy import sparse

    n = u_nom.shape[0]
    m = len(robots)
    col = np.full(n, -1, dtype=np.int64)
    col[robots] = np.arange(m)
    k = len(rb)
    w2 = np.tile(np.asarray(cfg.weights) ** 2, m)
    q = -w2 * u_nom[robots].ravel()
    bound = ub[robots].ravel()
    # G x <= h with G = -[a_i, a_j] (4 entries a row), h = -b
    r_idx = np.repeat(np.arange(k), 4)
    c_idx = np.column_stack((2 * col[ri], 2 * col[ri] + 1, 2 * col[rj], 2 * col[rj] + 1)).ravel()
    vals = -np.column_stack((ra_i, ra_j)).ravel()
    if dense:
        big_p: Any = np.diag(w2)
        g_mat: Any = np.zeros((k, 2 * m))
        np.add.at(g_mat, (r_idx, c_idx), vals)
    else:
        big_p = sparse.diags(w2, format="csc")
        g_mat = sparse.csc_matrix((vals, (r_idx, c_idx)), shape=(k, 2 * m))
    init = None if warm is None else np.clip(warm[robots].ravel(), -bound, bound)
    u = np.zeros((n, 2))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # (qpsolvers' notes on status and conversion)
            sol = qpsolvers.solve_problem(
                qpsolvers.Problem(big_p, q, g_mat, -rb, lb=-bound, ub=bound),
                solver=cfg.solver, initvals=init, **OSQP_SETTINGS,
            )  # fmt: skip
    except Exception:  # the solver's own errors: a failed step, handled by the caller
        return u, False, 0
    info = (sol.extras or {}).get("info")
    iterations = int(getattr(info, "iter", 0) or 0)
    x = sol.x
    if not sol.found or x is None or not np.all(np.isfinite(x)):
        return u, False, iterations
    u[robots] = np.asarray(x, dtype=float).reshape(m, 2)
    return u, True, iterations


def _check(
    p: NDArray,
    u: NDArray,
    pairs: NDArray,
    h0: NDArray,
    body_min: float,
    l: float,
    big_d: float,
    dt: float,
) -> NDArray:
    """Scale commands (in place) until no pair leaves its safe set over the step.

    A pair fails if ``h' < min(h, 0)`` or its body distance ``d' < min(d, body_min)``.
    Returns each robot's factor (1: untouched). Robots with zero commands keep their pose
    exactly, so a pair of them never fails and the loop ends.
    """
    n = p.shape[0]
    scale = np.ones(n)
    if pairs.shape[0] == 0:
        return scale
    i, j = pairs[:, 0], pairs[:, 1]
    body0 = np.hypot(*(p[i, :2] - p[j, :2]).T)
    h_floor = np.minimum(h0, 0.0)
    d_floor = np.minimum(body0, body_min)
    base = u.copy()
    new = p.copy()
    mov = np.flatnonzero((u != 0.0).any(axis=1))
    if mov.size:
        new[mov] = unicycle_step(p[mov], u[mov, 0], u[mov, 1], dt)
    for _ in range(8 * n + 8):  # (each round lowers a factor: at most 6 per robot)
        pt = _lookahead(new, l)
        dq = pt[i] - pt[j]
        h1 = dq[:, 0] ** 2 + dq[:, 1] ** 2 - big_d * big_d
        d1 = np.hypot(*(new[i, :2] - new[j, :2]).T)
        fail = (h1 < h_floor) | (d1 < d_floor)
        if not fail.any():
            return scale
        bad = np.unique(np.concatenate((i[fail], j[fail])))
        bad = bad[(u[bad] != 0.0).any(axis=1)]  # (a failing pair has a moving robot)
        half = scale[bad] * 0.5
        scale[bad] = np.where(half >= _MIN_SCALE, half, 0.0)
        u[bad] = base[bad] * scale[bad, None] + 0.0
        stop = bad[scale[bad] == 0.0]
        go = bad[scale[bad] > 0.0]
        new[stop] = p[stop]
        if go.size:
            new[go] = unicycle_step(p[go], u[go, 0], u[go, 1], dt)
    # unreachable (see above); stand every robot of the pairs still to be safe
    idx = np.unique(pairs)
    u[idx] = 0.0
    scale[idx] = 0.0
    return scale
