"""What the seed variants vary, and the counterfactual without the potential field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf


def _rates(sc):
    return [dict(m.params).get("rate") for p in sc.perimeters for m in p.motion]


def test_a_scenario_without_random_motion_varies_its_speeds():
    sc = pc.load_scenario("exp4_merge")
    base = _rates(sc)
    factors = []
    for i in range(1, 6):
        got = _rates(pf.scenario_variant(sc, i))
        f = got[0] / base[0]
        assert got[1] / base[1] == pytest.approx(f)  # the same factor: the same growth rate
        assert abs(f - 1) <= pf.MOTION_JITTER
        factors.append(f)
    assert len(set(factors)) == 5  # each variant its own
    assert _rates(pf.scenario_variant(sc, 0)) == base


def test_random_motion_and_static_scenes_keep_their_motion():
    sc = pc.load_scenario("exp3_split")
    v = pf.scenario_variant(sc, 2)
    assert v.perimeters[0].motion == sc.perimeters[0].motion
    assert v.simulation.seed != sc.simulation.seed
    assert "random motion" in pf.variant_description(sc)
    static = pc.load_scenario("exp6_static_bottom")
    assert pf.scenario_variant(static, 2).perimeters == static.perimeters
    assert "static" in pf.variant_description(static)


def test_the_growth_factor_moves_the_merge():
    sc = pc.load_scenario("exp4_merge").with_overrides(duration=30.0)
    ts = {pc.World.from_scenario(pf.scenario_variant(sc, i)).run().events[0].t for i in (0, 1)}
    assert len(ts) == 2  # the noise seed alone would leave it at the reference's time


def test_without_field_keeps_the_safety_layer():
    sc = pc.load_scenario("exp6_static_bottom")
    cfg = pf.without_field(sc).tracker_config().avoidance
    assert (cfg.repel_speed, cfg.priority, cfg.safety) == (0.0, False, True)
    none = pf.without_avoidance(sc)
    assert pf.without_field(none) is none


def test_eq_3_2_is_not_testable_on_static_perimeters():
    sc = pc.load_scenario("exp5_static_top").with_overrides(duration=5.0)
    res = pc.World.from_scenario(sc).run()
    got = {c.id: c for c in pf.assess_experiment("exp5", res, pf.Evidence())}
    assert got["eq3.2"].verdict == pf.NOT_TESTABLE
    snaps = list(res.snapshots)
    moved = {p: np.asarray(s) + 0.01 for p, s in snaps[-1].samples.items()}
    snaps[-1] = pc.PerimeterSnapshot(snaps[-1].t, moved, snaps[-1].calculated)
    got = {c.id: c for c in pf.assess_experiment(
        "exp5", dataclasses.replace(res, snapshots=tuple(snaps)), pf.Evidence())}  # fmt: skip
    assert got["eq3.2"].verdict == pf.REPRODUCED
