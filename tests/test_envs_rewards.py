"""Rewards of the environments: each term against an independent measurement."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.distance import pdist

import perimctl as pc
from perimctl.envs import REWARDS, PerimeterParallelEnv, reward_weights
from perimctl.envs.rewards import close_pairs


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 90), st.floats(0.05, 3.0), st.integers(0, 2**31 - 1))
def test_close_pairs_counts_like_pdist(n, distance, seed):
    xy = np.random.default_rng(seed).uniform(-5, 5, (n, 2))
    want = int((pdist(xy) < distance).sum()) if n > 1 else 0
    assert close_pairs(xy, distance) == want


def _run(reward, steps, *, commands=None, name="transit_two_regions"):
    env = PerimeterParallelEnv(name, level="control", reward=reward, duration=steps * 0.05)
    env.reset()
    total, agent = 0.0, env.possible_agents[0]
    while env.agents:
        act = {} if commands is None else {a: commands[i] for i, a in enumerate(env.agents)}
        _, rew, *_ = env.step(act)
        assert len(set(rew.values())) == 1  # the team's reward, for every robot
        total += rew[agent]
    return env, total


def test_mean_idleness_reward_is_minus_its_time_integral():
    """Against the simulation's own idleness record, at every step, times dt."""
    env, total = _run("mean_idleness", 60)
    res = env.world.result()
    # an independent replay: idleness after each step from the tracker of a fresh world
    w = pc.World.from_scenario(pc.load_scenario("transit_two_regions"))
    want = 0.0
    for _ in range(60):
        w.step()
        want -= np.concatenate(list(w.boundary_idleness().values())).mean() * 0.05
    assert_allclose(total, want, rtol=1e-12)
    assert res.idleness is not None and total < 0


def test_worst_idleness_and_coverage_bound_each_other():
    _, worst = _run("worst_idleness", 60)
    _, cov = _run("coverage", 60)
    _, mean = _run("mean_idleness", 60)
    assert worst <= mean < 0  # the largest idleness is never below the mean
    assert 0.0 <= cov <= 60 * 0.05  # a fraction per second, at most 1


def test_exposure_reward_counts_the_hazard_flags():
    """Driving red straight through region 'b' (not its target): the flags of the log."""
    sc = pc.load_scenario("transit_two_regions")
    w = pc.World.from_scenario(sc)
    centre = w.perimeters.perimeters["b"].samples.mean(axis=0)
    p = w.team.poses[0]
    heading = np.arctan2(centre[1] - p[1], centre[0] - p[0])
    # rotate in place to face the region, then full speed: commands in [-1, 1]
    env = PerimeterParallelEnv(sc, level="control", reward="exposure", duration=40.0)
    env.reset()
    total, k = 0.0, 0
    while env.agents:
        th = env.core.state.poses[0, 2]
        turn = np.clip(((heading - th + np.pi) % (2 * np.pi) - np.pi) / (np.pi / 8 * 0.05), -1, 1)
        act = {"red": [1.0 if abs(turn) < 1 else 0.0, turn]}
        _, rew, *_ = env.step(act)
        total += rew["red"]
        k += 1
    flags = env.world.result().hazard
    assert flags[:, 0].sum() > 20  # it drove through the region
    assert_allclose(total, -flags[:k].sum() * 0.05, rtol=1e-12)


def test_collision_reward_is_minus_the_close_pairs():
    """collision_course without steering: the two robots come within two radii."""
    sc = pc.load_scenario("collision_course")
    env = PerimeterParallelEnv(sc, level="control", reward="collisions", duration=6.0)
    env.reset()
    total, gaps = 0.0, []
    while env.agents:
        _, rew, *_ = env.step({"red": [0.6, 0.0], "blue": [0.6, 0.0]})
        total += rew["red"]
        gaps.append(np.linalg.norm(np.subtract(*env.core.state.poses[:, :2])))
    r = env.world.team.radius
    assert_allclose(total, -sum(g < 2 * r for g in gaps) * 0.05, rtol=1e-12)


def test_weights_combine_terms():
    _, a = _run({"mean_idleness": 2.0, "collisions": 5.0}, 40)
    _, b = _run("mean_idleness", 40)
    assert_allclose(a, 2 * b, rtol=1e-12)  # no close pairs in this scene


@pytest.mark.parametrize(
    ("reward", "match"),
    [
        ("speed", r"^reward: unknown term 'speed' \(terms: mean_idleness, "),
        ({}, r"^reward: must be a name or a \{name: weight\} table"),
        ({"coverage": float("nan")}, r"^reward.coverage: weight must be a finite number"),
        ({"coverage": "1"}, r"^reward.coverage: weight must be a finite number"),
        (3, r"^reward: must be a name"),
    ],
)
def test_bad_rewards_are_one_named_line(reward, match):
    with pytest.raises(pc.InputError, match=match):
        reward_weights(reward)


def test_every_term_is_documented():
    from perimctl.envs import rewards

    for name in REWARDS:
        assert f"\n{name} " in rewards.__doc__
