"""Hand-built policies for the environments, and rollouts that compare them.

A policy is any object with ``act(observations, infos) -> actions`` over the dicts of
:class:`PerimeterParallelEnv` (and, optionally, ``reset()``, called at the start of every
rollout). Three are given:

* :class:`ScenarioPolicy` -- action 0 for every robot: the world's own allocation policy
  decides (task level; with a scenario's ``strategy = "greedy"`` the thesis's greedy
  allocation with the exit-point swaps of Eq. 3.27, with ``"patrol_sequence"`` or
  ``"patrol_tour"`` the patrol plans; the environments' ``allocation=`` chooses one for
  any scene), or the thesis's tracking law and transit (control level: no command).
  On the same scenario and seed its episode is the run of ``perimctl simulate``.
* :class:`NearestPolicy` -- task level: at a decision point serve the nearest perimeter.
* :class:`RandomPolicy` -- uniform over the allowed actions (seeded).

:func:`rollout` runs one episode and returns its :class:`Rollout`.

Examples
--------
>>> from perimctl.envs import PerimeterParallelEnv, NearestPolicy, rollout
>>> env = PerimeterParallelEnv("transit_two_regions", level="task", duration=20.0)
>>> r = rollout(env, NearestPolicy(), seed=1)
>>> r.t, len(r.assignments) == r.steps + 1
(20.0, True)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..errors import InputError

__all__ = ["EnvPolicy", "NearestPolicy", "RandomPolicy", "Rollout", "ScenarioPolicy", "rollout"]


@runtime_checkable
class EnvPolicy(Protocol):
    """What :func:`rollout` asks of a policy: actions for the live agents."""

    def act(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> dict[str, Any]:
        ...


class ScenarioPolicy:
    """The world's own decisions: action 0 (task) or no command (control)."""

    def act(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> dict[str, Any]:
        return {a: (0 if "action_mask" in o else np.full(2, np.nan, dtype=np.float32))
                for a, o in observations.items()}  # fmt: skip


class NearestPolicy:
    """Task level: at a decision point, serve the nearest perimeter (slot 1)."""

    def act(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> dict[str, Any]:
        out = {}
        for a, o in observations.items():
            if "action_mask" not in o:
                raise InputError("policy", "NearestPolicy chooses perimeters: use level='task'")
            out[a] = 1 if o["action_mask"][1] else 0
        return out


@dataclass
class RandomPolicy:
    """Uniform over each agent's allowed actions (task) or over ``[-1, 1]^2`` (control).

    Parameters
    ----------
    seed : int
        Seed of the policy's own generator (:meth:`reset` starts it again).
    """

    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.reset(self.seed)

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(self.seed if seed is None else seed)

    def act(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for a in sorted(observations):
            o = observations[a]
            if "action_mask" in o:
                allowed = np.flatnonzero(o["action_mask"])
                out[a] = int(self._rng.choice(allowed))
            else:
                out[a] = self._rng.uniform(-1.0, 1.0, 2).astype(np.float32)
        return out


@dataclass(frozen=True)
class Rollout:
    """One episode of a policy.

    Attributes
    ----------
    total : float
        The team's return (the sum of the rewards one agent received).
    steps : int
        Environment steps taken.
    t : float
        Simulated time at the end (s).
    assignments : tuple of tuple
        The robots' assigned perimeters after the reset and after every step.
    invalid_actions : int
        Actions the masks forbade (treated as 0).
    """

    total: float
    steps: int
    t: float
    assignments: tuple[tuple[str | None, ...], ...]
    invalid_actions: int

    def to_dict(self) -> dict[str, Any]:
        """The scalars, for a table."""
        return {"return": self.total, "steps": self.steps, "t": self.t,
                "invalid_actions": self.invalid_actions}  # fmt: skip


def rollout(env: Any, policy: EnvPolicy, *, seed: int | None = None) -> Rollout:
    """Run one episode of ``policy`` on a :class:`PerimeterParallelEnv` from ``reset(seed)``.

    Examples
    --------
    >>> from perimctl.envs import PerimeterParallelEnv, RandomPolicy, rollout
    >>> env = PerimeterParallelEnv("single_circle", level="control", duration=1.0)
    >>> r = rollout(env, RandomPolicy(seed=2), seed=0)
    >>> r.steps, r.t
    (20, 1.0)
    """
    if not isinstance(policy, EnvPolicy):
        raise InputError("policy", "must have act(observations, infos)")
    reset = getattr(policy, "reset", None)
    if callable(reset):  # a policy with a state starts afresh (from its own seed)
        reset()
    obs, infos = env.reset(seed=seed)
    first = env.possible_agents[0]
    total, steps = 0.0, 0
    seen = [tuple(env.core.state.assignment)]
    while env.agents:
        obs, rew, _, _, infos = env.step(policy.act(obs, infos))
        total += rew[first]
        steps += 1
        seen.append(tuple(env.core.state.assignment))
    t = float(infos[first]["t"])
    return Rollout(total, steps, t, tuple(seen), int(infos[first].get("invalid_actions", 0)))
