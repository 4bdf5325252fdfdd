"""The PettingZoo environment: PettingZoo's own API test on every built-in, determinism,
the task level against ``perimctl simulate``, actions that change the run."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from pettingzoo.test import parallel_api_test

import perimctl as pc
from perimctl.cli import main
from perimctl.envs import PerimeterParallelEnv, RandomPolicy, ScenarioPolicy, rollout

BUILTINS = pc.list_scenarios()


@functools.cache
def _scenario(name: str) -> pc.Scenario:
    # two simulated seconds of every scene (the large swarm: half a second)
    return pc.load_scenario(name).with_overrides(duration=0.5 if name == "swarm_512" else 2.0)


def _short(name: str, level: str) -> PerimeterParallelEnv:
    # decision points at least every 0.25 s: a task-level episode has several steps
    return PerimeterParallelEnv(_scenario(name), level=level, decision_interval=0.25)


@pytest.mark.parametrize("level", ["task", "control"])
@pytest.mark.parametrize("name", BUILTINS)
def test_pettingzoo_parallel_api_test_passes(name, level):
    env = _short(name, level)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a PettingZoo warning (a missing key ...) fails
        parallel_api_test(env, num_cycles=4)
    assert env.possible_agents == list(pc.World.from_scenario(pc.load_scenario(name)).team.names)


@pytest.mark.parametrize("level", ["task", "control"])
def test_the_same_seed_gives_the_same_episode_bit_for_bit(level):
    def episode(seed):
        env = PerimeterParallelEnv("dynamic_demo", level=level, duration=8.0,
                                   decision_interval=1.0)  # fmt: skip
        policy = RandomPolicy(seed=5)
        obs, infos = env.reset(seed=seed)
        seen = [obs]
        while env.agents:
            obs, rew, *_ = env.step(policy.act(obs, infos))
            seen.append((obs, rew))
        return env.world.result(), seen

    (a, sa), (b, sb), (c, sc) = episode(11), episode(11), episode(12)
    for name in ("poses", "commands", "assigned", "errors"):
        assert_array_equal(getattr(a, name), getattr(b, name))
    assert repr(sa) == repr(sb)  # observations and rewards, every entry
    # another seed: the perimeters' random motion differs, and what the robots observe
    last = {k: v for k, v in a.snapshots[-1].samples.items()}
    assert any(not np.array_equal(v, c.snapshots[-1].samples[k]) for k, v in last.items())
    assert repr(sa) != repr(sc)


@pytest.mark.parametrize(
    "name",
    ["exp4_merge", "patrol_2x6", "exp7_drones"],  # a merge, patrol swaps, a fleet
)
def test_the_scenarios_own_policy_reproduces_simulate(name, tmp_path):
    """Task level, action 0 everywhere: the log of ``perimctl simulate``, bit for bit."""
    assert main(["simulate", name, "--duration", "60", "--out", str(tmp_path),
                 "--no-progress"]) == 0  # fmt: skip
    ref = pc.SimulationResult.load(tmp_path / "log.npz")
    env = PerimeterParallelEnv(name, level="task", duration=60.0)
    r = rollout(env, ScenarioPolicy(), seed=pc.load_scenario(name).simulation.seed)
    res = env.world.result()
    assert_array_equal(res.assigned, ref.assigned)
    assert_array_equal(res.poses, ref.poses)
    assert (res.events, res.swaps) == (ref.events, ref.swaps)
    assert r.steps >= 6 and r.t == 60.0  # decision points every 10 s at least


def test_a_chosen_slot_is_served():
    """At the start, slot 2 of a robot of transit_two_regions is served, not its own."""
    env = PerimeterParallelEnv("transit_two_regions", level="task", duration=40.0)
    _obs, _ = env.reset()
    slots = env.core.slots
    choice = {a: 2 for a in env.agents}
    wanted = [slots[i][1] for i in range(len(env.agents))]
    env.step(choice)
    res = env.world.result()
    ids = res.perimeter_ids
    assert [ids[j] for j in res.assigned[1]] == wanted
    assert wanted != list(pc.World.from_scenario(
        pc.load_scenario("transit_two_regions")
    ).state.assignment)


def test_masked_actions_keep_the_choice_and_are_counted():
    env = PerimeterParallelEnv("exp7_dynamic_multi", level="task", duration=60.0,
                               decision_interval=None)  # fmt: skip
    env.reset()
    for _ in range(20):  # to a step that ends at some robots' decision point, not all
        _, _, _, _, infos = env.step({a: 0 for a in env.agents})
        undecided = [a for a in env.agents if not infos[a]["decision"]]
        if undecided and len(undecided) < len(env.agents):
            break
    else:
        pytest.fail("every step was everyone's decision point")
    a = undecided[0]
    i = env.possible_agents.index(a)
    k0, before = env.core.k, env.core.state.assignment[i]
    _, _, _, _, infos = env.step({a: 1})  # a perimeter slot, but its mask forbids it
    assert infos[a]["invalid_actions"] == 1
    res = env.world.result()
    assert res.perimeter_ids[res.assigned[k0, i]] == before


@pytest.mark.parametrize(
    ("act", "match"),
    [
        ({"nobody": 0}, r"^actions: unknown agents \['nobody'\]"),
        ({"red": "left"}, r"^actions: each must be one integer"),
    ],
)
def test_bad_actions_are_one_named_line(act, match):
    env = PerimeterParallelEnv("transit_two_regions", level="task", duration=5.0)
    env.reset()
    with pytest.raises(pc.InputError, match=match):
        env.step(act)


def test_control_actions_must_be_pairs_and_the_end_is_final():
    env = PerimeterParallelEnv("single_circle", level="control", duration=0.1)
    env.reset()
    with pytest.raises(pc.InputError, match=r"^actions: each must be 2 numbers"):
        env.step({"red": [0.1, 0.2, 0.3]})
    env.step({})
    env.step({})
    assert env.agents == []
    with pytest.raises(pc.InputError, match=r"^step: the episode has ended: call reset\(\)"):
        env.step({})


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"level": "joint"}, r"^level: must be 'task' or 'control'"),
        ({"reward": "speed"}, r"^reward: unknown term 'speed'"),
        ({"duration": -1.0}, r"--duration"),
        ({"decision_interval": 0.0}, r"^decision_interval: must be a finite number > 0"),
        ({"allocation": "random"}, r"allocation"),
    ],
)
def test_bad_settings_are_one_named_line(kw, match):
    with pytest.raises(pc.InputError, match=match):
        PerimeterParallelEnv("single_circle", **kw)


@pytest.mark.parametrize(
    "form",
    [lambda v: np.array(v, np.float32), lambda v: np.array(v, np.float16), list, tuple,
     lambda v: np.array(v, np.int64), lambda v: [int(v[0]), float(v[1])]],
    ids=["float32", "float16", "list", "tuple", "int64", "int-and-float"],
)  # fmt: skip
def test_control_actions_of_any_numeric_form_are_the_same_commands(form):
    """Arrays of any numeric dtype, lists, tuples, in any key order or with agents left
    out: the commands of their float64 values, bit for bit."""

    def commands(actions):
        env = PerimeterParallelEnv("transit_two_regions", level="control", duration=1.0)
        env.reset()
        env.step(actions)
        return env.core.state.commands

    values = {"red": [1, -1], "green": [0, 1], "blue": [-1, 0]}  # (exact in every form)
    want = commands({a: np.array(v, dtype=float) for a, v in values.items()})
    assert commands({a: form(v) for a, v in values.items()}).tobytes() == want.tobytes()
    backwards = {a: form(values[a]) for a in reversed(list(values))}
    assert commands(backwards).tobytes() == want.tobytes()
    partial = commands({"red": form(values["red"])})
    assert_array_equal(partial[0], want[0])
