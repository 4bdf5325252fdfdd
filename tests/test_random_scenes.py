"""Random valid scenes keep the simulator's invariants (hypothesis, small and short).

Scenes of one to four perimeters (static, expanding towards each other, wandering) and
one to three robots anywhere (also inside a perimeter, often fewer robots than
perimeters) run for a few seconds; the run must keep every invariant: no NaN in the
log, speeds within the limits, no two robots closer than two radii. A scene of two
pairs of circles growing into each other at the same rate merges both pairs in the
same update.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import perimctl as pc

FAST = {"degree": 5, "n_calculated": 100, "merge_distance": 0.5, "split_delta": 0.6}


def _check_invariants(res: pc.SimulationResult) -> None:
    assert np.isfinite(res.poses).all()
    assert np.isfinite(res.commands).all()
    busy = res.phase != res.phase_names.index("idle")
    assert np.isfinite(res.references[busy]).all()
    assert np.abs(res.commands[:, :, 0]).max() <= res.v_max + 1e-12
    assert np.abs(res.commands[:, :, 1]).max() <= res.w_max + 1e-12
    if res.n_robots > 1:
        assert res.interrobot_distance().min() >= 2 * res.robot_radius


motion = st.sampled_from(
    [
        [],
        [{"kind": "radial", "rate": 0.1}],
        [{"kind": "random_walk", "speed": 0.05, "smooth": 2.0}],
        [{"kind": "radial", "rate": 0.08}, {"kind": "noise", "sigma": 0.005, "smooth": 2.0}],
    ]
)


@settings(max_examples=6, deadline=None)
@given(
    cells=st.lists(st.integers(0, 8), min_size=1, max_size=4, unique=True),
    radii=st.lists(st.floats(0.8, 1.3), min_size=4, max_size=4),
    motions=st.lists(motion, min_size=4, max_size=4),
    robots=st.lists(
        st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(-3.0, 3.0)),
        min_size=1,
        max_size=3,
    ),
    seed=st.integers(0, 1000),
)
@example(  # a robot at the centre of a perimeter, four perimeters for one robot
    cells=[4, 0, 2, 8], radii=[1.0] * 4, motions=[[]] * 4, robots=[(0.0, 0.0, 0.0)], seed=0
)
def test_random_scenes_keep_the_invariants(cells, radii, motions, robots, seed):
    xy = np.array([r[:2] for r in robots])
    if len(xy) > 1:  # valid starts: discs apart
        d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
        assume(d[np.triu_indices(len(xy), 1)].min() > 0.45)
    perims = []
    for c, r, m in zip(cells, radii, motions, strict=False):
        center = [3.2 * (c % 3 - 1), 3.2 * (c // 3 - 1)]  # a 3 x 3 grid, 3.2 m apart
        per = {"shape": {"kind": "circle", "radius": r, "n": 40, "center": center}}
        if m:
            per["motion"] = m
        perims.append(per)
    doc = {
        "simulation": {"duration": 4.0, "dt": 0.1, "seed": seed, "snapshot_interval": 1.0},
        "controller": {"wn": 1.5},
        "perimeter": FAST,
        "robots": [{"pose": list(r)} for r in robots],
        "perimeters": perims,
    }
    _check_invariants(pc.World.from_scenario(
        pc.scenario_from_dict(doc, source="random.toml")
    ).run())


def test_two_simultaneous_merges():
    perims = [
        {
            "shape": {"kind": "circle", "radius": 1.0, "n": 40, "center": [x, y]},
            "motion": {"kind": "radial", "rate": 0.2},
        }
        for y in (-3.0, 3.0)
        for x in (-1.5, 1.5)
    ]
    doc = {
        "simulation": {"duration": 3.0, "dt": 0.1, "snapshot_interval": 1.0},
        "controller": {"wn": 1.5},
        "perimeter": FAST,
        "robots": [{"pose": [0.0, 0.0, 0.0]}, {"pose": [6.0, 0.0, 3.1]}],  # 2 robots, 4 perimeters
        "perimeters": perims,
    }
    res = pc.World.from_scenario(pc.scenario_from_dict(doc, source="merges.toml")).run()
    merges = [e for e in res.events if e.kind == "merge"]
    assert len(merges) == 2 and merges[0].t == merges[1].t
    assert {frozenset(e.before) for e in merges} == {
        frozenset({"P0", "P1"}),
        frozenset({"P2", "P3"}),
    }
    _check_invariants(res)
