"""Simulated robots over DDS: perimctl's unicycles behind ROS 2 topics.

:class:`RobotPlayer` plays the robots and perimeter sensors of a scenario against a bridge
(or any ROS 2 controller): at its own fixed rate it integrates every robot's unicycle with
the last ``cmd_vel`` it received (exactly, Eq. 3.8-3.9), publishes ``nav_msgs/Odometry``
(stamped with the wall clock) and, a few times a second, every perimeter's knot samples
as ``geometry_msgs/PolygonStamped`` (moved by the scenario's motion models, without
merges or splits: those are the bridge's job). It keeps the true poses and the commands
it received, so a test compares the live loop with the simulator, and can stop a robot's
odometry at a given time (the robot keeps obeying its commands) to check that the bridge
stops it.

``perimctl bridge-play CONFIG SCENARIO`` runs it from the command line.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from ..navigation import Unicycle
from ..sim.scenario import Scenario, build_motion
from .config import BridgeConfig
from .messages import (
    Header,
    Odometry,
    Point,
    Point32,
    Polygon,
    PolygonStamped,
    Pose,
    PoseWithCovariance,
    Quaternion,
    Twist,
    TwistStamped,
    ros_topic,
)
from .node import reader_qos, stamp_of, time_msg, valid_samples, writer_qos

__all__ = ["PlayerLog", "RobotPlayer"]


@dataclass
class PlayerLog:
    """What a :class:`RobotPlayer` run did (per robot, in configuration order).

    Attributes
    ----------
    names : tuple of str
    time : (T,) array
        Player time of each row (s since the start).
    poses : (T, R, 3) array
        True poses.
    commands : (T, R, 2) array
        Command held during the step from each row (NaN before the first one arrived).
    received : dict of str to list of (t, v, w)
        Every command received, with the player time of its arrival.
    latencies : list of float
        With ``stamped`` commands: arrival time of the first command computed from an
        odometry message minus that message's stamp (s), per robot and message.
    """

    names: tuple[str, ...]
    time: np.ndarray
    poses: np.ndarray
    commands: np.ndarray
    received: dict[str, list[tuple[float, float, float]]] = field(default_factory=dict)
    latencies: list[float] = field(default_factory=list)


class RobotPlayer:
    """Plays a scenario's robots and perimeters over DDS (see the module docstring).

    Parameters
    ----------
    config : BridgeConfig
        Topics and domain (robots are matched by name with the scenario's).
    scenario : Scenario
        Start poses, robot limits and perimeters (with their motion models).
    rate : float
        Odometry and integration rate (Hz).
    perimeter_rate : float
        How often the perimeter samples are published (Hz).
    odom_stop : mapping of str to float, optional
        Robot -> player time (s) at which its odometry stops.
    """

    def __init__(
        self,
        config: BridgeConfig,
        scenario: Scenario,
        *,
        rate: float = 50.0,
        perimeter_rate: float = 4.0,
        odom_stop: dict[str, float] | None = None,
    ) -> None:
        self.config = config
        self.names = tuple(r.name for r in scenario.robots)
        unknown = sorted(set(self.names) - set(config.robot_names))
        if unknown:
            from ..errors import InputError

            raise InputError(
                "robots", f"{unknown} of the scenario are not in the bridge configuration"
            )
        r = scenario.robot
        self.vehicle = Unicycle(v_max=r.v_max, w_max=r.w_max)
        self.poses = np.array(scenario.start_poses, dtype=float)
        self.rate, self.perimeter_rate = float(rate), float(perimeter_rate)
        self.odom_stop = dict(odom_stop or {})
        self._samples = {p.name: np.array(p.samples, dtype=float) for p in scenario.perimeters}
        self._motions = {
            p.name: build_motion(p.motion, source=scenario.source, key=f"perimeters[{j}].motion")
            for j, p in enumerate(scenario.perimeters)
        }
        self._rng = np.random.default_rng(scenario.simulation.seed)
        self._t_per = 0.0
        topics = {t.name: t.topic for t in config.perimeters}
        self._poly_topics = {n: topics[n] for n in self._samples if n in topics}
        dp = self.participant = DomainParticipant(config.domain_id)
        wq, rq = writer_qos(), reader_qos()
        by_name = {t.name: t for t in config.robots}
        cmd_type = TwistStamped if config.stamped else Twist
        self._odom_w = {
            n: DataWriter(dp, Topic(dp, ros_topic(by_name[n].odom), Odometry), qos=wq)
            for n in self.names
        }
        self._cmd_r = {
            n: DataReader(dp, Topic(dp, ros_topic(by_name[n].cmd_vel), cmd_type), qos=rq)
            for n in self.names
        }
        self._poly_w = {
            n: DataWriter(dp, Topic(dp, ros_topic(t), PolygonStamped), qos=wq)
            for n, t in self._poly_topics.items()
        }

    def _odometry(self, i: int, stamp: float, cmd: np.ndarray) -> Odometry:
        x, y, th = self.poses[i]
        q = Quaternion(0.0, 0.0, math.sin(th / 2), math.cos(th / 2))
        od = Odometry(
            header=Header(time_msg(stamp), self.config.frame_id),
            child_frame_id=f"{self.names[i]}/base_link",
            pose=PoseWithCovariance(Pose(Point(float(x), float(y), 0.0), q)),
        )
        if np.isfinite(cmd).all():
            od.twist.twist.linear.x, od.twist.twist.angular.z = float(cmd[0]), float(cmd[1])
        return od

    def _publish_perimeters(self, stamp: float) -> None:
        for n, w in self._poly_w.items():
            pts = [Point32(float(x), float(y), 0.0) for x, y in self._samples[n]]
            poly = Polygon(pts)  # type: ignore[arg-type]  # (an IDL sequence is a list)
            w.write(PolygonStamped(Header(time_msg(stamp), self.config.frame_id), poly))

    def run(self, duration: float, *, wait_for_commands: float = 10.0) -> PlayerLog:
        """Play for ``duration`` s of player time; returns the log.

        The clock starts when the first command arrives (odometry and perimeters are
        published while waiting, for at most ``wait_for_commands`` s), so the bridge's
        start-up does not count.
        """
        R, dt = len(self.names), 1.0 / self.rate
        cmd = np.full((R, 2), np.nan)
        log_t: list[float] = []
        log_p: list[np.ndarray] = []
        log_c: list[np.ndarray] = []
        received: dict[str, list[tuple[float, float, float]]] = {n: [] for n in self.names}
        latencies: list[float] = []
        last_stamp = [math.nan] * R
        t_per = 1.0 / self.perimeter_rate
        started: float | None = None
        wall0 = time.monotonic()
        next_per = 0.0
        k = 0
        nxt = time.monotonic()
        while True:
            wall = time.monotonic()
            t = 0.0 if started is None else wall - started
            for i, n in enumerate(self.names):
                for m in valid_samples(self._cmd_r[n].take(N=64)):
                    tw = m.twist if self.config.stamped else m
                    cmd[i] = (tw.linear.x, tw.angular.z)
                    if started is None:
                        started, t = wall, 0.0
                    received[n].append((t, float(cmd[i, 0]), float(cmd[i, 1])))
                    if self.config.stamped:  # the first command computed from each odometry
                        st = stamp_of(m.header)
                        if st != last_stamp[i]:
                            latencies.append(time.time() - st)
                            last_stamp[i] = st
            if started is None and wall - wall0 > wait_for_commands:
                raise TimeoutError(f"no command within {wait_for_commands:g} s")
            if started is not None and t >= duration:
                break
            stamp = time.time()
            if wall - wall0 >= next_per:
                self._publish_perimeters(stamp)
                self._advance_perimeters(t_per)
                next_per += t_per
            for i, n in enumerate(self.names):
                if started is not None and t >= self.odom_stop.get(n, math.inf):
                    continue
                self._odom_w[n].write(self._odometry(i, stamp, cmd[i]))
            if started is not None:
                log_t.append(t)
                log_p.append(self.poses.copy())
                log_c.append(cmd.copy())
            held = np.nan_to_num(cmd)  # no command yet: stand still
            self.poses = np.asarray(self.vehicle.step(self.poses, held, dt), dtype=float)
            k += 1
            nxt += dt
            wait = nxt - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            else:
                nxt = time.monotonic()
        return PlayerLog(
            self.names,
            np.array(log_t),
            np.array(log_p).reshape(-1, R, 3),
            np.array(log_c).reshape(-1, R, 2),
            received,
            latencies,
        )

    def _advance_perimeters(self, dt: float) -> None:
        for n, m in self._motions.items():
            if m is None or getattr(m, "is_static", False):
                continue
            s = self._samples[n]
            d = np.asarray(m.displace(s, self._t_per, dt, self._rng), dtype=float)
            self._samples[n] = s + d
        self._t_per += dt
