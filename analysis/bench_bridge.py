"""Latency of the live loop: from an odometry message to the command it causes.

Runs ``perimctl bridge`` (a subprocess, ``stamped = true``: every ``TwistStamped`` carries
the stamp of the odometry it was computed from) against ``N`` simulated unicycles
(:class:`perimctl.bridge.player.RobotPlayer`, this process) over Cyclone DDS on 127.0.0.1
only, in a random domain. The latency of a command is its arrival time minus the stamp of
the odometry message it was computed from (same machine, same clock), counted once per
odometry message and robot. It includes the wait for the bridge's next tick (the command
rate is fixed: on average half a period), the pipeline step and the DDS transport both
ways. The bridge's own compute time per tick is read from its last status line.

    python analysis/bench_bridge.py [--robots 4] [--duration 20] [--rate 20] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def scene(n: int) -> str:
    """``n`` robots on a ring of radius 3.5 around a circle of radius 2 (facing it)."""
    lines = ["# bench: robots around one circle", "[simulation]", "duration = 60.0", "dt = 0.05"]
    for i in range(n):
        a = 2 * math.pi * i / n
        lines += [
            "[[robots]]",
            f'name = "r{i}"',
            f"pose = [{3.5 * math.cos(a):.6f}, {3.5 * math.sin(a):.6f}, {a + math.pi:.6f}]",
        ]
    lines += [
        "[[perimeters]]",
        'name = "circle"',
        'shape = { kind = "circle", radius = 2.0, n = 40 }',
    ]
    return "\n".join(lines) + "\n"


def config(n: int, rate: float, domain: int) -> str:
    lines = [
        "# bench bridge",
        "[bridge]",
        f"rate = {rate}",
        f"domain_id = {domain}",
        "stamped = true",
    ]
    for i in range(n):
        lines += ["[[robots]]", f'name = "r{i}"']
    lines += ["[[perimeters]]", 'name = "circle"']
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--duration", type=float, default=20.0, help="play time (s)")
    ap.add_argument("--rate", type=float, default=20.0, help="bridge command rate (Hz)")
    ap.add_argument("--odom-rate", type=float, default=50.0, help="odometry rate (Hz)")
    ap.add_argument("--json", action="store_true", help="last line: one JSON object")
    args = ap.parse_args(argv)

    from perimctl.bridge.localhost import free_domain_id, loopback_env, loopback_uri

    os.environ["CYCLONEDDS_URI"] = loopback_uri()
    import perimctl as pc
    from perimctl.bridge import load_bridge_config
    from perimctl.bridge.player import RobotPlayer

    with tempfile.TemporaryDirectory() as d:
        dd = Path(d)
        (dd / "scene.toml").write_text(scene(args.robots))
        (dd / "bridge.toml").write_text(config(args.robots, args.rate, free_domain_id()))
        cfg = load_bridge_config(dd / "bridge.toml")
        proc = subprocess.Popen(
            [sys.executable, "-m", "perimctl", "bridge", str(dd / "bridge.toml"), "--quiet"],
            env=loopback_env(), stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            player = RobotPlayer(cfg, pc.load_scenario(dd / "scene.toml"), rate=args.odom_rate)
            log = player.run(args.duration, wait_for_commands=60.0)
        finally:
            proc.terminate()
            _, err = proc.communicate(timeout=60)
    lat = 1e3 * np.array(log.latencies)
    m = re.search(r"compute median ([\d.]+) ms, max ([\d.]+) ms, (\d+) late", err)
    out = {
        "robots": args.robots,
        "rate_hz": args.rate,
        "odom_rate_hz": args.odom_rate,
        "duration_s": args.duration,
        "samples": int(lat.size),
        "latency_median_ms": float(np.median(lat)),
        "latency_p99_ms": float(np.percentile(lat, 99)),
        "latency_max_ms": float(lat.max()),
        "half_period_ms": 500.0 / args.rate,
        "tick_compute_median_ms": float(m.group(1)) if m else None,
        "tick_compute_max_ms": float(m.group(2)) if m else None,
        "late_ticks": int(m.group(3)) if m else None,
    }
    print(
        f"{args.robots} robots, bridge at {args.rate:g} Hz, odometry at {args.odom_rate:g} Hz, "
        f"{args.duration:g} s: {lat.size} odometry -> command latencies"
    )
    print(
        f"  median {out['latency_median_ms']:.1f} ms, p99 {out['latency_p99_ms']:.1f} ms, "
        f"max {out['latency_max_ms']:.1f} ms "
        f"(half a command period: {out['half_period_ms']:.1f} ms)"
    )
    if m:
        print(
            f"  bridge tick compute: median {m.group(1)} ms, max {m.group(2)} ms, "
            f"{m.group(3)} late ticks"
        )
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
