"""Reallocation at merge/split events (Sec. 3.2.4, Fig. 3.6) and the three outcomes."""

from __future__ import annotations

from types import SimpleNamespace as Event

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.allocation.testing import AnalyticCircle as C

SAME = pc.ReallocationOutcome.SAME_TASK
ORDER = pc.ReallocationOutcome.VISITING_ORDER_CHANGED
DIFF = pc.ReallocationOutcome.DIFFERENT_TASK


def test_successors_through_merge_then_split_of_the_merged():
    ev = [
        Event(kind="merge", before=("A", "B"), after=("AB",)),
        Event(kind="split", before=("AB",), after=("X", "Y")),
    ]
    succ = pc.perimeter_successors(["A", "B", "C"], ["Y", "X", "C"], ev)
    assert succ == {"A": ("Y", "X"), "B": ("Y", "X"), "C": ("C",)}


@pytest.mark.parametrize(
    ("events", "new", "match"),
    [
        ([Event(kind="grow", before=("A",), after=("B",))], ["B"], r"events\[0\]: kind must be"),
        ([Event(kind="merge", before=("A",), after=("B", "C"))], ["B"], r"a merge has one"),
        ([Event(kind="split", before=("A", "Q"), after=("B",))], ["B"], r"a split has one"),
        ([Event(kind="split", before=("P9",), after=("B",))], ["B"], r"perimeter 'P9'"),
        ([], ["A", "Z"], r"perimeter 'Z': is neither a previous perimeter"),
    ],
)
def test_bad_events(events, new, match):
    with pytest.raises(pc.AllocationError, match=match):
        pc.perimeter_successors(["A"], new, events)


def _experiment7():
    """Four robots, three perimeters; big+s1 merge into M, iso splits into A and B."""
    big = C("big", (0.0, 0.0), 3.0)
    s1 = C("s1", (4.5, 2.5), 1.0)
    iso = C("iso", (7.5, 1.5), 2.0)
    before = np.array([[0.0, 3.0], [-3.0, 0.0], [3.5, 2.5], [7.5, -0.5]])
    prev = pc.allocate_robots(
        before, [big, s1, iso], v_max=0.5, robot_ids=["red", "green", "blue", "black"]
    )
    M = C("M", (0.0, 0.0), 3.5)
    A = C("A", (8.0, -1.0), 1.0)
    B = C("B", (7.0, 4.0), 1.0)
    ang = np.arctan2(4.0, 7.0)
    after = np.array([[0.0, 3.5], [-3.5, 0.0], [3.5 * np.cos(ang), 3.5 * np.sin(ang)], [8.0, -2.0]])
    events = [
        Event(kind="merge", before=("big", "s1"), after=("M",)),
        Event(kind="split", before=("iso",), after=("A", "B")),
    ]
    return prev, after, [M, A, B], events


def test_experiment_7_only_blue_is_reassigned():
    prev, after, pers, events = _experiment7()
    assert prev.assignment == ("big", "big", "s1", "iso")
    r = pc.reallocate(prev, after, pers, events, v_max=0.5)
    assert r.robot_successor == ("M", "M", "M", "A")  # black: the nearest piece
    assert r.allocation.assignment == ("M", "M", "B", "A")
    assert r.allocation.uncovered == ()
    assert r.moved == ("blue",)
    assert r.outcome_of("blue") is DIFF
    assert r.keeps_task == (True, True, False, True)
    assert all(o in (SAME, ORDER) for o in (r.outcome_of(i) for i in (0, 1, 3)))
    # the new allocation carries the entry points: blue heads for B
    assert np.hypot(*(r.allocation.target("blue") - [7.0, 4.0])) == pytest.approx(1.0)


def test_split_piece_nearest_to_the_robot_is_its_successor():
    prev = pc.allocate_robots([[0.0, 2.0]], [C("O", radius=2.0)], v_max=1.0)
    pieces = [C("L", (-1.5, 0.0), 1.0), C("R", (1.5, 0.0), 1.0)]
    ev = [Event(kind="split", before=("O",), after=("L", "R"))]
    for x, piece in [(-0.9, "L"), (0.9, "R")]:
        r = pc.reallocate(prev, [[x, 1.2]], pieces, ev, v_max=1.0)
        assert r.robot_successor == (piece,)
        assert r.allocation.assignment == (piece,)
        assert r.outcomes == (SAME,)


def test_hand_computed_three_outcomes_on_arrays():
    # three perimeters, robot 0 on A. Before: A > B > C for robot 0. After (no event):
    # C grew, so robot 0's order becomes A > C > B but A is still best -> order changed.
    prev = pc.greedy_allocation(
        [10.0, 8.0, 6.0],
        [[0.0, 2.0, 2.0], [5.0, 0.0, 5.0], [5.0, 5.0, 0.0]],
        v_max=1.0,
        perimeter_ids=["A", "B", "C"],
    )
    assert prev.assignment == ("A", "B", "C")
    assert prev.visiting_order[0] == ("A", "B", "C")
    r = pc.reallocate_arrays(
        prev,
        [10.0, 8.0, 30.0],
        [[0.0, 2.0, 2.0], [5.0, 0.0, 5.0], [5.0, 5.0, 0.0]],
        v_max=1.0,
        perimeter_ids=["A", "B", "C"],
    )
    assert r.allocation.assignment == ("A", "B", "C")
    assert r.allocation.visiting_order[0] == ("A", "C", "B")
    # robot 1 (on B): A (10/15) was ahead of C (6/11); now C (30/35) is ahead of A
    assert r.allocation.visiting_order[1] == ("B", "C", "A")
    assert r.outcomes == (ORDER, ORDER, SAME)


def test_vanished_perimeter_without_successor_is_a_different_task():
    prev = pc.greedy_allocation([5.0, 5.0], [[0.0, 3.0], [3.0, 0.0]], v_max=1.0)
    r = pc.reallocate_arrays(
        prev, [5.0], [[3.0], [0.0]], v_max=1.0, perimeter_ids=["P1"], successors={"P0": []}
    )
    assert r.robot_successor == (None, "P1")
    assert r.allocation.assignment == ("P1", "P1")
    assert r.outcomes[0] is DIFF and r.outcomes[1] is SAME


def test_all_perimeters_vanish_and_zero_robots():
    prev = pc.greedy_allocation([5.0], [[0.0]], v_max=1.0)
    r = pc.reallocate_arrays(prev, np.zeros(0), np.zeros((1, 0)), v_max=1.0, perimeter_ids=[])
    assert r.allocation.assignment == (None,) and r.outcomes == (DIFF,)
    empty = pc.greedy_allocation([5.0], np.zeros((0, 1)), v_max=1.0)
    r0 = pc.reallocate_arrays(empty, [4.0], np.zeros((0, 1)), v_max=1.0, perimeter_ids=["P0"])
    assert r0.outcomes == () and r0.allocation.uncovered == ("P0",)


def test_optimal_rerun_and_errors():
    prev = pc.greedy_allocation([5.0, 5.0], [[0.0, 3.0], [3.0, 0.0]], v_max=1.0)
    r = pc.reallocate_arrays(
        prev,
        [5.0, 5.0],
        [[0.0, 3.0], [3.0, 0.0]],
        v_max=1.0,
        perimeter_ids=["P0", "P1"],
        strategy="optimal",
    )
    assert r.allocation.strategy == "optimal" and r.outcomes == (SAME, SAME)
    with pytest.raises(pc.AllocationError, match=r"distances: has 1 robot rows"):
        pc.reallocate_arrays(prev, [5.0], [[0.0]], v_max=1.0, perimeter_ids=["P0"])
    with pytest.raises(
        pc.AllocationError, match=r"perimeter 'Q': is unknown \(successor of 'P0'\)"
    ):
        pc.reallocate_arrays(
            prev, [5.0], [[0.0], [1.0]], v_max=1.0, perimeter_ids=["P0"], successors={"P0": ["Q"]}
        )
    with pytest.raises(pc.AllocationError, match=r"strategy: must be"):
        pc.reallocate_arrays(
            prev, [5.0], [[0.0], [1.0]], v_max=1.0, perimeter_ids=["P0"], strategy="auction"
        )
    with pytest.raises(pc.AllocationError, match=r"v_max: must be a finite positive"):
        pc.reallocate_arrays(prev, [5.0], [[0.0], [1.0]], v_max=0.0, perimeter_ids=["P0"])


def test_real_merge_event_from_the_perimeter_set():
    if not hasattr(pc, "PerimeterSet"):
        pytest.skip("perimctl.PerimeterSet not available yet")
    a = pc.Perimeter(pc.circle(n=40, center=(-1.5, 0.0)), name="A", degree=3)
    b = pc.Perimeter(pc.circle(n=40, center=(1.5, 0.0)), name="B", degree=3)
    c = pc.Perimeter(pc.circle(n=30, radius=0.8, center=(0.0, 5.0)), name="C", degree=3)
    grow = pc.RadialMotion(rate=0.1, stop_radius=1.45)
    s = pc.PerimeterSet(
        [a, b, c],
        motions={"A": grow, "B": grow},
        merge_distance=0.2,
        split_delta=0.6,
        fov_area=0.5,
    )
    robots = np.array([[-2.5, 0.0], [2.5, 0.0], [0.0, 4.2], [0.0, 3.0]])
    ids = ["red", "green", "blue", "black"]
    prev = pc.allocate_robots(robots, list(s.perimeters.values()), v_max=0.5, robot_ids=ids)
    assert prev.assignment == ("A", "B", "C", "C")
    table_pers = list(s.perimeters.values())
    table = pc.exit_points(table_pers)
    events = [e for _ in range(45) for e in s.step(0.1)]
    assert [(e.kind, e.before, e.after) for e in events] == [("merge", ("A", "B"), ("A+B",))]
    pers = list(s.perimeters.values())
    # phase two with the N of phase one (the default, Algorithm 5 as printed): black
    # chooses alone, and the long merged perimeter is worth more to it than C
    for team in ("printed", "shared"):
        fr = pc.reallocate(prev, robots, pers, events, v_max=0.5, team=team)
        assert fr.allocation.assignment == ("A+B", "A+B", "C", "A+B")
        assert fr.outcome_of("black") is DIFF
    prev = pc.allocate_robots(
        robots, list(table_pers), v_max=0.5, robot_ids=ids, phase_two="sequential"
    )
    r = pc.reallocate(prev, robots, pers, events, v_max=0.5)
    assert r.robot_successor == ("A+B", "A+B", "C", "C")
    assert r.outcomes[:3] == (SAME, SAME, SAME)
    # printed Eq. 3.7, N updated per robot: the merged perimeter has two robots, so it
    # attracts black (C_e ~ N)
    assert r.allocation.assignment[3] == "A+B" and r.outcome_of("black") is DIFF
    # the per-robot share keeps black on C
    shared = pc.reallocate(prev, robots, pers, events, v_max=0.5, team="shared")
    assert shared.allocation.assignment == ("A+B", "A+B", "C", "C")
    # ... but the merged perimeter now beats C in black's visiting order (C, A, B -> A+B, C)
    assert shared.allocation.visiting_order[3] == ("A+B", "C")
    assert shared.outcome_of("black") is ORDER
    divide = pc.reallocate(prev, robots, pers, events, v_max=0.5, team="divide")
    assert divide.allocation.assignment == shared.allocation.assignment
    assert divide.outcomes == shared.outcomes and divide.allocation.team == "divide"
    # exit points must be recomputed after the merge
    with pytest.raises(pc.AllocationError, match=r"perimeter 'A': is gone; recompute"):
        table.coordinates(pers)
    (e,) = pc.exit_points(pers).pairs
    assert {e.perimeter_a, e.perimeter_b} == {"A+B", "C"}


@settings(max_examples=30, deadline=None)
@given(
    R=st.integers(0, 6),
    P=st.integers(1, 4),
    seed=st.integers(0, 2**16),
    method=st.sampled_from(["rank", "list"]),
)
def test_nothing_changed_means_same_task_for_everybody(R, P, seed, method):
    rng = np.random.default_rng(seed)
    L = rng.uniform(1, 20, P)
    d = rng.uniform(0, 10, (R, P))
    prev = pc.greedy_allocation(L, d, v_max=1.0, method=method)
    r = pc.reallocate_arrays(prev, L, d, v_max=1.0, perimeter_ids=prev.perimeter_ids, method=method)
    assert r.allocation.assignment == prev.assignment
    assert r.outcomes == (SAME,) * R


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 8),
    seed=st.integers(0, 10_000),
)
def test_order_change_test_equals_the_mapped_order_definition(n, seed):
    from perimctl.allocation.reallocation import _mapped_order, _order_changed

    rng = np.random.default_rng(seed)
    old = [f"o{k}" for k in range(n)]
    new = [f"n{k}" for k in range(int(rng.integers(1, n + 2)))]
    succ = {}
    for p in old:
        k = int(rng.integers(0, 3))  # vanished, one successor, or a split
        succ[p] = tuple(rng.choice(new, size=min(k, len(new)), replace=False).tolist())
    order = list(rng.permutation(old))
    mapped = list(_mapped_order(order, succ, new))
    rest = [q for q in new if q not in mapped]
    for new_order in (list(rng.permutation(new)), mapped + rest, rest + mapped):
        expected = _mapped_order(order, succ, new_order) != tuple(new_order)
        split = [p for p, qs in succ.items() if len(qs) > 1]
        assert _order_changed(order, succ, new_order, split) is expected


def test_reallocation_after_a_real_split_of_a_perimeter_set():
    """A PerimeterSet split (pinched ellipse) fed to reallocate: every robot of the parent
    gets a piece, the robot on each side keeps the piece on its side."""
    e = pc.Perimeter(pc.ellipse(n=80, a=2.5, b=1.0), name="E", degree=3)
    s = pc.PerimeterSet(
        [e],
        motions={"E": pc.PinchMotion(speed=0.2, squeeze=0.1, width=0.5)},
        merge_distance=0.3,
        split_delta=0.6,
        fov_area=0.5,
    )
    robots = np.array([[-2.4, 0.0], [2.4, 0.0]])
    before = pc.allocate_robots(robots, [e], v_max=0.5, robot_ids=("west", "east"))
    assert before.assignment == ("E", "E")
    events = [ev for _ in range(100) for ev in s.step(0.1)]
    assert [ev.kind for ev in events] == ["split"]
    pieces = list(s.perimeters.values())
    r = pc.reallocate(before, robots, pieces, events, v_max=0.5)
    west, east = sorted(pieces, key=lambda p: p.polygon.centroid.x)
    assert dict(r.successors)["E"] == tuple(sorted((west.name, east.name)))
    assert r.allocation.assignment == (west.name, east.name)
    # the same with the batched closest points of a SplineTables
    from perimctl.allocation.reallocation import _reallocate
    from perimctl.perimeter.fasteval import SplineTables

    r2 = _reallocate(before, robots, pieces, events, v_max=0.5, tables=SplineTables(),
                     length="polyline", strategy="greedy", method="rank", team=None,
                     count_self=None)  # fmt: skip
    assert r2.allocation.assignment == r.allocation.assignment
    assert r2.outcomes == r.outcomes
