"""
A learning environment
======================

Roll out the thesis's allocation, the two patrol plans, a nearest-perimeter rule and random
choices on one PettingZoo environment (task level), and print their returns. A learned
policy plugs in the same way: any object with ``act(observations, infos)``. The
environments need the ``rl`` extra (``pip install 'perimctl[rl]'``).

Run it with ``python examples/08_learning_env.py [OUT_DIR]``.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from _common import check, out_dir, save

from perimctl.envs import (
    NearestPolicy,
    PerimeterParallelEnv,
    RandomPolicy,
    ScenarioPolicy,
    rollout,
)

out = out_dir()
SCENE, SEED, DURATION = "exp7_dynamic_multi", 0, 60.0

rows = []
# action 0 follows the env's allocation policy: the thesis's greedy, or a patrol plan
for label, strategy in [("thesis (greedy)", "greedy"), ("patrol sequence", "patrol_sequence"),
                        ("patrol tour", "patrol_tour")]:  # fmt: skip
    env = PerimeterParallelEnv(SCENE, level="task", duration=DURATION, allocation=strategy)
    rows.append((label, rollout(env, ScenarioPolicy(), seed=SEED)))
env = PerimeterParallelEnv(SCENE, level="task", duration=DURATION)
rows.append(("nearest perimeter", rollout(env, NearestPolicy(), seed=SEED)))
for s in range(2):
    rows.append((f"random (seed {s})", rollout(env, RandomPolicy(seed=s), seed=SEED)))

print(f"{SCENE}, seed {SEED}, {DURATION:g} s; reward: minus the mean boundary idleness")
print(f"{'policy':20} {'return':>10} {'steps':>6}")
for label, r in rows:
    print(f"{label:20} {r.total:10.1f} {r.steps:6d}")

fig, ax = plt.subplots(figsize=(6, 3))
ax.barh([label for label, _ in rows], [-r.total for _, r in rows], color="0.4")
ax.set_xlabel("integrated mean idleness (s^2, lower is better)")
fig.tight_layout()
save(fig, out / "learning_env_returns.png")

thesis = rows[0][1].total
random_best = max(r.total for label, r in rows if label.startswith("random"))
check(thesis > random_best, f"the thesis's allocation ({thesis:.0f}) beats random choices "
      f"of perimeters (best {random_best:.0f}) on {SCENE}")  # fmt: skip
