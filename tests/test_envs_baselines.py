"""Hand-built env policies and rollouts."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
from perimctl.envs import (
    EnvPolicy,
    NearestPolicy,
    PerimeterParallelEnv,
    RandomPolicy,
    ScenarioPolicy,
    rollout,
)


@pytest.fixture(scope="module")
def env():
    return PerimeterParallelEnv("exp7_dynamic_multi", level="task", duration=60.0)


def test_the_policies_are_env_policies():
    for p in (ScenarioPolicy(), NearestPolicy(), RandomPolicy()):
        assert isinstance(p, EnvPolicy)


def test_random_policy_is_seeded_and_respects_the_masks(env):
    a, b = rollout(env, RandomPolicy(seed=3), seed=0), rollout(env, RandomPolicy(seed=3), seed=0)
    c = rollout(env, RandomPolicy(seed=4), seed=0)
    assert a == b
    assert a.assignments != c.assignments
    assert a.invalid_actions == 0  # sampled from the masks only


def test_nearest_policy_serves_the_nearest_perimeter_at_every_decision(env):
    obs, infos = env.reset(seed=0)
    policy = NearestPolicy()
    while env.agents:
        acts = policy.act(obs, infos)
        deciding = [i for i, a in enumerate(env.possible_agents) if infos[a]["decision"]]
        nearest = {i: env.core.slots[i][0] for i in deciding}
        k0 = env.core.k
        obs, _, _, _, infos = env.step(acts)
        res = env.world.result()  # the first step after the choice drives to it
        assert [res.perimeter_ids[res.assigned[k0, i]] for i in nearest] == list(nearest.values())


def test_returns_rank_the_policies_on_one_scene(env):
    """The thesis's allocation beats a random choice of perimeters on this scene."""
    thesis = rollout(env, ScenarioPolicy(), seed=0)
    rand = [rollout(env, RandomPolicy(seed=s), seed=0).total for s in range(3)]
    assert thesis.total > max(rand)


def test_control_level_baselines():
    env = PerimeterParallelEnv("single_circle", level="control", duration=10.0)
    own = rollout(env, ScenarioPolicy(), seed=0)
    ref = pc.World.from_scenario(
        pc.load_scenario("single_circle").with_overrides(duration=10.0)
    ).run()
    assert np.array_equal(env.world.result().poses, ref.poses)  # no command: the thesis law
    with pytest.raises(pc.InputError, match=r"^policy: NearestPolicy chooses perimeters"):
        rollout(env, NearestPolicy(), seed=0)
    assert own.steps == 200


def test_a_policy_needs_act():
    env = PerimeterParallelEnv("single_circle", level="control", duration=1.0)
    with pytest.raises(pc.InputError, match=r"^policy: must have act\(observations, infos\)"):
        rollout(env, object(), seed=0)
