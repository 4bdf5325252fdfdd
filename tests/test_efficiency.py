"""Coverage efficiency (Eq. 3.3-3.7, Algorithm 4) against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation.efficiency import _efficiency_inputs
from perimctl.allocation.testing import AnalyticCircle


def _algorithm4(L, d, N, v):
    """Algorithm 4 step by step (independent of the closed form in the package)."""
    tt = d / v
    ct = L / v
    ect = (tt + ct) / N
    return L / ect


def test_two_robots_two_circles_hand_computed():
    # circles of radius 1 and 2 -> L = 2 pi, 4 pi; robot 0 on circle 0, 3 m from circle 1
    L = np.array([2 * np.pi, 4 * np.pi])
    d = np.array([[0.0, 3.0], [1.0, 1.0]])
    ce = pc.coverage_efficiency(L, d, v_max=0.5)
    expected = [
        [0.5, 0.5 * 4 * np.pi / (3 + 4 * np.pi)],
        [0.5 * 2 * np.pi / (1 + 2 * np.pi), 0.5 * 4 * np.pi / (1 + 4 * np.pi)],
    ]
    assert_allclose(ce, expected, rtol=1e-14)
    for r in range(2):
        for p in range(2):
            assert_allclose(ce[r, p], _algorithm4(L[p], d[r, p], 1, 0.5), rtol=1e-13)


def test_on_the_curve_gives_exactly_n_vmax():
    # t_t = 0: C_e = L / (L / v / N) = N v whatever L is (this makes Eq. 3.27 moot)
    L = np.array([0.3, 7.1, 123.456])
    ce = pc.coverage_efficiency(L, np.zeros((1, 3)), [3, 3, 3], v_max=0.7)
    assert np.all(ce == 3 * 0.7)


@pytest.mark.parametrize("n", [0, 1, 2, 3, 5])
def test_printed_form_grows_linearly_with_allocated(n):
    L, d = np.array([10.0]), np.array([[4.0]])
    one = pc.coverage_efficiency(L, d, v_max=1.0)[0, 0]
    printed = pc.coverage_efficiency(L, d, [n], v_max=1.0)[0, 0]
    shared = pc.coverage_efficiency(L, d, [n], v_max=1.0, team="shared")[0, 0]
    N = max(1, n)
    assert_allclose(printed, N * one, rtol=1e-14)
    assert_allclose(shared, one / N, rtol=1e-14)
    assert_allclose(printed, _algorithm4(10.0, 4.0, N, 1.0), rtol=1e-14)


def test_count_self_adds_the_candidate():
    L, d = np.array([10.0, 10.0]), np.array([[0.0, 0.0]])
    ce = pc.coverage_efficiency(L, d, [0, 2], v_max=1.0, count_self=True)
    assert_allclose(ce, [[1.0, 3.0]], rtol=1e-14)
    assert pc.team_size([0, 1, 4]).tolist() == [1, 1, 4]
    assert pc.team_size([0, 1, 4], count_self=True).tolist() == [1, 2, 5]


def test_per_robot_speed_and_per_robot_allocated():
    L, d = np.array([4.0]), np.array([[1.0], [1.0]])
    ce = pc.coverage_efficiency(L, d, [[1], [2]], v_max=[1.0, 2.0])
    assert_allclose(ce[:, 0], [0.8, 2 * 2 * 0.8], rtol=1e-14)


def test_zero_robots_and_zero_perimeters_give_empty_matrices():
    assert pc.coverage_efficiency([5.0], np.zeros((0, 1)), v_max=1.0).shape == (0, 1)
    assert pc.coverage_efficiency(np.zeros(0), np.zeros((3, 0)), v_max=1.0).shape == (3, 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(v_max=0.0), r"v_max: must be a finite positive"),
        (dict(v_max=-1.0), r"v_max: must be a finite positive"),
        (dict(v_max=float("nan")), r"v_max: must be a finite positive"),
        (dict(v_max=[1.0, -2.0]), r"v_max\[1\]: must be a finite positive"),
        (dict(v_max=[1.0, 1.0, 1.0]), r"v_max: must be a scalar or have shape \(2,\)"),
        (dict(v_max=1.0, lengths=[1.0, 0.0]), r"lengths\[1\]: length must be finite and positive"),
        (dict(v_max=1.0, lengths=[np.nan, 1.0]), r"lengths\[0\]"),
        (dict(v_max=1.0, distances=[[0, 1], [np.nan, 1]]), r"distances\[1, 0\]: must be finite"),
        (dict(v_max=1.0, distances=[[0, -1], [0, 1]]), r"distances\[0, 1\]"),
        (dict(v_max=1.0, distances=[[0, 1, 2]]), r"distances: must have shape \(R, 2\)"),
        (dict(v_max=1.0, allocated=[0, -1]), r"allocated: must be non-negative"),
        (dict(v_max=1.0, allocated=[0.5, 1]), r"allocated: must be whole numbers"),
        (dict(v_max=1.0, allocated=[0, 1, 2]), r"allocated: must have shape"),
        (
            dict(v_max=1.0, team="crowd"),
            r"team: must be 'multiply' or 'divide' \(thesis aliases 'printed', 'shared'\)",
        ),
    ],
)
def test_bad_input_names_the_item(kwargs, match):
    args = dict(lengths=[1.0, 2.0], distances=[[0.0, 1.0], [1.0, 0.0]])
    args.update(kwargs)
    with pytest.raises(pc.AllocationError, match=match) as info:
        pc.coverage_efficiency(**args)
    assert isinstance(info.value, pc.InputError)


@settings(max_examples=40, deadline=None)
@given(
    L=st.floats(0.1, 100.0),
    d=st.floats(0.0, 100.0),
    dd=st.floats(0.01, 50.0),
    n=st.integers(0, 6),
    v=st.floats(0.05, 5.0),
)
def test_bounds_and_monotonicity(L, d, dd, n, v):
    ce = pc.coverage_efficiency([L, L, L + dd], [[d, d + dd, d]], [n, n, n], v_max=v)[0]
    N = max(1, n)
    assert 0 < ce[0] <= N * v * (1 + 1e-12)  # at most N v, reached on the curve
    assert ce[1] < ce[0]  # farther is worse
    if d > 1e-6:
        assert ce[2] > ce[0]  # longer is better when not on the curve
    assert_allclose(ce[0], _algorithm4(L, d, N, v), rtol=1e-12)


# -- adapter over perimeter objects ----------------------------------------------------------


def test_inputs_from_circles_match_the_analytic_answer():
    a = AnalyticCircle("A", center=(0.0, 0.0), radius=1.0)
    b = AnalyticCircle("B", center=(5.0, 0.0), radius=2.0)
    robots = np.array([[0.0, 3.0], [5.0, 0.5], [2.5, 0.0, 1.2]][:2])
    inp = pc.efficiency_inputs(robots, [a, b], length="spline")
    assert inp.perimeter_ids == ("A", "B")
    assert_allclose(inp.lengths, [2 * np.pi, 4 * np.pi], rtol=1e-14)
    expected_d = np.abs(np.hypot(robots[:, None, 0] - [0, 5], robots[:, None, 1]) - [1, 2])
    assert_allclose(inp.distances, expected_d, atol=1e-12)
    assert_allclose(np.linalg.norm(inp.entry_points - [[[0, 0], [5, 0]]], axis=2), [[1, 2]] * 2)
    poly = pc.efficiency_inputs(robots, [a, b])  # Eq. 3.4 incl. the closing segment
    assert_allclose(poly.lengths, [2 * np.pi, 4 * np.pi], rtol=1e-5)
    assert (poly.lengths < inp.lengths).all()


def test_poses_with_heading_are_accepted_and_zero_robots_is_valid():
    a = AnalyticCircle("A", radius=1.0)
    inp = pc.efficiency_inputs([[2.0, 0.0, 0.3]], [a])
    assert_allclose(inp.distances, [[1.0]], atol=1e-12)
    assert pc.efficiency_inputs(np.zeros((0, 2)), [a]).distances.shape == (0, 1)


def test_nan_pose_and_duplicate_names_are_rejected():
    a, b = AnalyticCircle("A"), AnalyticCircle("A", center=(4.0, 0.0))
    with pytest.raises(pc.AllocationError, match=r"robots\[2\]: pose must be finite"):
        pc.efficiency_inputs([[0, 0], [1, 1], [np.nan, 0]], [a])
    with pytest.raises(pc.AllocationError, match=r"perimeter 'A': appears twice"):
        pc.efficiency_inputs([[0, 0]], [a, b])
    with pytest.raises(pc.AllocationError, match=r"robots: positions must have shape"):
        pc.efficiency_inputs([[0, 0, 0, 0]], [a])


def test_circles_satisfy_the_protocol():
    assert isinstance(AnalyticCircle("A"), pc.PerimeterLike)


def test_real_perimeter_circle_if_available():
    Perimeter = getattr(pc, "Perimeter", None)
    if Perimeter is None:
        pytest.skip("perimctl.Perimeter not available yet")
    circ = Perimeter(pc.circle(n=40, radius=2.0), name="C", degree=3)
    inp = pc.efficiency_inputs([[5.0, 0.0], [0.0, 0.5]], [circ], length="spline")
    assert_allclose(inp.lengths, [4 * np.pi], rtol=1e-3)
    assert_allclose(inp.distances[:, 0], [3.0, 1.5], atol=1e-2)


def test_batched_closest_points_equal_the_per_perimeter_calls():
    from perimctl.perimeter.fasteval import SplineTables

    rng = np.random.default_rng(5)
    pers = [
        pc.Perimeter(
            pc.circle(n=30, radius=1.0 + 0.3 * k, center=(5.0 * k, 0.0)), name=f"P{k}", degree=7
        )
        for k in range(4)
    ]
    x = rng.uniform(-3, 18, (9, 2))
    plain = pc.efficiency_inputs(x, pers)
    fast = _efficiency_inputs(x, pers, length="polyline", tables=SplineTables())
    assert fast.perimeter_ids == plain.perimeter_ids
    assert_allclose(fast.lengths, plain.lengths, rtol=0, atol=0)
    assert_allclose(fast.distances, plain.distances, rtol=1e-12, atol=1e-12)
    assert_allclose(fast.entry_points, plain.entry_points, rtol=0, atol=1e-10)
    # independent check: a circle's distance is | |x - c| - r |
    c = np.array([[5.0 * k, 0.0] for k in range(4)])
    r = 1.0 + 0.3 * np.arange(4)
    exact = np.abs(np.linalg.norm(x[:, None] - c[None], axis=-1) - r)
    assert_allclose(fast.distances, exact, atol=1e-4)  # the spline is close to the circle


def test_tables_are_ignored_for_other_perimeter_types():
    from perimctl.allocation.testing import AnalyticCircle as C
    from perimctl.perimeter.fasteval import SplineTables

    pers = [C("a", (0, 0), 1.0), C("b", (4, 0), 2.0)]
    inp = _efficiency_inputs([[0.0, 3.0]], pers, length="polyline", tables=SplineTables())
    assert_allclose(inp.distances, [[2.0, np.hypot(4, 3) - 2.0]], rtol=1e-12)


# -- the team option: new names and thesis aliases ---------------------------------------------


@pytest.mark.parametrize(
    ("value", "canonical"),
    [("multiply", "multiply"), ("printed", "multiply"), ("divide", "divide"), ("shared", "divide")],
)
def test_canonical_team_maps_aliases_to_the_names_that_say_what_they_do(value, canonical):
    assert pc.canonical_team(value) == canonical
    assert pc.TEAM_ALIASES[value] == canonical


@pytest.mark.parametrize("bad", ["Printed", "", None, 1, "crowd"])
def test_canonical_team_rejects_anything_else_naming_the_field(bad):
    with pytest.raises(pc.AllocationError, match=r"^swap_team: must be 'multiply' or 'divide'"):
        pc.canonical_team(bad, field="swap_team")


def test_team_aliases_are_read_only():
    with pytest.raises(TypeError):
        pc.TEAM_ALIASES["more"] = "multiply"  # type: ignore[index]


@pytest.mark.parametrize(("alias", "name"), [("printed", "multiply"), ("shared", "divide")])
@pytest.mark.parametrize("n", [0, 1, 3])
def test_both_spellings_give_identical_efficiencies(alias, name, n):
    L, d = np.array([10.0, 3.0]), np.array([[4.0, 0.5], [0.0, 2.0]])
    a = pc.coverage_efficiency(L, d, [n, 2], v_max=0.7, team=alias)
    b = pc.coverage_efficiency(L, d, [n, 2], v_max=0.7, team=name)
    assert np.array_equal(a, b)
    N = np.maximum([n, 2], 1)
    base = 0.7 * L / (d + L)
    assert_allclose(b, base * N if name == "multiply" else base / N, rtol=1e-14)


def test_default_team_multiplies_by_n():
    L, d = np.array([10.0]), np.array([[4.0]])
    assert_allclose(
        pc.coverage_efficiency(L, d, [3], v_max=1.0),
        pc.coverage_efficiency(L, d, [3], v_max=1.0, team="multiply"),
        rtol=0,
    )
