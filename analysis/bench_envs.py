"""Learning environments: throughput and overhead over a bare ``World.step()`` loop.

For each scene the same simulator steps are timed three ways, each on its own world built
from the same scenario:

* **bare** -- ``World.step(commands=C)`` with a fixed ``(R, 2)`` command array (the loop an
  RL library would write around the simulator itself);
* **parallel** -- :class:`perimctl.envs.PerimeterParallelEnv` at the control level,
  ``env.step(actions)`` with a dict of per-agent actions (observations, masks, rewards
  and infos built every step);
* **gymnasium** -- :class:`perimctl.envs.PerimeterEnv` for the whole team, one ``(R, 2)``
  action.

``C`` is what the environments make of their action (the same arithmetic, on their own
bounds), so the three worlds execute the same commands and follow the same trajectories
(checked at the end: the poses of the three worlds must be equal, bit for bit) -- every
case does the same simulator work, and the difference is the environment's own cost. The
command turns every robot on a circle of about 1.3 m, so the scene stays the same over the
run.

Timing: after an untimed warm-up, ``--rounds`` rounds; in each round every case runs one
block of ``--steps`` steps, in an order that rotates from round to round (a machine whose
speed drifts, or another process that takes the CPU for a while, affects each case alike
over the rounds). A block is a whole number of perimeter updates and idleness
observations (20 steps by default: 4 updates, 1 observation), and all worlds are at the
same step when a round starts, so each case's block has the same simulator work. Per case
the median time of a step over the rounds, agent-steps per second, and the ratio to the
bare loop *of the same round*: its median and its spread (quartiles and extremes) over
the rounds. ``--clock thread`` times the CPU time of the main thread instead (the time
other processes take the CPU is left out; numba's refit threads are not counted).

Scenes: the benchmark grid of ``analysis/bench_simulation.py`` at 64 robots (48 dynamic
perimeters, refitted every 0.25 s) and the same grid with static perimeters (no refits:
the environment's own cost is then the larger share).

``--parts`` times instead where each environment's step goes: its parts (the world's
step, the features kernel, the rest of the observation, the world's boundary idleness and
its stacking, the reward, the rest of the control step, and for PettingZoo the actions and
the per-agent dicts), each wrapped and timed in place, per step and as a share of the bare
step of the same round.

Usage::

    .venv/bin/python analysis/bench_envs.py [--robots 64] [--steps 20] [--rounds 60]
        [--clock wall|thread] [--parts] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np

import perimctl as pc
from perimctl.envs import PerimeterEnv, PerimeterParallelEnv

BARE = "bare World.step"


CLOCKS = {"wall": time.perf_counter, "thread": time.thread_time}


def _time(step: Callable[[], object], n: int, clock: Callable[[], float]) -> float:
    t0 = clock()
    for _ in range(n):
        step()
    return (clock() - t0) / n


def _quantiles(x: list[float]) -> tuple[float, float, float, float, float]:
    """Lowest, first quartile, median, third quartile, highest."""
    if len(x) < 2:
        return x[0], x[0], x[0], x[0], x[0]
    q1, q2, q3 = statistics.quantiles(x, n=4, method="inclusive")
    return min(x), q1, q2, q3, max(x)


def bench(robots: int, steps: int, rounds: int, dynamic: bool, *, clock: str = "wall",
          warmup: int = 40) -> dict:  # fmt: skip
    sc = pc.grid_scenario(robots, duration=3600.0, dynamic=dynamic)
    world = pc.World.from_scenario(sc)
    world.reset()
    par = PerimeterParallelEnv(sc, level="control")
    gym = PerimeterEnv(sc, level="control")
    par.reset()
    gym.reset()
    # full speed forward is 1.0, no turn 0.0: (0.5, 0.5) is 3/4 of the speed range and 3/4
    # of the turn-rate range from their lowest (0.25 m/s, pi/16 rad/s for a unicycle)
    act = np.full((robots, 2), 0.5, dtype=np.float32)
    acts = {a: act[i] for i, a in enumerate(par.possible_agents)}
    lo, hi = par.core.cmd_lo, par.core.cmd_hi  # (the environment's own bounds)
    cmd = lo + (np.clip(act.astype(float), -1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
    cases: dict[str, Callable[[], object]] = {
        BARE: lambda: world.step(commands=cmd),
        "PettingZoo parallel": lambda: par.step(acts),
        "Gymnasium (team)": lambda: gym.step(act),
    }
    tick = CLOCKS[clock]
    for f in cases.values():  # untimed: kernels loaded, caches warm
        _time(f, warmup, tick)
    per: dict[str, list[float]] = {k: [] for k in cases}
    names = list(cases)
    for r in range(rounds):
        order = names[r % len(names) :] + names[: r % len(names)]
        for k in order:
            per[k].append(_time(cases[k], steps, tick))
    poses = [world.state.poses, par.world.state.poses, gym.world.state.poses]
    same = all(np.array_equal(poses[0], p) for p in poses[1:])
    if not same:
        raise RuntimeError("the three worlds diverged: the cases did not do the same work")
    out = {}
    for k in cases:
        ratios = [t / b for t, b in zip(per[k], per[BARE], strict=True)]
        t = statistics.median(per[k])
        out[k] = {"step_us": t * 1e6, "agent_steps_per_s": robots / t,
                  "vs_bare": statistics.median(ratios),
                  "vs_bare_spread": _quantiles(ratios)}  # fmt: skip
    return out


def _timed(acc: dict[str, float], name: str, f: Callable[..., Any]) -> Callable[..., Any]:
    """``f``, adding its elapsed time to ``acc[name]``."""

    def g(*args: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return f(*args, **kw)
        finally:
            acc[name] += time.perf_counter() - t0

    return g


def parts(robots: int, steps: int, rounds: int, dynamic: bool, warmup: int = 40) -> dict:
    """Where a step of each environment goes beyond the bare loop: its parts timed in place
    (each wrapped, in sequence, the caches as a training loop leaves them), per step, with
    a bare world's step in the same rounds (wall clock; the wrappers add about 0.3 us
    each)."""
    import perimctl.envs._core as core_mod
    import perimctl.envs.observation as obs_mod
    import perimctl.envs.parallel as par_mod

    sc = pc.grid_scenario(robots, duration=3600.0, dynamic=dynamic)
    world = pc.World.from_scenario(sc)
    world.reset()
    par = PerimeterParallelEnv(sc, level="control")
    gym = PerimeterEnv(sc, level="control")
    act = np.full((robots, 2), 0.5, dtype=np.float32)
    acts = {a: act[i] for i, a in enumerate(par.possible_agents)}
    lo, hi = par.core.cmd_lo, par.core.cmd_hi
    cmd = lo + (np.clip(act.astype(float), -1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
    acc: dict[str, float] = defaultdict(float)
    patched = {(core_mod, "idleness_rows"): "idleness stacking",
               (core_mod, "reward_rate"): "reward", (core_mod, "observe"): "observe",
               (obs_mod, "features"): "features kernel",
               (par_mod, "_float_rows"): "actions to one array"}  # fmt: skip
    saved = {key: getattr(*key) for key in patched}
    labels = [*patched.values(), "world step", "World.boundary_idleness", "step_control",
              "observation dicts", "info dicts"]  # fmt: skip
    for env in (par, gym):
        env.reset()
        c = env.core
        c.world.step = _timed(acc, "world step", c.world.step)
        c.world.boundary_idleness = _timed(
            acc, "World.boundary_idleness", c.world.boundary_idleness
        )
        c.step_control = _timed(acc, "step_control", c.step_control)
    par._observations = _timed(acc, "observation dicts", par._observations)  # type: ignore[method-assign]
    par._infos = _timed(acc, "info dicts", par._infos)  # type: ignore[method-assign]
    cases: dict[str, Callable[[], object]] = {
        BARE: lambda: world.step(commands=cmd),
        "PettingZoo parallel": lambda: par.step(acts),
        "Gymnasium (team)": lambda: gym.step(act),
    }
    per: dict[str, list[dict[str, float]]] = {k: [] for k in cases}
    try:
        for (module, name), label in patched.items():
            setattr(module, name, _timed(acc, label, saved[module, name]))
        for f in cases.values():
            _time(f, warmup, time.perf_counter)
        names = list(cases)
        for r in range(rounds):
            for k in names[r % len(names) :] + names[: r % len(names)]:
                acc.clear()
                total = _time(cases[k], steps, time.perf_counter)
                per[k].append({"total": total, **{n: acc[n] / steps for n in labels}})
    finally:
        for (module, name), f in saved.items():
            setattr(module, name, f)
    bare = [r["total"] for r in per[BARE]]
    out: dict[str, dict[str, tuple[float, float]]] = {}
    for k in list(cases)[1:]:
        rows = []
        for r in per[k]:
            inner = (r["world step"] + r["World.boundary_idleness"] + r["idleness stacking"]
                     + r["reward"] + r["observe"])  # fmt: skip
            d = {
                "world step": r["world step"],
                "features kernel": r["features kernel"],
                "observe(), the rest": r["observe"] - r["features kernel"],
                "World.boundary_idleness": r["World.boundary_idleness"],
                "idleness stacking": r["idleness stacking"],
                "reward": r["reward"],
                "command scaling, the rest of step_control": r["step_control"] - inner,
            }
            if k == "PettingZoo parallel":
                d["actions to one array"] = r["actions to one array"]
                d["observation dicts"] = r["observation dicts"]
                d["info dicts"] = r["info dicts"]
            d["the rest of env.step"] = (
                r["total"]
                - r["step_control"]
                - sum(r[n] for n in ("actions to one array", "observation dicts", "info dicts"))
            )
            rows.append(d)
        out[k] = {n: (statistics.median(d[n] for d in rows) * 1e6,
                      statistics.median(d[n] / b for d, b in zip(rows, bare, strict=True)))
                  for n in rows[0]}  # fmt: skip
    out[BARE] = {"world step": (statistics.median(bare) * 1e6, 1.0)}
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, default=64)
    p.add_argument("--steps", type=int, default=20,
                   help="steps per case and round (a multiple of 20)")  # fmt: skip
    p.add_argument("--rounds", type=int, default=60)
    p.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                   help="wall: elapsed time; thread: CPU time of this thread (leaves out the "
                        "time other processes take the CPU)")  # fmt: skip
    p.add_argument("--parts", action="store_true",
                   help="time the parts of each environment step instead (wall clock)")  # fmt: skip
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    if a.steps <= 0 or a.steps % 20 or a.rounds <= 0:
        p.error("--steps must be a positive multiple of 20 and --rounds positive")
    if a.parts:
        split = {"dynamic grid": parts(a.robots, a.steps, a.rounds, True),
                 "static grid": parts(a.robots, a.steps, a.rounds, False)}  # fmt: skip
        if a.json:
            print(json.dumps(split, indent=2))
            return 0
        print(f"{a.robots} robots, {a.rounds} rounds of {a.steps} steps per case, wall clock "
              "(medians per step; share: of the bare step of the same round)")  # fmt: skip
        for scene, cases in split.items():
            for case, rows in cases.items():
                print(f"{scene} / {case}")
                for n, (us, share) in rows.items():
                    print(f"  {n:44} {us:8.1f} us {100 * share:6.1f} %")
        return 0
    result = {
        "dynamic grid": bench(a.robots, a.steps, a.rounds, True, clock=a.clock),
        "static grid": bench(a.robots, a.steps, a.rounds, False, clock=a.clock),
    }
    if a.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{a.robots} robots, {a.rounds} rounds of {a.steps} steps per case, {a.clock} clock "
          "(medians; vs bare: median [quartiles] (extremes) over the rounds)")  # fmt: skip
    print(f"{'scene':14} {'case':22} {'step us':>9} {'agent-steps/s':>14}  vs bare")
    for scene, cases in result.items():
        for k, v in cases.items():
            lo, q1, _, q3, hi = v["vs_bare_spread"]
            print(f"{scene:14} {k:22} {v['step_us']:9.0f} {v['agent_steps_per_s']:14.0f}  "
                  f"{v['vs_bare']:.2f} [{q1:.2f}-{q3:.2f}] ({lo:.2f}-{hi:.2f})")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
