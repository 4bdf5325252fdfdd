"""``perimctl simulate`` and ``perimctl scenarios``.

Examples
--------
>>> from perimctl.cli import main
>>> main(["scenarios"])  # doctest: +ELLIPSIS
collision_course ...
0
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from .._io import atomic_directory, atomic_path, atomic_write_text

__all__: list[str] = []


class _ProgressBar:
    """A minimal text progress bar on a terminal stream (silent elsewhere)."""

    def __init__(
        self, stream: TextIO, *, label: str, width: int = 30, min_interval: float = 0.1
    ) -> None:
        self.stream = stream
        self.label = label
        self.width = width
        self.min_interval = min_interval
        self._last = -1.0
        self._start = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if done < total and now - self._last < self.min_interval:
            return
        self._last = now
        frac = done / total if total else 1.0
        n = round(self.width * frac)
        bar = "#" * n + "-" * (self.width - n)
        self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}% {now - self._start:6.1f} s")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


#: The files of a result folder, written and replaced together.
RESULT_FILES = ("log.npz", "summary.json", "trajectory.png")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    scenario = scenario.with_overrides(
        seed=args.seed, duration=args.duration, transit=args.transit
    )
    from .world import World

    world = World(scenario)  # everything is validated before DIR is created
    mcap = _mcap_target(args)
    out = Path(args.out) if args.out is not None else Path("runs") / scenario.name
    progress = None
    if sys.stderr.isatty():
        progress = _ProgressBar(sys.stderr, label=scenario.name)
    with atomic_directory(out, owned=RESULT_FILES) as stage:  # --out checked before the run
        result = world.run(progress=progress)
        summary = _write_result_set(result, stage)
    if mcap is not None:
        from ..recording import write_mcap

        write_mcap(mcap, result)
    print(
        f"{scenario.name}: {summary['duration']:g} s simulated in {summary['wall_time_s']:.2f} s "
        f"({len(summary['events'])} events) -> {out}"
    )
    return 0


def _write_result_set(result: Any, folder: Path) -> dict[str, Any]:
    """Write ``log.npz``, ``trajectory.png`` and ``summary.json`` into ``folder``; the summary."""
    import matplotlib

    result.save(folder / "log.npz")
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7))
    result.plot(ax)
    try:
        with atomic_path(folder / "trajectory.png") as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    summary: dict[str, Any] = result.summary()
    atomic_write_text(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def _mcap_target(args: argparse.Namespace) -> Path | None:
    """The ``--mcap`` file, checked before the run (None without the option)."""
    if getattr(args, "mcap", None) is None:
        return None
    from ..recording._cli import check_target

    return check_target("--mcap", args.mcap)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from .scenario import list_scenarios

    items = list_scenarios()
    width = max((len(n) for n in items), default=0)
    for name, desc in items.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` and ``scenarios`` commands to the ``perimctl`` parser."""
    p = subparsers.add_parser(
        "simulate",
        help="run a scenario (built-in name or .toml path)",
        description=(
            "Run a scenario and write log.npz, trajectory.png and summary.json into DIR. "
            "DIR is checked before the run; the three files appear (or replace a previous "
            "run's) together, so an interrupted run leaves the previous set or none."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    p.add_argument(
        "--out", metavar="DIR", default=None, help="output directory (default: runs/<name>/)"
    )
    p.add_argument("--seed", metavar="N", type=int, default=None, help="override simulation.seed")
    p.add_argument(
        "--duration", metavar="S", type=float, default=None, help="override simulation.duration (s)"
    )
    p.add_argument(
        "--transit", metavar="MODE", default=None,
        help="override navigation.transit: straight (the thesis) or hazard_aware",
    )  # fmt: skip
    p.add_argument(
        "--mcap", metavar="FILE", default=None, help="also write an MCAP recording (Foxglove)"
    )
    p.set_defaults(func=_cmd_simulate)

    s = subparsers.add_parser(
        "scenarios", help="list the built-in scenarios", description="List the built-in scenarios."
    )
    s.set_defaults(func=_cmd_scenarios)
