"""The pre-registered readings of the thesis's open rules (perimctl.figures.conventions).

The seven experiment files state the same readings; an alternative changes only its own
keys; Experiments 1 and 2 (one perimeter) run the same under every reading; and the
mechanisms the thesis builds on are exercised under the pre-registered readings: the
exit-point swaps of Experiment 3 and the potential field in Experiments 3 and 6 (robots
within the interaction distance, judged against the safety layer alone), each with the
counterpart where the cause is removed.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf
import perimctl.figures.conventions as fc
from perimctl.figures.claims import evidence_for


def _scenario(key: str) -> pc.Scenario:
    return pc.load_scenario(pf.experiment_by_key(key).scenario)


def _claims(key, sc, *, field_off=None):
    res = pc.World.from_scenario(sc).run()
    off = pc.World.from_scenario(pf.without_field(sc)).run() if field_off is None else field_off
    return res, {c.id: c for c in pf.assess_experiment(key, res, evidence_for(sc, off))}


def test_every_experiment_file_states_the_preregistered_readings():
    for spec in pf.EXPERIMENTS:
        table = tomllib.loads(pf.scenario_text(spec.scenario))["allocation"]
        assert table == dict(fc.PREREGISTERED), spec.key
        sc = pc.load_scenario(spec.scenario)
        assert (sc.allocation.team, sc.allocation.method) == ("printed", "rank"), spec.key


def test_an_alternative_changes_only_its_own_keys():
    sc = _scenario("exp5")
    for r in fc.ALTERNATIVES:
        alt = fc.with_reading(sc, r.key).allocation
        for k, v in fc.PREREGISTERED.items():
            assert getattr(alt, k) == r.keys.get(k, v), (r.key, k)
    with pytest.raises(pc.InputError, match="reading"):
        fc.with_reading(sc, "nope")


def test_one_perimeter_runs_the_same_under_every_reading():
    sc = _scenario("exp2").with_overrides(duration=20.0)
    ref = pc.World.from_scenario(sc).run()
    for r in fc.ALTERNATIVES:
        alt = pc.World.from_scenario(fc.with_reading(sc, r.key)).run()
        np.testing.assert_array_equal(ref.poses, alt.poses, err_msg=r.key)


def test_exit_point_swaps_happen_in_experiment_3_under_the_preregistered_reading():
    sc = _scenario("exp3")
    res, got = _claims("exp3", sc, field_off=None)
    moves = {(w.robot, w.t > res.events[0].t) for w in res.swaps}
    assert ("green", True) in moves and ("blue", True) in moves
    assert got["swaps"].verdict == pf.REPRODUCED  # left -> right, the thesis's direction
    # the per-robot share (divide) removes the cause: from 2 + 2 nobody swaps
    res2, got2 = _claims("exp3", fc.with_reading(sc, "divide"))
    assert res2.swaps == () and got2["swaps"].verdict == pf.DIFFERS


@pytest.mark.parametrize(("key", "verdict"), [("exp6", pf.REPRODUCED), ("exp3", pf.DIFFERS)])
def test_the_potential_field_against_the_safety_layer_alone(key, verdict):
    sc = _scenario(key)
    res = pc.World.from_scenario(sc).run()
    off = pc.World.from_scenario(pf.without_field(sc)).run()
    ev = evidence_for(sc, off)
    hold = 2 * res.robot_radius + ev.clearance_margin
    # the robots come within the interaction distance, and without the field to the
    # clearance, where only the safety layer stops them
    assert float(np.nanmin(res.interrobot_distance())) < ev.avoidance_distance
    assert float(np.nanmin(off.interrobot_distance())) <= hold + 0.01
    got = {c.id: c for c in pf.assess_experiment(key, res, ev)}
    # Experiment 6: the field keeps the pair farther; Experiment 3: it does not
    assert got["collision"].verdict == verdict
    # the field removed from the run judged: the safety layer alone holds the pair
    same = {c.id: c for c in pf.assess_experiment(key, off, ev)}
    assert same["collision"].verdict == pf.DIFFERS


def test_the_sensitivity_table_marks_what_depends_and_what_was_not_run():
    pre = {"exp3": ([{"id": "swaps", "claim": "swaps", "verdict": "reproduced"},
                     {"id": "split", "claim": "split", "verdict": "reproduced"}],
                    {"swaps": {"reproduced": 17, "differs": 3}, "split": {"reproduced": 20}})}
    alt = {"exp3": {"divide": [{"index": 0, "claims": [{"id": "swaps", "verdict": "differs"},
                                                       {"id": "split", "verdict": "reproduced"}]},
                               {"index": 1, "claims": [{"id": "swaps", "verdict": "differs"},
                                                       {"id": "split", "verdict": "reproduced"}]}]}}
    rows = fc.conventions_markdown(pre, alt).splitlines()[-2:]
    assert rows[0] == ("| exp3 | swaps | swaps | R 17/20 | D 0/2 | not run | not run | "
                       "not run | **depends** |")
    assert rows[1].endswith("| R 20/20 | R 2/2 | not run | not run | not run |  |")
