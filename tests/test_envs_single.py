"""The Gymnasium environment: Gymnasium's own checker on every built-in, one robot or the
team, determinism, rendering."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from numpy.testing import assert_array_equal

import perimctl as pc
from perimctl.envs import PerimeterEnv

BUILTINS = pc.list_scenarios()


@functools.cache
def _scenario(name: str) -> pc.Scenario:
    return pc.load_scenario(name).with_overrides(duration=0.5 if name == "swarm_512" else 2.0)


def _checked(env: PerimeterEnv) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # the features are not bounded (positions, distances): Gymnasium advises bounds
        warnings.filterwarnings("ignore", message=r".*Box observation space (min|max)imum")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("level", ["task", "control"])
@pytest.mark.parametrize("name", BUILTINS)
def test_gymnasium_check_env_passes_for_the_team(name, level):
    env = PerimeterEnv(_scenario(name), level=level, decision_interval=0.25)
    _checked(env)
    R = len(env.core.names)
    assert env.observation_space["observation"].shape == (R, env.core.obs_cfg.size)


@pytest.mark.parametrize("level", ["task", "control"])
@pytest.mark.parametrize("name", ["exp7_dynamic_multi", "exp7_mixed", "patrol_2x6"])
def test_gymnasium_check_env_passes_for_one_robot(name, level):
    robot = pc.load_scenario(name).robot_names[1]
    env = PerimeterEnv(_scenario(name), level=level, robot=robot, decision_interval=0.25)
    _checked(env)
    assert env.observation_space["observation"].shape == (env.core.obs_cfg.size,)


def test_one_robot_drives_and_the_others_follow_their_parts():
    sc = _scenario("transit_two_regions")
    env = PerimeterEnv(sc, level="control", robot="green")
    ref = pc.World.from_scenario(sc)
    env.reset(seed=sc.simulation.seed)
    for _ in range(20):
        env.step(np.array([1.0, 1.0], np.float32))  # full speed, full left turn
        s = ref.step()
    got = env.core.state
    assert_array_equal(got.poses[[0, 2]], s.poses[[0, 2]])  # red and blue: their own laws
    assert_array_equal(got.commands[1], [0.5, np.pi / 8])
    assert not np.allclose(got.poses[1], s.poses[1])


def test_one_robot_task_steps_run_to_its_own_decision_points():
    env = PerimeterEnv(_scenario("exp7_dynamic_multi").with_overrides(duration=60.0),
                       level="task", robot="red")  # fmt: skip
    _, info = env.reset()
    assert info["decision"] is True
    times = []
    while True:
        _obs, _r, _term, trunc, info = env.step(0)
        times.append(info["t"])
        if trunc:
            break
        assert info["decision"] is True  # each step ends where red decides
    assert times == sorted(times) and times[-1] == 60.0


def test_reset_with_a_seed_is_deterministic():
    """Two episodes from reset(seed=4) with the same seeded actions: every observation
    and reward equal, bit for bit; another seed: another scene."""
    env = PerimeterEnv(_scenario("dynamic_demo"), level="control")

    def episode(seed):
        env.action_space.seed(0)
        out = [env.reset(seed=seed)[0]["observation"]]
        for _ in range(30):
            obs, r, *_ = env.step(env.action_space.sample())
            out.append(obs["observation"])
            out.append(np.array([r]))
        return out

    a, b, c = episode(4), episode(4), episode(5)
    for x, y in zip(a, b, strict=True):
        assert_array_equal(x, y)
    assert any(not np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_render_gives_an_image_of_the_state():
    env = PerimeterEnv(_scenario("split_demo"), level="control", render_mode="rgb_array")
    env.reset()
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (320, 320, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10  # drawn, not blank
    assert PerimeterEnv(_scenario("split_demo")).render() is None


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"robot": "nobody"}, r"^robot: no robot named 'nobody' \(robots: red\)"),
        ({"render_mode": "human"}, r"^render_mode: must be None or 'rgb_array'"),
    ],
)
def test_bad_settings_are_one_named_line(kw, match):
    with pytest.raises(pc.InputError, match=match):
        PerimeterEnv("single_circle", **kw)
