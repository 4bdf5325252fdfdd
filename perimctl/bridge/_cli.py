"""``perimctl bridge`` and ``perimctl bridge-play``.

Examples
--------
>>> from perimctl.cli import main
>>> main(["bridge", "missing.toml"])  # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .config import BridgeConfig

__all__: list[str] = []


def _need_dds(command: str) -> None:
    from ..errors import InputError

    try:
        import cyclonedds  # noqa: F401
    except ImportError:
        raise InputError(command, "needs Cyclone DDS: pip install 'perimctl[ros]'") from None


def _loopback(args: argparse.Namespace) -> str:
    """With ``--loopback``, DDS on 127.0.0.1 for this process (before any participant)."""
    if not args.loopback:
        return ""
    from .localhost import use_loopback

    use_loopback()
    return ", DDS on 127.0.0.1 only"


def _check_bridge_options(args: argparse.Namespace) -> None:
    """Check every option of ``perimctl bridge`` (one line naming it), before any work.

    The shared validators of :mod:`perimctl._validate` (finite, in range) and the check
    of every recording target (:func:`perimctl.recording._cli.check_target`).
    """
    from .._validate import MAX_TIME, bounded, optional

    optional(bounded, "--duration", args.duration, gt=0, le=MAX_TIME)
    optional(bounded, "--idle-exit", args.idle_exit, gt=0, le=MAX_TIME)
    bounded("--status-every", args.status_every, ge=0, le=MAX_TIME)
    _check_domain(args.domain)
    if args.mcap is not None:
        from ..recording._cli import check_target

        check_target("--mcap", args.mcap)


def _check_play_options(args: argparse.Namespace) -> None:
    """Check every option of ``perimctl bridge-play`` (one line naming it), before any work."""
    from .._validate import MAX_RATE, MAX_TIME, bounded

    bounded("--duration", args.duration, gt=0, le=MAX_TIME)
    bounded("--rate", args.rate, gt=0, le=MAX_RATE)
    bounded("--wait", args.wait, ge=0, le=MAX_TIME)
    _check_domain(args.domain)


def _check_domain(domain: int | None) -> None:
    """Check ``--domain`` (a DDS domain, 0-232) when it is given."""
    from .._validate import integer

    if domain is not None:
        integer("--domain", domain, ge=0, le=232)


def _cmd_bridge(args: argparse.Namespace) -> int:
    from .config import load_bridge_config

    _check_bridge_options(args)  # options, then the configuration, then the graph
    cfg = load_bridge_config(args.config)  # validated before anything joins the graph
    if args.domain is not None:
        cfg = _with_domain(cfg, args.domain)
    where = _loopback(args)  # (before the node's participant, the process's first)
    _need_dds("bridge")
    from .node import BridgeNode

    node = BridgeNode(
        cfg, log=None if not args.quiet else (lambda s: None), status_every=args.status_every
    )
    stopping = {"now": False}

    def _stop(signum: int, frame: object) -> None:
        stopping["now"] = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    print(
        f"perimctl bridge: domain {cfg.domain_id}, {len(cfg.robots)} robots, "
        f"{len(cfg.perimeters)} perimeter inputs, {cfg.rate:g} Hz{where}",
        file=sys.stderr,
        flush=True,
    )

    def _stop_now() -> bool:
        if stopping["now"]:
            return True
        last = node.core.last_active
        idle = args.idle_exit
        return idle is not None and last is not None and node.now() - last > idle

    node.spin(duration=args.duration, stop=_stop_now)
    if args.mcap is not None:
        from ..recording import write_mcap

        segments = node.core.segments
        if segments:
            write_mcap(args.mcap, segments, messages=node.messages)
        else:
            print(
                f"perimctl bridge: no robot and perimeter ran together: nothing recorded, "
                f"{args.mcap} not written",
                file=sys.stderr,
            )
    ticks = node.tick_seconds
    if ticks:
        import numpy as np

        print(
            f"perimctl bridge: {node.ticks} ticks, compute median {1e3 * np.median(ticks):.2f} ms, "
            f"max {1e3 * max(ticks):.2f} ms, {node.late_ticks} late, "
            f"{node.core.rebuilds} allocations",
            file=sys.stderr,
        )
    return 0


def _with_domain(cfg: BridgeConfig, domain: int) -> BridgeConfig:
    """``cfg`` with ``--domain`` (checked by :func:`_check_domain`)."""
    import dataclasses

    _check_domain(domain)
    return dataclasses.replace(cfg, domain_id=domain)


def _cmd_play(args: argparse.Namespace) -> int:
    from ..sim.scenario import load_scenario
    from .config import _builtin_scenario, load_bridge_config

    _check_play_options(args)  # options, then the configuration, then the graph
    cfg = load_bridge_config(args.config)
    if args.domain is not None:
        cfg = _with_domain(cfg, args.domain)
    scenario = args.scenario
    if scenario is None:
        if not _builtin_scenario(args.config):
            from ..errors import InputError

            raise InputError(
                "SCENARIO", "missing (it may be left out only when CONFIG is a built-in scenario)"
            )
        scenario = args.config
    sc = load_scenario(scenario)
    where = _loopback(args)  # (before the player's participant, the process's first)
    _need_dds("bridge-play")
    from .player import RobotPlayer

    player = RobotPlayer(cfg, sc, rate=args.rate)
    print(
        f"perimctl bridge-play: domain {cfg.domain_id}, {len(player.names)} robots of "
        f"{sc.name}{where}; waiting up to {args.wait:g} s for the bridge's commands",
        file=sys.stderr,
        flush=True,
    )
    try:
        log = player.run(args.duration, wait_for_commands=args.wait)
    except TimeoutError as err:
        print(f"perimctl bridge-play: error: {err} (is a bridge running in domain "
              f"{cfg.domain_id}?)", file=sys.stderr)  # fmt: skip
        return 1
    print(
        f"perimctl bridge-play: {len(log.time)} steps of {len(log.names)} robots", file=sys.stderr
    )
    return 0


_LOOPBACK_HELP = (
    "keep DDS on this machine: sets CYCLONEDDS_URI to a loopback-only configuration "
    "(127.0.0.1, no multicast, unicast discovery of local peers) before joining the graph; "
    "give it to every perimctl process of the run (and export the same CYCLONEDDS_URI for "
    "other local ROS 2 nodes); refused (exit 2) if CYCLONEDDS_URI is already set to "
    "anything else: unset it, or drop --loopback to use it"
)
_CONFIG_HELP = (
    "bridge configuration file, or a built-in scenario name (its robots and perimeters on "
    "the default topics, rate 1/dt, domain 0)"
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bridge`` and ``bridge-play`` commands to the ``perimctl`` parser."""
    p = subparsers.add_parser(
        "bridge",
        help="run the pipeline on a ROS 2 graph over DDS (odometry in, cmd_vel out)",
        description=(
            "Join a ROS 2 graph over DDS, subscribe to the robots' odometry and the perimeter "
            "samples, and publish velocity commands at a fixed rate "
            "(see the guide page docs/guide/bridge.md)."
        ),
    )
    p.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP)
    p.add_argument("--duration", metavar="S", type=float, default=None, help="stop after S seconds")
    p.add_argument(
        "--domain", metavar="ID", type=int, default=None, help="override bridge.domain_id"
    )
    p.add_argument("--mcap", metavar="FILE", default=None, help="record the run to an MCAP file")
    p.add_argument(
        "--idle-exit",
        metavar="S",
        type=float,
        default=None,
        help="stop when no robot has been active for S seconds (after the first one)",
    )
    p.add_argument(
        "--status-every",
        metavar="S",
        type=float,
        default=1.0,
        help="print every robot's tracking error every S seconds (default 1; 0: never), "
        "e.g. 'tracking error red 0.03 m blue -' ('-': not tracking a perimeter)",
    )
    p.add_argument("--loopback", action="store_true", help=_LOOPBACK_HELP)
    p.add_argument("--quiet", action="store_true", help="no status lines on stderr")
    p.set_defaults(func=_cmd_bridge)

    q = subparsers.add_parser(
        "bridge-play",
        help="play a scenario's robots and perimeters over DDS (simulated unicycles)",
        description="Simulated unicycle robots and perimeter sensors of a scenario, over DDS.",
    )
    q.add_argument(
        "config",
        metavar="CONFIG",
        help=_CONFIG_HELP.replace("configuration file", "configuration file (topics)"),
    )
    q.add_argument(
        "scenario",
        metavar="SCENARIO",
        nargs="?",
        default=None,
        help="built-in name or .toml path (default: CONFIG, if that is a built-in scenario)",
    )
    q.add_argument("--duration", metavar="S", type=float, default=30.0, help="play time (s)")
    q.add_argument("--rate", metavar="HZ", type=float, default=50.0, help="odometry rate")
    q.add_argument("--wait", metavar="S", type=float, default=30.0, help="wait for the bridge (s)")
    q.add_argument(
        "--domain", metavar="ID", type=int, default=None, help="override bridge.domain_id"
    )
    q.add_argument("--loopback", action="store_true", help=_LOOPBACK_HELP)
    q.set_defaults(func=_cmd_play)
