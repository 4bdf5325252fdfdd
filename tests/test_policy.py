"""Allocation policies: the protocols, the reference policies against the plain functions."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from allocation_scenes import pieces, random_circles, spline_scene
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation._cache import _AllocationCache
from perimctl.allocation.reallocation import _reallocate
from perimctl.allocation.swap import _decide_swap
from perimctl.allocation.testing import AnalyticCircle as C
from perimctl.perimeter.fasteval import SplineTables

POLICIES = [pc.GreedyAllocation, pc.OptimalAllocation]


def _same_allocation(a, b):
    assert a.assignment == b.assignment and a.slot == b.slot
    assert a.perimeter_ids == b.perimeter_ids and a.robot_ids == b.robot_ids
    assert a.visiting_order == b.visiting_order and a.uncovered == b.uncovered
    assert (a.strategy, a.team, a.count_self) == (b.strategy, b.team, b.count_self)
    assert np.array_equal(a.efficiency, b.efficiency)  # bit for bit
    assert np.array_equal(a.utility, b.utility)
    assert (a.entry_points is None) == (b.entry_points is None)
    if a.entry_points is not None:
        assert np.array_equal(a.entry_points, b.entry_points)


def _same_reallocation(r, s):
    _same_allocation(r.allocation, s.allocation)
    assert r.outcomes == s.outcomes and r.robot_successor == s.robot_successor
    assert r.successors == s.successors


def _world_swap(vis, position, pers, exits, counts, *, v_max, team, cache):
    """What ``World`` does today at an exit point (``_Run._exit_swaps``)."""
    name, j = vis.perimeter, vis.last
    others = [counts.get(e.other(name), 0) for e in exits.exits_at(name, j)]
    if pc.swap_ruled_out(counts.get(name, 1), others, team=team):
        return None
    return _decide_swap(
        vis, position, pers, exits, counts, v_max=v_max, team=team, rule="arc", cache=cache,
        unvisited=False,
    )  # fmt: skip


# -- the protocols ------------------------------------------------------------------------------


class _FirstComeFirstServed:
    """A user's policy, subclassing nothing: robot k takes perimeter k mod P, never swaps."""

    def __init__(self):
        self.runs = 0

    def reset(self):
        self.runs += 1

    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        R, P = len(positions), len(perimeters)
        d = np.full((R, P), 1e6)
        d[np.arange(R), np.arange(R) % P] = 0.0
        return pc.greedy_allocation(
            [p.length for p in perimeters], d, v_max=v_max, robot_ids=robot_ids,
            perimeter_ids=[p.name for p in perimeters], method="list",
        )  # fmt: skip

    def reallocate(self, previous, positions, perimeters, events, *, v_max):
        return pc.reallocate(previous, positions, perimeters, events, v_max=v_max)

    def decide_swap(self, visited, position, perimeters, exits, counts, *, v_max):
        return None


class _AllocateOnly:
    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        raise NotImplementedError


def _drive(policy: pc.AllocationPolicy, positions, perimeters, names):
    """A minimal caller typed against the protocol, as the simulator is."""
    if hasattr(policy, "reset"):
        policy.reset()
    a = policy.allocate(positions, perimeters, robot_ids=names, v_max=0.5)
    r = policy.reallocate(a, positions, perimeters, (), v_max=0.5)
    return a, r


def test_a_users_policy_satisfies_the_protocols_without_a_base_class():
    user = _FirstComeFirstServed()
    assert isinstance(user, pc.AllocationPolicy) and isinstance(user, pc.SwapPolicy)
    assert not issubclass(type(user), pc.GreedyAllocation)
    L, R = pieces()
    x = np.array([[-2.5, 0.0], [3.5, 0.0], [0.0, 0.0]])
    a, r = _drive(user, x, [L, R], ("a", "b", "c"))
    assert a.assignment == ("L", "R", "L") and user.runs == 1
    assert r.allocation.robot_ids == ("a", "b", "c")
    v = pc.VisitedSamples.start("L", 24, index=0)
    assert user.decide_swap(v, L.samples[0], {"L": L, "R": R}, None, {}, v_max=0.5) is None


def test_an_object_without_the_methods_is_not_a_policy():
    assert not isinstance(_AllocateOnly(), pc.AllocationPolicy)
    assert not isinstance(_AllocateOnly(), pc.SwapPolicy)
    assert not isinstance(object(), pc.AllocationPolicy)


@pytest.mark.parametrize("policy", POLICIES)
def test_reference_policies_satisfy_both_protocols(policy):
    p = policy()
    assert isinstance(p, pc.AllocationPolicy) and isinstance(p, pc.SwapPolicy)
    assert callable(p.reset)


# -- configuration --------------------------------------------------------------------------------


@pytest.mark.parametrize("policy", POLICIES)
def test_configuration_is_keyword_only_frozen_and_canonical(policy):
    with pytest.raises(TypeError):
        policy("spline")
    p = policy(team="shared", swap_team="shared")
    assert (p.team, p.swap_team) == ("divide", "divide")
    assert p == policy() and hash(p) == hash(policy())  # the memo is not configuration
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.team = "divide"
    q = dataclasses.replace(p, length="spline")
    assert q.length == "spline" and q._memo is not p._memo


@pytest.mark.parametrize("policy", POLICIES)
def test_copies_and_pickles_start_with_an_empty_memo(policy):
    import copy
    import pickle

    L, R = pieces()
    t = pc.exit_points([L, R])
    p = policy()
    v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    d = p.decide_swap(v, L.samples[0], {"L": L, "R": R}, t, {"L": 3, "R": 1}, v_max=0.5)
    assert d.swap and len(p._memo.swaps) > 0
    for q in (copy.copy(p), copy.deepcopy(p), pickle.loads(pickle.dumps(p))):
        assert q == p and q._memo is not p._memo and len(q._memo.swaps) == 0
        assert q.decide_swap(v, L.samples[0], {"L": L, "R": R}, t, {"L": 3, "R": 1}, v_max=0.5) == d


def test_greedy_defaults_are_the_thesis():
    p = pc.GreedyAllocation()
    assert (p.method, p.length, p.team, p.swap_team, p.exit_swaps) == (
        "rank",
        "polyline",
        "divide",
        "divide",
        True,
    )
    assert (p.phase_two, p.unvisited) == ("frozen", "everywhere")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(team="crowd"), r"^team: must be 'multiply' or 'divide' \(thesis aliases"),
        (dict(swap_team="N"), r"^swap_team: must be 'multiply' or 'divide'"),
        (dict(length="chord"), r"^length: must be 'polyline' or 'spline', got 'chord'"),
        (dict(exit_swaps=1), r"^exit_swaps: must be True or False, got 1"),
    ],
)
@pytest.mark.parametrize("policy", POLICIES)
def test_bad_configuration_names_the_field(policy, kwargs, match):
    with pytest.raises(pc.InputError, match=match):
        policy(**kwargs)


def test_greedy_method_is_checked():
    with pytest.raises(pc.AllocationError, match=r"^method: must be 'rank' or 'list', got 'x'"):
        pc.GreedyAllocation(method="x")


# -- the reference policies do what the plain functions do ------------------------------------


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    R=st.integers(1, 7),
    method=st.sampled_from(["rank", "list"]),
    length=st.sampled_from(["polyline", "spline"]),
    team=st.sampled_from(["multiply", "divide", "printed", "shared"]),
)
def test_allocate_is_allocate_robots(seed, R, method, length, team):
    rng = np.random.default_rng(seed)
    pers = random_circles(seed, 4)
    x = rng.uniform(-20, 20, (R, 2))
    names = tuple(f"r{k}" for k in range(R))
    for policy, kw in (
        (pc.GreedyAllocation(method=method, length=length, team=team), dict(method=method)),
        (pc.OptimalAllocation(length=length, team=team), dict(strategy="optimal")),
    ):
        got = policy.allocate(x, pers, robot_ids=names, v_max=0.5)
        want = pc.allocate_robots(
            x, pers, v_max=0.5, robot_ids=names, length=length, team=team, **kw
        )
        _same_allocation(got, want)


def _split_scene():
    """A real PerimeterSet split (pinched ellipse) beside a static circle, four robots."""
    e = pc.Perimeter(pc.ellipse(n=80, a=2.5, b=1.0), name="E", degree=3)
    c = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(0.0, 4.0)), name="C", degree=3)
    s = pc.PerimeterSet(
        [e, c],
        motions={"E": pc.PinchMotion(speed=0.2, squeeze=0.1, width=0.5)},
        merge_distance=0.3,
        split_delta=0.6,
        fov_area=0.5,
    )
    robots = np.array([[-2.4, 0.0], [2.4, 0.0], [0.0, 5.2], [0.5, 2.5]])
    events = [ev for _ in range(100) for ev in s.step(0.1)]
    assert [ev.kind for ev in events] == ["split"]
    return [e, c], robots, events, list(s.perimeters.values())


@pytest.mark.parametrize("method", ["rank", "list"])
@pytest.mark.parametrize("team", ["multiply", "divide"])
@pytest.mark.parametrize("strategy", ["greedy", "optimal"])
def test_reallocate_is_reallocate_with_the_simulators_tables(strategy, team, method):
    before_pers, robots, events, after = _split_scene()
    names = ("w", "e", "n", "m")
    if strategy == "greedy":
        policy = pc.GreedyAllocation(method=method, team=team)
    else:
        policy = pc.OptimalAllocation(team=team)
    prev = policy.allocate(robots, before_pers, robot_ids=names, v_max=0.5)
    kw = dict(v_max=0.5, strategy=strategy, method=method, length="polyline")
    tables = SplineTables()
    tables.batch(before_pers)  # warm, as the simulator's are
    want = _reallocate(prev, robots, after, events, tables=tables, team=None, count_self=None,
                       **kw)  # fmt: skip
    got = policy.reallocate(prev, robots, after, events, v_max=0.5)
    _same_reallocation(got, want)
    again = policy.reallocate(prev, robots, after, events, v_max=0.5)  # its tables now warm
    _same_reallocation(again, want)
    plain = pc.reallocate(prev, robots, after, events, **kw)  # per-perimeter closest points
    assert got.allocation.assignment == plain.allocation.assignment
    assert_allclose(got.allocation.efficiency, plain.allocation.efficiency, rtol=1e-12, atol=0)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    swap_team=st.sampled_from(["divide", "multiply"]),
    splines=st.booleans(),
)
def test_decide_swap_is_what_the_simulator_does(seed, swap_team, splines):
    rng = np.random.default_rng(seed)
    pers = spline_scene(seed, 7) if splines else random_circles(seed, 7)
    table = pc.exit_points(pers)
    by_name = {p.name: p for p in pers}
    # robots per perimeter; some perimeters absent (no robot; the own one then counts 1);
    # the first one crowded ("divide") or alone ("multiply"): its robots must be decided
    counts = {p.name: int(rng.integers(1, 4)) for p in pers if rng.random() < 0.8}
    counts[pers[0].name] = 3 if swap_team == "divide" else 1
    for p in pers[1:]:
        if p.name in counts:
            counts[p.name] = min(counts[p.name], 1) if swap_team == "divide" else counts[p.name]
    policies = [pc.GreedyAllocation(swap_team=swap_team), pc.OptimalAllocation(swap_team=swap_team)]
    cache = _AllocationCache()
    n_decided = 0
    for _ in range(2):  # the second round from the memo
        for p in pers:
            n = len(p.samples)
            for j in range(n):
                if not table.is_exit(p.name, j):
                    continue
                v = pc.VisitedSamples.start(p.name, n, index=(j - 1) % n).advance(j)
                pos = p.samples[j] + rng.normal(0, 0.05, 2)
                want = _world_swap(
                    v, pos, by_name, table, counts, v_max=0.5, team=swap_team, cache=cache
                )
                for policy in policies:
                    assert policy.decide_swap(v, pos, by_name, table, counts, v_max=0.5) == want
                n_decided += want is not None
    assert n_decided > 0


def test_decide_swap_off_and_away_from_exit_points():
    L, R = pieces()
    t = pc.exit_points([L, R])
    at_exit = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    args = (L.samples[0], {"L": L, "R": R}, t, {"L": 3, "R": 1})
    assert pc.GreedyAllocation().decide_swap(at_exit, *args, v_max=0.5).swap
    assert pc.GreedyAllocation(exit_swaps=False).decide_swap(at_exit, *args, v_max=0.5) is None
    away = pc.VisitedSamples.start("L", 24, index=4).advance(5)
    assert pc.GreedyAllocation().decide_swap(away, *args, v_max=0.5) is None
    alone = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    assert pc.GreedyAllocation().decide_swap(alone, *args[:3], {"R": 1}, v_max=0.5) is None


def test_reset_drops_the_memo_and_keeps_the_decisions():
    pers = random_circles(7, 5)
    table = pc.exit_points(pers)
    by_name = {p.name: p for p in pers}
    counts = {p.name: 0 for p in pers} | {pers[0].name: 3}  # crowded: decided, not ruled out
    policy = pc.GreedyAllocation()
    p = pers[0]
    j = next(j for j in range(len(p.samples)) if table.is_exit(p.name, j))
    v = pc.VisitedSamples.start(p.name, len(p.samples), index=j)
    first = policy.decide_swap(v, p.samples[j], by_name, table, counts, v_max=0.5)
    assert first is not None and len(policy._memo.swaps) > 0
    policy.reset()
    assert len(policy._memo.swaps) == 0
    assert policy.decide_swap(v, p.samples[j], by_name, table, counts, v_max=0.5) == first


def test_the_memo_never_serves_another_object():
    """A new perimeter object under the same name, with the same id() as a freed one
    possibly, is a new entry: the decision follows the new geometry."""
    policy = pc.GreedyAllocation()
    b = C("B", (3.0, 0.0), 1.0, n_knots=8)
    counts = {"A": 3, "B": 0}
    decisions = []
    for r in (1.0, 2.5, 1.0, 2.5):
        a = C("A", (0.0 - r, 0.0), r, n_knots=8)  # the previous one is freed
        t = pc.exit_points([a, b])
        j = t.between("A", "B").index_a
        v = pc.VisitedSamples.start("A", 8, index=j)
        got = policy.decide_swap(v, a.samples[j], {"A": a, "B": b}, t, counts, v_max=0.5)
        want = pc.decide_swap(v, a.samples[j], [a, b], t, counts, v_max=0.5)
        assert got == dataclasses.replace(want, own_unvisited_length=None)
        decisions.append(got.own_efficiency)
    assert decisions[0] == decisions[2]


# -- a whole simulation: every answer of the policy, asked again of the plain functions ----------


@pytest.mark.parametrize(
    "name", ["exp3_split", "exp3_split:other-readings", "merge_demo", "split_demo", "exp4_merge"]
)
def test_every_answer_the_simulator_got_is_the_plain_functions_answer(name, monkeypatch):
    """The simulator asks its policy; each answer equals what the plain public functions
    give on the same inputs, called as the simulator called them before the policies
    (``reallocate(tables=)``; ``swap_ruled_out`` then ``decide_swap(cache=,
    unvisited=False)``)."""
    from perimctl.allocation.policy import _ReferencePolicy

    calls = {"allocate": [], "reallocate": [], "decide_swap": []}
    orig = {k: getattr(_ReferencePolicy, k) for k in calls}

    def allocate(self, positions, perimeters, **kw):
        out = orig["allocate"](self, positions, perimeters, **kw)
        calls["allocate"].append((self, np.array(positions), list(perimeters), kw, out))
        return out

    def reallocate(self, previous, positions, perimeters, events=(), **kw):
        out = orig["reallocate"](self, previous, positions, perimeters, events, **kw)
        snap = (self, previous, np.array(positions), list(perimeters), tuple(events), kw, out)
        calls["reallocate"].append(snap)
        return out

    def decide_swap(self, visited, position, perimeters, exits, counts, **kw):
        out = orig["decide_swap"](self, visited, position, perimeters, exits, counts, **kw)
        snap = (self, visited, np.array(position), dict(perimeters), exits, dict(counts), kw, out)
        calls["decide_swap"].append(snap)
        return out

    for k, f in (("allocate", allocate), ("reallocate", reallocate), ("decide_swap", decide_swap)):
        monkeypatch.setattr(_ReferencePolicy, k, f)
    base, _, variant = name.partition(":")
    sc = pc.load_scenario(base)
    if variant:  # the other readings of Eq. 3.7 and Algorithm 5, under which Exp. 3's
        # robots are asked to swap at the pieces' exit points (under the default ones, the
        # reallocation at the split already gives 2 + 2 and no robot may swap)
        alloc = dataclasses.replace(sc.allocation, phase_two="sequential", team="multiply")
        sc = dataclasses.replace(sc, allocation=alloc)
    pc.World.from_scenario(sc).run()
    monkeypatch.undo()
    assert calls["allocate"] and calls["reallocate"]
    a = sc.allocation
    for policy, positions, perimeters, kw, out in calls["allocate"]:
        assert policy == _policy_of(sc)
        want = pc.allocate_robots(
            positions, perimeters, v_max=kw["v_max"], robot_ids=kw["robot_ids"],
            strategy=a.strategy, method=a.method, length=a.length, team=a.team,
            phase_two=a.phase_two,
        )  # fmt: skip
        _same_allocation(out, want)
    tables = SplineTables()
    for _, previous, positions, perimeters, events, kw, out in calls["reallocate"]:
        want = _reallocate(
            previous, positions, perimeters, events, tables=tables, v_max=kw["v_max"],
            strategy=a.strategy, method=a.method, length=a.length, team=None, count_self=None,
        )  # fmt: skip
        _same_reallocation(out, want)
    cache = _AllocationCache()
    for _, visited, position, perimeters, exits, counts, kw, out in calls["decide_swap"]:
        want = _world_swap(
            visited, position, perimeters, exits, counts, v_max=kw["v_max"],
            team=a.swap_team, cache=cache,
        )  # fmt: skip
        assert out == want
    if variant:  # robots reach exit points of the two pieces and are asked
        assert calls["decide_swap"]


def _policy_of(scenario):
    a = scenario.allocation
    kw = dict(length=a.length, team=a.team, swap_team=a.swap_team, exit_swaps=a.exit_swaps,
              phase_two=a.phase_two, unvisited=a.unvisited)
    if a.strategy == "optimal":
        return pc.OptimalAllocation(**kw)
    return pc.GreedyAllocation(method=a.method, **kw)
