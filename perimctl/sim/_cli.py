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
from pathlib import Path
from typing import Any

from .._io import atomic_directory, atomic_path, atomic_write_text

__all__: list[str] = []


#: The files of a result folder, written and replaced together.
RESULT_FILES = ("log.npz", "summary.json", "trajectory.png")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    scenario = scenario.with_overrides(
        seed=args.seed, duration=args.duration, transit=args.transit
    )
    from .world import World

    world = World.from_scenario(scenario)  # everything is validated before DIR is created
    out = Path(args.out) if args.out is not None else Path("runs") / scenario.name
    mcap = _mcap_target(args, out)  # (--out is checked on entering atomic_directory)
    from .progress import SimulationProgress

    with (
        atomic_directory(out, owned=RESULT_FILES) as stage,  # --out checked before the run
        SimulationProgress(
            duration=world.duration, label=scenario.name, enabled=args.progress
        ) as progress,
    ):
        result = world.run(progress=progress)
        progress.close()
        summary = _write_result_set(result, stage)
    if mcap is not None:
        from ..recording import write_mcap

        write_mcap(mcap, result)
    print(
        f"{scenario.name}: {summary['duration']:g} s simulated in {summary['wall_time_s']:.2f} s "
        f"({len(summary['events'])} events) -> {out}"
    )
    for line in _stall_lines(world):
        print(line)
    return 0


def _stall_lines(world: Any) -> list[str]:
    """One line per ``"stalled"`` report of the world's transit planner (its ``reports``:
    :class:`perimctl.navigation.planning.TransitReport`), in the order met."""
    from ..navigation import HazardAwareTransit
    from ..navigation.fleet import HazardAwareFleetTransit

    names = world.team.names
    transit = world.transit
    if isinstance(transit, HazardAwareFleetTransit):  # (a fleet's wraps the planner)
        planner = transit.planner
    elif isinstance(transit, HazardAwareTransit):
        planner = transit
    else:  # only the hazard-aware planner reports stalls
        return []
    held = f" for {planner.stall_time:g} s"
    lines = []
    for rep in transit.reports:
        if rep.kind != "stalled":
            continue
        who = names[rep.robot] if 0 <= rep.robot < len(names) else f"robot {rep.robot}"
        pos = rep.position
        where = "" if pos is None else f" at ({pos[0]:.2f}, {pos[1]:.2f})"
        when = "" if rep.time is None else f" (t = {rep.time:g} s)"
        target = f" on its way to {rep.target}" if rep.target else ""
        lines.append(
            f"transit: {who} stood still{held}{where}{target}{when}; its path was replanned"
        )
    return lines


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
    text = json.dumps(result.json_summary(summary), indent=2, allow_nan=False)
    atomic_write_text(folder / "summary.json", text + "\n")
    return summary


def _mcap_target(args: argparse.Namespace, out: Path) -> Path | None:
    """The ``--mcap`` file, checked before the run (None without the option).

    The check of every recording target (:func:`perimctl.recording._cli.check_target`:
    suffix, a writable directory, no folder), and the file may not lie in the result
    folder ``out``, which holds the result set only and is replaced as a whole.
    """
    if getattr(args, "mcap", None) is None:
        return None
    from ..errors import InputError
    from ..recording._cli import check_target

    target = check_target("--mcap", args.mcap)
    if target.absolute().parent.resolve() == out.absolute().resolve():
        raise InputError(
            "--mcap", f"{args.mcap!r} lies in the result folder {str(out)!r}: write it elsewhere"
        )
    return target


def _cmd_warmup(args: argparse.Namespace) -> int:
    from .precompile import warmup

    def said(name: str) -> None:
        print(f"warmup: {name}", file=sys.stderr, flush=True)

    report = warmup(duration=args.duration, progress=None if args.quiet else said)
    print(f"perimctl warmup: {report}")
    return 0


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
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="a progress bar on stderr: simulated time, real-time factor, time left "
        "(default: only when stderr is a terminal)",
    )
    p.set_defaults(func=_cmd_simulate)

    w = subparsers.add_parser(
        "warmup",
        help="compile and cache every kernel, so the first simulation runs at full speed",
        description=(
            "Simulate every built-in scenario for a few seconds and call the public array "
            "functions, so numba compiles every kernel once and caches it on disk; later "
            "processes load the cache. make venv runs it after installing."
        ),
    )
    w.add_argument(
        "--duration", metavar="S", type=float, default=3.0,
        help="simulated seconds of each scenario (default 3)",
    )  # fmt: skip
    w.add_argument("--quiet", action="store_true", help="print only the final line")
    w.set_defaults(func=_cmd_warmup)

    s = subparsers.add_parser(
        "scenarios", help="list the built-in scenarios", description="List the built-in scenarios."
    )
    s.set_defaults(func=_cmd_scenarios)
