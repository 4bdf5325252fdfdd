"""The DDS side of the bridge: ROS 2 messages in, :class:`BridgeCore`, ROS 2 messages out.

:class:`BridgeNode` owns one Cyclone DDS participant in the configured domain and

* reads ``nav_msgs/Odometry`` from every robot's ``odom`` topic and
  ``geometry_msgs/PolygonStamped`` from every perimeter topic (best-effort readers, last
  sample kept: they match both the reliable publishers of ordinary nodes and the
  best-effort "sensor data" ones);
* at every tick of the fixed rate, hands the newest messages to the core, then writes
  ``geometry_msgs/Twist`` (or ``TwistStamped``) to every robot's ``cmd_vel`` (reliable),
  ``std_msgs/String`` to every robot's ``assignment`` topic and to the status topic, and a
  ``visualization_msgs/MarkerArray`` of the fitted perimeters (once a second and on every
  change).

Every ``status_every`` seconds it also logs the tracking error of every robot
(:func:`perimctl.bridge.core.tracking_status`, e.g. ``t = 12.00 s: tracking error red
0.03 m blue -``); that line goes to the log only, not to the status topic.

ROS 2 topic ``/a/b`` is DDS topic ``rt/a/b`` (:func:`perimctl.bridge.messages.ros_topic`).
When it stops (duration reached, SIGINT or SIGTERM), the node sends every robot a zero
command before it leaves the graph.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from .config import BridgeConfig
from .core import BridgeCore, TickOutput, tracking_status
from .messages import (
    ColorRGBA,
    Header,
    Marker,
    MarkerArray,
    Odometry,
    Point,
    PolygonStamped,
    String,
    Time,
    Twist,
    TwistStamped,
    Vector3,
    ros_topic,
)

__all__ = [
    "BridgeNode",
    "pose_of",
    "reader_qos",
    "stamp_of",
    "time_msg",
    "valid_samples",
    "writer_qos",
    "yaw_of",
]

_PALETTE = ((0.85, 0.1, 0.1), (0.1, 0.45, 0.85), (0.1, 0.65, 0.25), (0.9, 0.55, 0.0))


def valid_samples(samples: list[Any]) -> list[Any]:
    """The data samples of a ``take`` (without the invalid ones that signal lifecycle changes)."""
    return [m for m in samples if not isinstance(m, InvalidSample)]


def reader_qos() -> Qos:
    """Best effort, keep the last sample, volatile (matches reliable and best-effort writers)."""
    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1))


def writer_qos(depth: int = 10) -> Qos:
    """Reliable, keep last ``depth``, volatile: the ROS 2 default profile."""
    return Qos(
        Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(depth)
    )


def yaw_of(q: Any) -> float:
    """Heading (rad) of a unit quaternion (rotation about z of a planar pose).

    Examples
    --------
    >>> import math
    >>> from perimctl.bridge.messages import Quaternion
    >>> from perimctl.bridge.node import yaw_of
    >>> round(yaw_of(Quaternion(0.0, 0.0, math.sin(0.5), math.cos(0.5))), 12)
    1.0
    """
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_of(msg: Odometry) -> tuple[float, float, float]:
    """``(x, y, theta)`` of an odometry message.

    Examples
    --------
    >>> from perimctl.bridge.messages import Odometry
    >>> from perimctl.bridge.node import pose_of
    >>> od = Odometry()
    >>> od.pose.pose.position.x = 2.0
    >>> pose_of(od)
    (2.0, 0.0, 0.0)
    """
    p = msg.pose.pose
    return (p.position.x, p.position.y, yaw_of(p.orientation))


def stamp_of(header: Header) -> float:
    """A header stamp in seconds."""
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def time_msg(t: float) -> Time:
    """``builtin_interfaces/Time`` of ``t`` seconds (and back with :func:`stamp_of`).

    Examples
    --------
    >>> from perimctl.bridge.messages import Header
    >>> from perimctl.bridge.node import stamp_of, time_msg
    >>> time_msg(12.25)
    Time(sec=12, nanosec=250000000)
    >>> stamp_of(Header(time_msg(12.25)))
    12.25
    """
    sec = math.floor(t)
    return Time(int(sec), min(999_999_999, round((t - sec) * 1e9)))


class BridgeNode:
    """Runs a :class:`BridgeCore` on a DDS graph (see the module docstring).

    Parameters
    ----------
    config : BridgeConfig
    log : callable(str), optional
        Where status lines go (default: stderr, prefixed ``perimctl bridge:``).
    status_every : float
        Log the tracking errors every this many seconds (at the first tick from each
        multiple of it, in bridge time; 0: never).
    """

    def __init__(
        self,
        config: BridgeConfig,
        *,
        log: Callable[[str], None] | None = None,
        status_every: float = 1.0,
    ) -> None:
        self.config = config
        self.status_every = float(status_every)
        self.core = BridgeCore(config)
        self._log = log or (lambda s: print(f"perimctl bridge: {s}", file=sys.stderr, flush=True))
        dp = self.participant = DomainParticipant(config.domain_id)
        rq, wq = reader_qos(), writer_qos()
        cmd_type = TwistStamped if config.stamped else Twist

        def topic(name: str, cls: type) -> Topic:
            return Topic(dp, ros_topic(name), cls)

        self._odom = {
            r.name: DataReader(dp, topic(r.odom, Odometry), qos=rq) for r in config.robots
        }
        self._polys = {
            p.name: DataReader(dp, topic(p.topic, PolygonStamped), qos=rq)
            for p in config.perimeters
        }
        self._cmd = {
            r.name: DataWriter(dp, topic(r.cmd_vel, cmd_type), qos=wq) for r in config.robots
        }
        self._asg = {
            r.name: DataWriter(dp, topic(r.assignment, String), qos=wq) for r in config.robots
        }
        self._status = DataWriter(dp, topic(config.status_topic, String), qos=wq)
        self._markers = DataWriter(dp, topic(config.markers_topic, MarkerArray), qos=wq)
        self._t0 = time.monotonic()
        self._last_markers = -math.inf
        self._next_status = self.status_every
        self._marker_ids: tuple[str, ...] = ()
        self._last_asg: dict[str, str | None] = {}
        self.ticks = 0
        #: every status line with its bridge time (s)
        self.messages: list[tuple[float, str]] = []
        self.late_ticks = 0
        self.tick_seconds: list[float] = []

    def now(self) -> float:
        """Bridge time: seconds since the node started."""
        return time.monotonic() - self._t0

    # ------------------------------------------------------------------ one tick

    def _read(self, now: float) -> None:
        for name, reader in self._odom.items():
            msgs = valid_samples(reader.take(N=64))
            if msgs:
                m = msgs[-1]
                self.core.odometry(name, pose_of(m), stamp=stamp_of(m.header), now=now)
        for name, reader in self._polys.items():
            msgs = valid_samples(reader.take(N=16))
            if msgs:
                pts = msgs[-1].polygon.points
                self.core.perimeter(name, [(p.x, p.y) for p in pts], now=now)

    def _twist(self, v: float, w: float, stamp: float) -> Twist | TwistStamped:
        tw = Twist(Vector3(v, 0.0, 0.0), Vector3(0.0, 0.0, w))
        if self.config.stamped:
            return TwistStamped(Header(time_msg(stamp), "base_link"), tw)
        return tw

    def _publish(self, out: TickOutput) -> None:
        for name, (v, w) in out.commands.items():
            self._cmd[name].write(self._twist(v, w, out.stamps.get(name, 0.0)))
        for msg in out.messages:
            self._log(f"t = {out.t:.2f} s: {msg}")
            self.messages.append((out.t, msg))
            self._status.write(String(msg))
        if self.status_every > 0 and out.t >= self._next_status:
            line = tracking_status(out.errors, self.config.robot_names)
            self._log(f"t = {out.t:.2f} s: tracking error {line}")
            self._next_status = (math.floor(out.t / self.status_every) + 1) * self.status_every
        periodic = out.t - self._last_markers >= 1.0
        if out.assignment != self._last_asg or periodic:
            for name, pid in out.assignment.items():
                self._asg[name].write(String(pid or ""))
            self._last_asg = dict(out.assignment)
        ids = tuple(out.perimeters)
        if periodic or ids != self._marker_ids:
            self._markers.write(self.markers(out))
            self._last_markers, self._marker_ids = out.t, ids

    def markers(self, out: TickOutput) -> MarkerArray:
        """Line strips of the fitted perimeters (after a ``DELETEALL`` of the old ones)."""
        header = Header(time_msg(time.time()), self.config.frame_id)
        ms = [Marker(header=header, ns="perimeters", action=Marker.DELETEALL)]
        for k, (pid, per) in enumerate(out.perimeters.items()):
            c = np.asarray(per.calculated_samples)
            c = c[:: max(1, len(c) // 200)]
            pts = [Point(float(x), float(y), 0.0) for x, y in c] + [
                Point(float(c[0, 0]), float(c[0, 1]), 0.0)
            ]
            r, g, b = _PALETTE[k % len(_PALETTE)]
            ms.append(
                Marker(
                    header=header,
                    ns="perimeters",
                    id=k,
                    type=Marker.LINE_STRIP,
                    action=Marker.ADD,
                    scale=Vector3(0.05, 0.0, 0.0),
                    color=ColorRGBA(r, g, b, 1.0),
                    points=pts,  # type: ignore[arg-type]  # (an IDL sequence is a list)
                    text=pid,
                )
            )
        return MarkerArray(ms)  # type: ignore[arg-type]

    def stop_robots(self) -> None:
        """Send every configured robot a zero command."""
        for w in self._cmd.values():
            w.write(self._twist(0.0, 0.0, time.time()))

    def spin(
        self, *, duration: float | None = None, stop: Callable[[], bool] | None = None
    ) -> None:
        """Tick at the configured rate until ``duration`` s have passed or ``stop()`` is true."""
        dt = self.config.dt
        nxt = self.now()
        try:
            while True:
                now = self.now()
                if duration is not None and now >= duration:
                    break
                if stop is not None and stop():
                    break
                t0 = time.perf_counter()
                self._read(now)
                out = self.core.tick(now)
                self._publish(out)
                self.tick_seconds.append(time.perf_counter() - t0)
                self.ticks += 1
                nxt += dt
                wait = nxt - self.now()
                if wait < -dt:  # more than a tick behind: do not burst to catch up
                    self.late_ticks += 1
                    nxt = self.now()
                elif wait > 0:
                    time.sleep(wait)
        finally:
            self.stop_robots()
