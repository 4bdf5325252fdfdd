"""Verdicts over many seeds: each experiment re-run with other noise and start poses.

The reference run of an experiment is its scenario file as it is (its seed, its start
poses). Variant ``i >= 1`` changes the two things the thesis leaves open and a reader
would expect not to matter:

* the **seed** of the perimeter noise (``seed + 1000 i``), and
* the **start poses**: every robot moved by up to :data:`POSE_JITTER` m in x and y and
  turned by up to :data:`HEADING_JITTER` rad (uniform, drawn from the same seed).

Every variant is also run without collision avoidance (:func:`without_avoidance`), the
counterfactual of the collision and push claims, unless avoidance never acted in it
(:func:`avoidance_idle`: the robots never came within its interaction distance, so the
run without it is the same run). :func:`seed_study` gathers the
verdicts of all variants; :func:`seed_fractions` counts, per claim id, how many seeds
reproduce it.

Examples
--------
>>> import perimctl as pc
>>> import perimctl.figures as pf
>>> sc = pc.load_scenario("exp5_static_top")
>>> v = pf.scenario_variant(sc, 3)
>>> v.simulation.seed - sc.simulation.seed
3000
>>> bool(abs(v.start_poses - sc.start_poses).max() <= pf.POSE_JITTER)
True
>>> pf.scenario_variant(sc, 0) is sc
True
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..sim.result import SimulationResult
    from ..sim.scenario.schema import Scenario

__all__ = [
    "HEADING_JITTER",
    "N_SEEDS",
    "POSE_JITTER",
    "assess_variant",
    "avoidance_idle",
    "reduced_samples",
    "scenario_variant",
    "seed_fractions",
    "without_avoidance",
]

#: Seeds per experiment in ``make figures`` (the reference one included).
N_SEEDS = 20
#: Largest start-position change of a variant, m (per axis).
POSE_JITTER = 0.2
#: Largest start-heading change of a variant, rad.
HEADING_JITTER = 0.1


def scenario_variant(scenario: Scenario, index: int) -> Scenario:
    """Variant ``index`` of ``scenario`` (0: the scenario itself)."""
    if index == 0:
        return scenario
    seed = int(scenario.simulation.seed) + 1000 * int(index)
    rng = np.random.default_rng(seed)
    robots = []
    for r in scenario.robots:
        dx, dy = rng.uniform(-POSE_JITTER, POSE_JITTER, 2)
        dth = rng.uniform(-HEADING_JITTER, HEADING_JITTER)
        x, y, th = r.pose
        robots.append(dataclasses.replace(r, pose=(float(x + dx), float(y + dy), float(th + dth))))
    sim = dataclasses.replace(scenario.simulation, seed=seed)
    out = dataclasses.replace(scenario, simulation=sim, robots=tuple(robots))
    if "initial_perimeters" in scenario.__dict__:  # same perimeters: keep the fitted ones
        out.__dict__["initial_perimeters"] = scenario.__dict__["initial_perimeters"]
    return out


def reduced_samples(scenario: Scenario, *, fraction: float = 0.15, seed: int = 0) -> Scenario:
    """The scenario with ``fraction`` of every perimeter's initial samples removed (Fig. 4.2).

    The samples removed are drawn as in the interpolation figures
    (:func:`perimctl.figures.reduce_samples`, seed ``seed + j`` for perimeter ``j``).

    Examples
    --------
    >>> import perimctl as pc
    >>> import perimctl.figures as pf
    >>> sc = pf.reduced_samples(pc.load_scenario("exp2_shrinking"))
    >>> len(sc.perimeters[0].samples)
    85
    """
    from .interpolation import reduce_samples

    pers = tuple(
        dataclasses.replace(
            p, samples=reduce_samples(p.samples, fraction=fraction, seed=seed + j), shape=None
        )
        for j, p in enumerate(scenario.perimeters)
    )
    return dataclasses.replace(scenario, perimeters=pers)


def without_avoidance(scenario: Scenario) -> Scenario:
    """The same scenario with collision avoidance switched off (``avoidance = false``).

    Examples
    --------
    >>> import perimctl as pc
    >>> import perimctl.figures as pf
    >>> pf.without_avoidance(pc.load_scenario("exp4_merge")).tracker_config().avoidance is None
    True
    """
    nav = tuple((k, v) for k, v in scenario.navigation if k != "avoidance")
    out = dataclasses.replace(scenario, navigation=(*nav, ("avoidance", False)))
    if "initial_perimeters" in scenario.__dict__:
        out.__dict__["initial_perimeters"] = scenario.__dict__["initial_perimeters"]
    return out


def assess_variant(
    key: str, scenario: Scenario, index: int, *, duration: float | None = None
) -> tuple[SimulationResult, list[dict[str, str]]]:
    """Run variant ``index`` of experiment ``key`` with and without avoidance; its claims.

    Returns the run (with avoidance) and its claims as dicts.
    """
    from ..sim import World
    from .claims import assess_experiment, evidence_for

    sc = scenario_variant(scenario, index)
    if duration is not None:
        sc = sc.with_overrides(duration=duration)
    res = World.from_scenario(sc).run()
    off = res if avoidance_idle(sc, res) else World.from_scenario(without_avoidance(sc)).run()
    claims = assess_experiment(key, res, evidence_for(sc, off))
    return res, [c.as_dict() for c in claims]


def avoidance_idle(scenario: Scenario, res: SimulationResult) -> bool:
    """Whether collision avoidance never acted in ``res``: the run without it is the same.

    Avoidance acts only on pairs closer than its interaction distance; if every pair
    stays farther than that plus what two robots can close in one step
    (``2 v_max dt``), every command was the nominal one, so the run without avoidance
    is identical and need not be simulated.
    """
    cfg = scenario.tracker_config().avoidance
    if cfg is None:
        return True
    d = res.interrobot_distance()
    if not np.isfinite(d).any():
        return True
    return bool(float(np.nanmin(d)) > cfg.distance + 2 * res.v_max * res.dt)


def seed_fractions(
    variants: Sequence[Mapping[str, Any]],
) -> dict[str, dict[str, int]]:
    """Per claim id: how many variants gave each verdict.

    Parameters
    ----------
    variants : sequence of mapping
        ``{"index": i, "claims": [claim dicts]}`` per variant.

    Returns
    -------
    dict
        ``{claim_id: {"reproduced": n, "differs": n, "not testable": n, "missing": n}}``;
        ``"missing"`` counts variants where the claim could not even be stated (e.g. no
        split happened, so there is no piece to check).

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> v = [{"claims": [{"id": "a", "verdict": "reproduced"}]},
    ...      {"claims": [{"id": "a", "verdict": "differs"}, {"id": "b", "verdict": "differs"}]}]
    >>> pf.seed_fractions(v)["a"]["reproduced"], pf.seed_fractions(v)["b"]["missing"]
    (1, 1)
    """
    ids: list[str] = []
    for v in variants:
        for c in v["claims"]:
            if c.get("id") and c["id"] not in ids:
                ids.append(c["id"])
    out: dict[str, dict[str, int]] = {}
    for cid in ids:
        cnt = {"reproduced": 0, "differs": 0, "not testable": 0, "missing": 0}
        for v in variants:
            got = [c["verdict"] for c in v["claims"] if c.get("id") == cid]
            if not got:
                cnt["missing"] += 1
            else:
                cnt[got[0]] = cnt.get(got[0], 0) + 1
        out[cid] = cnt
    return out
