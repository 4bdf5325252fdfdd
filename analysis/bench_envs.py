"""Learning environments: throughput and overhead over a bare ``World.step()`` loop.

For each scene the same simulator steps are timed three ways, in turn within every round
(so a machine whose speed drifts affects each alike):

* **bare** -- ``World.step(commands=C)`` with a fixed ``(R, 2)`` command array (the loop an
  RL library would write around the simulator itself);
* **parallel** -- :class:`perimctl.envs.PerimeterParallelEnv` at the control level,
  ``env.step(actions)`` with a dict of per-agent actions (observations, masks, rewards
  and infos built every step);
* **gymnasium** -- :class:`perimctl.envs.PerimeterEnv` for the whole team, one ``(R, 2)``
  action.

Scenes: the benchmark grid of ``analysis/bench_simulation.py`` at 64 robots (48 dynamic
perimeters, refitted every 0.25 s) and the same grid with static perimeters (no refits:
the environment's own cost is then the larger share). Prints per case the median time of
a step, agent-steps per second and the ratio to the bare loop of the same round.

Usage::

    .venv/bin/python analysis/bench_envs.py [--robots 64] [--steps 200] [--rounds 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

import perimctl as pc
from perimctl.envs import PerimeterEnv, PerimeterParallelEnv


def _time(step, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    return (time.perf_counter() - t0) / n


def bench(robots: int, steps: int, rounds: int, dynamic: bool) -> dict:
    sc = pc.grid_scenario(robots, duration=3600.0, dynamic=dynamic)
    world = pc.World(sc)
    world.reset()
    par = PerimeterParallelEnv(sc, level="control")
    gym = PerimeterEnv(sc, level="control")
    par.reset()
    gym.reset()
    cmd = np.zeros((robots, 2))
    cmd[:, 0] = 0.2  # forward at 40 % of v_max, straight: the same load for the three
    act = np.zeros((robots, 2), dtype=np.float32)
    act[:, 0] = 0.4  # the same command in [-1, 1]: v = -0.5 + (0.4 + 1) 0.5 = 0.2 m/s
    acts = {a: act[i] for i, a in enumerate(par.possible_agents)}
    cases = {
        "bare World.step": lambda: world.step(commands=cmd),
        "PettingZoo parallel": lambda: par.step(acts),
        "Gymnasium (team)": lambda: gym.step(act),
    }
    for f in cases.values():  # untimed: kernels loaded, caches warm
        _time(f, 20)
    per: dict[str, list[float]] = {k: [] for k in cases}
    ratio: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(rounds):
        times = {k: _time(f, steps) for k, f in cases.items()}
        for k, t in times.items():
            per[k].append(t)
            ratio[k].append(t / times["bare World.step"])
    out = {}
    for k in cases:
        t = statistics.median(per[k])
        out[k] = {"step_us": t * 1e6, "agent_steps_per_s": robots / t,
                  "vs_bare": statistics.median(ratio[k])}  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, default=64)
    p.add_argument("--steps", type=int, default=200, help="steps per case and round")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    result = {
        "dynamic grid": bench(a.robots, a.steps, a.rounds, True),
        "static grid": bench(a.robots, a.steps, a.rounds, False),
    }
    if a.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{a.robots} robots, {a.steps} steps x {a.rounds} rounds (medians)")
    print(f"{'scene':14} {'case':22} {'step us':>9} {'agent-steps/s':>14} {'vs bare':>8}")
    for scene, cases in result.items():
        for k, v in cases.items():
            print(f"{scene:14} {k:22} {v['step_us']:9.0f} {v['agent_steps_per_s']:14.0f} "
                  f"{v['vs_bare']:8.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
