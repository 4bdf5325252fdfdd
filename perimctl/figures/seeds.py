"""Verdicts over many seeds: each experiment re-run with other noise and start poses.

The reference run of an experiment is its scenario file as it is (its seed, its start
poses). Variant ``i >= 1`` changes the two things the thesis leaves open and a reader
would expect not to matter:

* the **seed** of the perimeter noise (``seed + 1000 i``), and
* the **start poses**: every robot moved by up to :data:`POSE_JITTER` m in x and y and
  turned by up to :data:`HEADING_JITTER` rad (uniform, drawn from the same seed), and
* where the noise seed changes nothing (no perimeter has a random motion, e.g.
  Experiment 4's growth), the **motion's speeds**: every speed and growth rate times one
  factor within +-:data:`MOTION_JITTER` (the same for every perimeter, so circles that
  grow at the same rate still do).

:func:`variant_description` says, per scenario, what its variants vary.

Every variant is also run without the potential field (:func:`without_field`: its
repulsion and Algorithm 6's slowing off, the safety layer kept on), the counterfactual of
the collision and push claims, which it isolates from the safety layer, unless avoidance
never acted in it (:func:`avoidance_idle`: the robots never came within its interaction
distance, so the run without it is the same run). :func:`seed_study` gathers the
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
    "MOTION_JITTER",
    "N_SEEDS",
    "POSE_JITTER",
    "assess_variant",
    "avoidance_idle",
    "reduced_samples",
    "scenario_variant",
    "seed_fractions",
    "variant_description",
    "without_avoidance",
    "without_field",
]

#: Seeds per experiment in ``make figures`` (the reference one included).
N_SEEDS = 20
#: Largest start-position change of a variant, m (per axis).
POSE_JITTER = 0.2
#: Largest start-heading change of a variant, rad.
HEADING_JITTER = 0.1
#: Largest relative change of the motion's speeds and rates in a variant of a scenario
#: without random motion.
MOTION_JITTER = 0.1
#: Motion kinds driven by the noise seed.
RANDOM_MOTIONS: tuple[str, ...] = ("noise", "random_walk")
#: Motion parameters that are speeds or rates (scaled by the motion factor).
SPEED_PARAMS: tuple[str, ...] = ("rate", "speed", "squeeze")


def _motions(scenario: Scenario) -> list[Any]:
    return [m for p in scenario.perimeters for m in (p.motion or ())]


def variant_description(scenario: Scenario) -> str:
    """What the seed variants of ``scenario`` vary, in the report's words.

    Examples
    --------
    >>> import perimctl as pc
    >>> import perimctl.figures as pf
    >>> pf.variant_description(pc.load_scenario("exp4_merge"))
    'the start poses and the growth and motion speeds (one factor within +-10 %)'
    >>> pf.variant_description(pc.load_scenario("exp5_static_top"))
    'the start poses only (the perimeters are static: there is no motion to vary)'
    """
    ms = _motions(scenario)
    if any(m.kind in RANDOM_MOTIONS for m in ms):
        return "the start poses and the seed of the perimeters' random motion"
    if any(k in SPEED_PARAMS for m in ms for k, _ in m.params):
        return (
            "the start poses and the growth and motion speeds (one factor within "
            f"+-{100 * MOTION_JITTER:g} %)"
        )
    return "the start poses only (the perimeters are static: there is no motion to vary)"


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
    ms = _motions(scenario)
    if ms and not any(m.kind in RANDOM_MOTIONS for m in ms):
        f = float(rng.uniform(1 - MOTION_JITTER, 1 + MOTION_JITTER))

        def scaled(m: Any) -> Any:
            ps = tuple((k, v * f if k in SPEED_PARAMS else v) for k, v in m.params)
            return dataclasses.replace(m, params=ps)

        pers = tuple(
            dataclasses.replace(p, motion=tuple(scaled(m) for m in p.motion)) if p.motion else p
            for p in scenario.perimeters
        )
        return dataclasses.replace(out, perimeters=pers)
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


def without_field(scenario: Scenario) -> Scenario:
    """The scenario with the potential field off and the safety layer on.

    The field's repulsion (``repel_speed = 0``) and Algorithm 6's slowing of one robot of a
    close pair (``priority = false``) are switched off; the safety layer (the proven
    clearance of ``2 radius + margin``) and its right-hand rule stay. Robots that the
    field kept apart then come to the clearance, where the safety layer holds them: the
    difference from the scenario is the field's alone. A scenario without avoidance is
    returned as it is.

    Examples
    --------
    >>> import perimctl as pc
    >>> import perimctl.figures as pf
    >>> cfg = pf.without_field(pc.load_scenario("exp4_merge")).tracker_config().avoidance
    >>> cfg.repel_speed, cfg.priority, cfg.safety
    (0.0, False, True)
    """
    if scenario.tracker_config().avoidance is None:
        return scenario
    nav = dict(scenario.navigation)
    av = nav.get("avoidance", {})
    av = dict(av) if isinstance(av, dict) else {}
    av.update(repel_speed=0.0, priority=False)
    rest = tuple((k, v) for k, v in scenario.navigation if k != "avoidance")
    out = dataclasses.replace(scenario, navigation=(*rest, ("avoidance", av)))
    if "initial_perimeters" in scenario.__dict__:
        out.__dict__["initial_perimeters"] = scenario.__dict__["initial_perimeters"]
    return out


def assess_variant(
    key: str,
    scenario: Scenario,
    index: int,
    *,
    duration: float | None = None,
    windows: dict[str, Any] | None = None,
) -> tuple[SimulationResult, list[dict[str, str]]]:
    """Run variant ``index`` of experiment ``key`` with and without the potential field.

    Returns the run (with it) and its claims as dicts (the run without the field,
    :func:`without_field`, is their counterfactual). If ``windows`` is a dict,
    it is filled with the window study of the same run
    (:func:`perimctl.figures.windows.window_study`: the verdicts with every threshold
    over its range; no extra simulation).
    """
    from ..sim import World
    from .claims import assess_experiment, evidence_for
    from .windows import window_study

    sc = scenario_variant(scenario, index)
    if duration is not None:
        sc = sc.with_overrides(duration=duration)
    res = World.from_scenario(sc).run()
    off = res if avoidance_idle(sc, res) else World.from_scenario(without_field(sc)).run()
    ev = evidence_for(sc, off)
    claims = [c.as_dict() for c in assess_experiment(key, res, ev)]
    if windows is not None:
        windows.update(window_study(key, res, ev, claims))
    return res, claims


def avoidance_idle(scenario: Scenario, res: SimulationResult) -> bool:
    """Whether collision avoidance never acted in ``res``: the run without it is the same.

    Avoidance acts only on pairs closer than its interaction distance; if every pair
    stays farther than that plus what two robots can close in one step
    (``2 v_max dt``), every command was the nominal one, so the run without it (or
    without its potential field) is identical and need not be simulated.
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
