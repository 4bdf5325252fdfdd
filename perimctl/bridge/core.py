"""The bridge's logic without DDS: measured odometry and perimeter samples in, commands out.

:class:`BridgeCore` is what ``perimctl bridge`` runs at every tick of its fixed command
rate; the DDS node (:mod:`perimctl.bridge.node`) only converts messages and calls it, so
everything here is tested without a network.

At each :meth:`BridgeCore.tick`:

1. robots whose last odometry is older than ``odom_timeout`` are *stale*: they get a
   zero command and leave the allocation (a status message says so); a robot whose
   odometry starts (or returns) joins it;
2. the latest samples of every perimeter input are fitted (:class:`perimctl.Perimeter`) and
   settled by a :class:`perimctl.PerimeterSet` (merges and splits, Sec. 3.1.3); a sample
   list that cannot be fitted is rejected with a status message and the previous one kept;
3. when the active robots or the settled perimeters (their ids and sample counts) differ
   from those of the running :class:`perimctl.World`, a new world is built at the measured
   poses, so the allocation (Sec. 3.2) is run again; otherwise the new samples become the
   targets of each perimeter's :class:`MeasuredMotion`, and the world moves, refits and
   carries the references onto the curves at its next perimeter update (Sec. 3.1.4);
4. the world steps once with the measured poses (:meth:`perimctl.World.step`), and the
   commands of the active robots are those of that step; so is the tracking error of
   every robot tracking its perimeter (:attr:`TickOutput.errors`, shown by
   :func:`tracking_status`).

Every world the bridge ran is one *segment* of the recording (:attr:`BridgeCore.segments`:
start time and :class:`perimctl.SimulationResult`), which
:func:`perimctl.recording.write_mcap` writes as one MCAP file.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> from perimctl.bridge import BridgeCore, bridge_config_from_toml
>>> from perimctl.bridge.core import tracking_status
>>> cfg = bridge_config_from_toml('''
... [[robots]]
... name = "red"
... [[perimeters]]
... name = "leak"
... [perimeter]
... degree = 5
... n_calculated = 200
... ''')
>>> core = BridgeCore(cfg)
>>> core.perimeter("leak", pc.circle(n=40, radius=2.0), now=0.0)
>>> core.odometry("red", (3.5, 0.0, np.pi / 2), stamp=0.0, now=0.0)
>>> out = core.tick(0.0)
>>> out.assignment, out.commands["red"][0] > 0
({'red': 'leak'}, True)
>>> tracking_status(out.errors, cfg.robot_names)  # in transit to the leak: not tracking yet
'red -'
>>> out = core.tick(1.0)  # no odometry for 1 s > odom_timeout
>>> out.commands["red"], out.stale, out.messages[0]
((0.0, 0.0), ('red',), 'robot red: odometry 1.00 s old (timeout 0.5 s): stopped (zero command)')
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import PerimctlError
from ..navigation import NavigationPhase
from ..perimeter import Perimeter, PerimeterSet
from ..sim.result import SimulationResult
from ..sim.team import Team
from ..sim.world import World
from .config import BridgeConfig

__all__ = ["BridgeCore", "MeasuredMotion", "TickOutput", "tracking_status"]


class MeasuredMotion:
    """Motion model that moves a perimeter's samples onto the latest measured ones.

    :attr:`target` is set by the bridge when new samples arrive; the displacement is
    ``target - samples`` when the counts agree and zero otherwise (a changed count is a
    new perimeter for the bridge: it builds a new world). Follows
    :class:`perimctl.MotionModel`.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.bridge.MeasuredMotion()
    >>> isinstance(m, pc.MotionModel)
    True
    >>> m.target = np.ones((3, 2))
    >>> m.displace(np.zeros((3, 2)), 0.0, 0.1, np.random.default_rng(0))[0].tolist()
    [1.0, 1.0]
    """

    is_static = False

    def __init__(self, max_speed: float = math.inf) -> None:
        self.max_speed = float(max_speed)
        self.target: np.ndarray | None = None

    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        """``target - samples`` (zero without a target of the same shape)."""
        tgt = self.target
        if tgt is None or tgt.shape != samples.shape:
            return np.zeros_like(samples)
        return tgt - samples


@dataclass(frozen=True)
class TickOutput:
    """What one :meth:`BridgeCore.tick` decided.

    Attributes
    ----------
    t : float
        Bridge time of the tick (s).
    commands : dict of str to (v, w)
        Command of every robot whose odometry was ever received (zero for stale robots
        and while there is nothing to do).
    stamps : dict of str to float
        Stamp (s) of the odometry each command was computed from.
    assignment : dict of str to (str or None)
        Perimeter id of every active robot.
    stale : tuple of str
        Robots stopped because their odometry is too old.
    perimeters : dict of str to Perimeter
        The fitted perimeters (after merges and splits) the pipeline uses.
    messages : tuple of str
        Status lines of this tick (stale robots, reallocations, rejected samples).
    errors : dict of str to float
        Tracking error (m) of every robot tracking its perimeter at this tick: the
        distance ``hypot(e_x, e_y)`` to its moving reference, of the along-track error
        ``e_x`` and the cross-track error ``e_y`` the tracker computed from the measured
        pose (Eq. 3.10). Robots without a perimeter, in transit to theirs or stale are
        absent.
    """

    t: float
    commands: dict[str, tuple[float, float]]
    stamps: dict[str, float]
    assignment: dict[str, str | None]
    stale: tuple[str, ...]
    perimeters: dict[str, Perimeter] = field(repr=False)
    messages: tuple[str, ...] = ()
    errors: dict[str, float] = field(default_factory=dict)


def tracking_status(errors: Mapping[str, float], names: Sequence[str]) -> str:
    """One compact line of tracking errors: ``name error m`` per robot, ``name -`` if none.

    Parameters
    ----------
    errors : mapping of str to float
        Tracking error (m) per robot (:attr:`TickOutput.errors`); a robot absent or NaN
        is not tracking a perimeter.
    names : sequence of str
        The robots to show, in this order.

    Returns
    -------
    str
        Errors in metres with two decimals, e.g. ``r0 0.03 m r1 0.12 m r2 -``.

    Examples
    --------
    >>> from perimctl.bridge.core import tracking_status
    >>> tracking_status({"r0": 0.031, "r1": 0.1249, "r3": float("nan")}, ["r0", "r1", "r2", "r3"])
    'r0 0.03 m r1 0.12 m r2 - r3 -'
    """
    parts = []
    for n in names:
        e = errors.get(n, math.nan)
        parts.append(f"{n} {e:.2f} m" if math.isfinite(e) else f"{n} -")
    return " ".join(parts)


def _step_errors(world: World, step: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Tracking error ``(e_x, e_y, e_theta)`` and phase of every robot at world step ``step``.

    Row ``step - 1`` of the world's step log: the errors the tracker computed from the
    poses given to that :meth:`World.step` (the measured ones), and the phase codes
    (None before the first step).
    """
    eng = world._engine
    if eng is None or step < 1:
        return None
    return eng.log.err[step - 1], eng.log.phase[step - 1]


@dataclass
class _Odom:
    pose: np.ndarray
    stamp: float
    received: float


class BridgeCore:
    """The pipeline on live inputs (see the module docstring).

    Parameters
    ----------
    config : BridgeConfig
        Robots, perimeter inputs, rate, timeout and the pipeline's settings.
    """

    def __init__(self, config: BridgeConfig) -> None:
        self.config = config
        self._odom: dict[str, _Odom] = {}
        self._samples: dict[str, np.ndarray] = {}
        self._fresh_samples = False
        self._settled: dict[str, Perimeter] = {}
        self._stale: set[str] = set()
        self._world: World | None = None
        self._world_t0 = 0.0
        self._world_robots: tuple[str, ...] = ()
        self._motions: dict[str, MeasuredMotion] = {}
        self._segments: list[tuple[float, SimulationResult]] = []
        self._waiting_said = False
        self._build_error = ""  # the last reason a world could not be built (said once)
        sc = config.settings
        self._degree = sc.perimeter.degree
        self._n_calc = sc.perimeter.n_calculated
        self.rebuilds = 0
        #: bridge time of the last tick with an active robot (None before the first)
        self.last_active: float | None = None

    # ------------------------------------------------------------------ inputs

    def odometry(self, robot: str, pose: Any, *, stamp: float, now: float) -> None:
        """A measured pose ``(x, y, theta)`` of ``robot`` stamped ``stamp``, received at ``now``."""
        if robot not in self.config.robot_names:
            return
        p = np.asarray(pose, dtype=float).reshape(3)
        if not np.isfinite(p).all():
            return  # a NaN pose is no measurement (the robot goes stale if it persists)
        self._odom[robot] = _Odom(p, float(stamp), float(now))

    def perimeter(self, name: str, samples: Any, *, now: float) -> None:
        """The knot samples ``(n, 2)`` of perimeter input ``name`` (in order)."""
        self._samples[name] = np.asarray(samples, dtype=float).reshape(-1, 2)
        self._fresh_samples = True

    # ------------------------------------------------------------------ outputs

    @property
    def segments(self) -> list[tuple[float, SimulationResult]]:
        """``(start time, result)`` of every world so far, the running one included."""
        out = list(self._segments)
        if self._world is not None and self._world.state.step > 0:
            out.append((self._world_t0, self._world.result()))
        return out

    @property
    def world(self) -> World | None:
        """The running world (None before there are robots and perimeters)."""
        return self._world

    def tick(self, now: float) -> TickOutput:
        """One command cycle at bridge time ``now`` (s)."""
        cfg = self.config
        msgs: list[str] = []
        active = []
        for name in cfg.robot_names:
            od = self._odom.get(name)
            if od is None:
                continue
            age = now - od.received
            if age > cfg.odom_timeout:
                if name not in self._stale:
                    self._stale.add(name)
                    msgs.append(
                        f"robot {name}: odometry {age:.2f} s old (timeout {cfg.odom_timeout:g} s): "
                        "stopped (zero command)"
                    )
            else:
                if name in self._stale:
                    self._stale.discard(name)
                    msgs.append(f"robot {name}: odometry back")
                active.append(name)
        if self._fresh_samples:
            self._settle(msgs)
        robots = tuple(active)
        if robots:
            self.last_active = float(now)
        commands = {n: (0.0, 0.0) for n in self._odom}
        stamps = {n: od.stamp for n, od in self._odom.items()}
        assignment: dict[str, str | None] = {}
        if not robots or not self._settled:
            if self._world is not None:
                self._close_world()
                msgs.append("no active robot" if not robots else "no perimeter")
            elif not self._waiting_said:
                msgs.append("waiting for " + ("odometry" if not robots else "perimeter samples"))
                self._waiting_said = True
            return TickOutput(
                now, commands, stamps, assignment, self._stale_tuple(), {}, tuple(msgs)
            )
        if self._needs_world(robots):
            self._build_world(robots, now, msgs)
        world = self._world
        if world is None:
            return TickOutput(
                now, commands, stamps, assignment, self._stale_tuple(), dict(self._settled),
                tuple(msgs),
            )  # fmt: skip
        poses = np.array([self._odom[n].pose for n in robots])
        try:
            state = world.step(poses=poses)
        except PerimctlError as err:
            msgs.append(f"pipeline stopped: {err}")
            self._close_world()
            return TickOutput(
                now, commands, stamps, assignment, self._stale_tuple(), {}, tuple(msgs)
            )
        logged = _step_errors(world, state.step)
        errors: dict[str, float] = {}
        for i, n in enumerate(robots):
            v, w = state.commands[i]
            commands[n] = (float(v), float(w))
            assignment[n] = state.assignment[i]
            if logged is not None and logged[1][i] == NavigationPhase.TRACKING:
                errors[n] = float(math.hypot(logged[0][i, 0], logged[0][i, 1]))
        for e in state.events:
            msgs.append(f"{e.kind}: {' '.join(e.before)} -> {' '.join(e.after)}")
        for s in state.swaps:
            msgs.append(f"robot {s.robot}: swaps from {s.before} to {s.after}")
        return TickOutput(
            now, commands, stamps, assignment, self._stale_tuple(), dict(state.perimeters),
            tuple(msgs), errors,
        )  # fmt: skip

    # ------------------------------------------------------------------ internals

    def _stale_tuple(self) -> tuple[str, ...]:
        return tuple(n for n in self.config.robot_names if n in self._stale)

    def _settle(self, msgs: list[str]) -> None:
        """Fit the latest samples of every input and settle merges and splits."""
        self._fresh_samples = False
        fitted = []
        for p in self.config.perimeters:
            s = self._samples.get(p.name)
            if s is None:
                continue
            try:
                fitted.append(
                    Perimeter(s, name=p.name, degree=self._degree, n_calculated=self._n_calc)
                )
            except PerimctlError as err:
                msgs.append(f"perimeter {p.name}: samples rejected: {err}")
                self._samples.pop(p.name)
                old = self._settled.get(p.name)
                if old is not None:
                    fitted.append(old)
        if not fitted:
            return
        try:
            pset = self._perimeter_set(fitted, motions=False)
            pset.step(0.0)
        except PerimctlError as err:
            msgs.append(f"perimeters rejected: {err}")
            return
        self._settled = dict(pset.perimeters)
        for name, per in self._settled.items():
            m = self._motions.get(name)
            if m is not None:
                m.target = np.array(per.samples)

    def _perimeter_set(self, pers: list[Perimeter], *, motions: bool) -> PerimeterSet:
        sc = self.config.settings
        self._motions = {p.name: MeasuredMotion() for p in pers} if motions else self._motions
        return PerimeterSet(
            pers,
            motions=dict(self._motions) if motions else None,
            merge_distance=sc.perimeter.merge_distance,
            split_delta=sc.perimeter.split_delta,
            fov_area=sc.perimeter.fov_area,
            seed=sc.simulation.seed,
        )

    def _needs_world(self, robots: tuple[str, ...]) -> bool:
        w = self._world
        if w is None or robots != self._world_robots:
            return True
        current = w.state.perimeters
        if list(current) != list(self._settled):
            return True
        return any(len(current[n].samples) != len(p.samples) for n, p in self._settled.items())

    def _close_world(self) -> None:
        w = self._world
        if w is not None and w.state.step > 0:
            self._segments.append((self._world_t0, w.result()))
        self._world = None
        self._world_robots = ()

    def _build_world(self, robots: tuple[str, ...], now: float, msgs: list[str]) -> None:
        from ..allocation import GreedyAllocation, OptimalAllocation
        from ..control import GainSchedule
        from ..navigation import DeLucaController, RobotParams, TangentLinearController

        self._close_world()
        sc = self.config.settings
        r = sc.robot
        robot = RobotParams(v_max=r.v_max, w_max=r.w_max, radius=r.radius, fov_radius=r.fov_radius)
        c = sc.controller
        schedule = GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form)
        tracker = sc.tracker_config()
        ctrl = (DeLucaController if tracker.nonlinear else TangentLinearController)(schedule)
        a = sc.allocation
        kw: dict[str, Any] = {
            "length": a.length, "team": a.team, "swap_team": a.swap_team,
            "exit_swaps": a.exit_swaps,
        }  # fmt: skip
        policy = (
            OptimalAllocation(**kw)
            if a.strategy == "optimal"
            else GreedyAllocation(method=a.method, **kw)
        )  # (as a scenario file's [allocation] builds it)
        dt = self.config.dt
        try:
            team = Team.from_robot(
                np.array([self._odom[n].pose for n in robots]), robot, names=robots
            )
            pset = self._perimeter_set(list(self._settled.values()), motions=True)
            world = World(
                pset, team, controller=ctrl, allocation=policy, tracker=tracker, dt=dt,
                duration=max(dt, 1e9), update_interval=sc.perimeter.update_every(dt) * dt,
                snapshot_interval=sc.simulation.snapshot_interval, name=self.config.settings.name,
            )  # fmt: skip
        except PerimctlError as err:
            text = f"cannot run the pipeline: {err}"
            if text != self._build_error:
                msgs.append(text)
                self._build_error = text
            return
        self._world, self._world_t0, self._world_robots = world, float(now), robots
        self._build_error = ""
        self.rebuilds += 1
        asg = world.state.assignment
        msgs.append(
            "allocation: "
            + ", ".join(
                f"{n} -> {a if a is not None else '-'}" for n, a in zip(robots, asg, strict=True)
            )
        )
