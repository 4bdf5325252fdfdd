"""The integrated simulator: convergence, limits, clearance, reference continuity, logs."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import perimctl as pc
from perimctl.sim.result import _ARRAYS


@pytest.fixture(scope="module")
def circle_run():
    return pc.World.from_scenario(pc.load_scenario("single_circle")).run()


@pytest.fixture(scope="module")
def collision_run():
    return pc.World.from_scenario(pc.load_scenario("collision_course")).run()


@pytest.fixture(scope="module")
def merge_run():
    return pc.World.from_scenario(pc.load_scenario("merge_demo")).run(duration=20.0)


@pytest.fixture(scope="module")
def split_run():
    return pc.World.from_scenario(pc.load_scenario("split_demo")).run()


@pytest.fixture(scope="module")
def dynamic_run():
    return pc.World.from_scenario(pc.load_scenario("dynamic_demo")).run(duration=20.0)


def _tracking(res):
    return res.phase == res.phase_code("tracking")


def test_single_robot_converges_to_a_static_circle(circle_run):
    res = circle_run
    s = res.summary()["robots"][0]
    assert s["time_to_converge"] is not None and s["time_to_converge"] < 20.0
    assert s["final_perimeter"] == "circle"
    # steady state: the last 30 s, tracking all along, RMS position error < 5 cm
    tail = res.time >= 30.0
    assert _tracking(res)[tail, 0].all()
    e = np.hypot(res.errors[tail, 0, 0], res.errors[tail, 0, 1])
    assert np.sqrt(np.mean(e**2)) < 0.05
    # the robot really is on the circle of radius 2 (independent of the logged error)
    r = np.hypot(res.poses[tail, 0, 0], res.poses[tail, 0, 1])
    assert_allclose(r, 2.0, atol=0.05)


@pytest.mark.parametrize("xi,wn", [(0.7, 1.0), (0.5, 1.2)])
def test_small_error_decays_at_the_designed_rate(xi, wn):
    """On a circle (constant v_d, w_d) the error decays as the designed poles predict.

    The logged errors are projected on the modes of the linearised closed loop
    (Eq. 3.16 with the scheduled gains): its eigenvalues are the design poles of
    Eq. 3.17 and the oscillating mode's magnitude decays as exp(-xi wn t) (within
    20 % is asked; the simulation gives it to a few per cent).
    """
    text = f"""
    [simulation]
    duration = 9.0
    dt = 0.01
    [controller]
    xi = {xi}
    wn = {wn}
    reference_speed = 0.3
    [perimeter]
    update_interval = 0.01
    [[robots]]
    pose = [2.06, 0.0, 1.5707963267948966]
    [[perimeters]]
    shape = {{ kind = "circle", radius = 2.0, n = 60 }}
    """
    res = pc.World.from_scenario(
        pc.scenario_from_toml(textwrap.dedent(text), source="decay.toml")
    ).run()
    assert _tracking(res)[:, 0].all()
    vd, wd = res.references[:, 0, 3], res.references[:, 0, 4]
    assert_allclose(vd, 0.3, rtol=1e-9)
    assert_allclose(wd, 0.15, rtol=1e-6)  # kappa * v_d on the circle of radius 2
    g = pc.GainSchedule(xi=xi, wn=wn)(0.3, 0.15)
    a = np.array([[0.0, 0.15, 0.0], [-0.15, 0.0, 0.3], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    k = np.array([[float(g.k1), 0.0, 0.0], [0.0, float(g.k2), float(g.k3)]])
    lam, vec = np.linalg.eig(a - b @ k)
    design = np.sort_complex([*np.roots([1, 2 * xi * wn, wn**2]).tolist(), -2 * xi * wn])
    assert_allclose(np.sort_complex(lam), design, atol=1e-9)
    z = np.linalg.solve(vec, res.errors[:, 0, :].T).T  # modal coordinates
    pair = int(np.argmax(np.abs(lam.imag)))
    sel = (res.time > 1.0) & (res.time < 8.0)
    rate = -np.polyfit(res.time[sel], np.log(np.abs(z[sel, pair])), 1)[0]
    assert rate == pytest.approx(xi * wn, rel=0.05)


@pytest.mark.parametrize("fixture", ["circle_run", "collision_run", "merge_run", "dynamic_run"])
def test_actuator_limits_are_never_exceeded(fixture, request):
    res = request.getfixturevalue(fixture)
    assert np.all(np.abs(res.commands[..., 0]) <= res.v_max * (1 + 1e-12))
    assert np.all(np.abs(res.commands[..., 1]) <= res.w_max * (1 + 1e-12))
    # and the poses really move no faster than the limits allow
    step = np.hypot(*np.diff(res.poses[..., :2], axis=0).transpose(2, 0, 1))
    assert np.all(step <= res.v_max * res.dt * (1 + 1e-9))


def test_collision_course_never_closer_than_two_radii(collision_run):
    res = collision_run
    d = res.interrobot_distance()
    assert d.min() >= 2 * res.robot_radius
    assert d[0] == pytest.approx(1.2)
    # they did meet: without avoidance they would have closed in within a few seconds
    assert d.min() < 0.6
    # and afterwards both are tracking the circle
    assert _tracking(res)[-1].all()


@pytest.mark.parametrize("fixture", ["merge_run", "dynamic_run", "split_run"])
def test_built_in_scenarios_keep_clearance(fixture, request):
    res = request.getfixturevalue(fixture)
    assert res.interrobot_distance().min() >= 2 * res.robot_radius


def _max_tracking_jump(res, k0, k1):
    """Largest reference-point jump between consecutive rows in [k0, k1) while tracking."""
    trk = _tracking(res)
    both = trk[k0:k1] & trk[k0 + 1 : k1 + 1]
    ref = res.references[..., :2]
    jump = np.linalg.norm(ref[k0 + 1 : k1 + 1] - ref[k0:k1], axis=2)
    return float(np.max(np.where(both, jump, 0.0))), both


def test_reference_is_continuous_through_a_merge(merge_run):
    res = merge_run
    (ev,) = res.events
    assert ev.kind == "merge" and ev.before == ("L", "R")
    k = round(ev.t / res.dt)
    # both robots were tracking across the event and now follow the merged perimeter
    assert _tracking(res)[k - 5 : k + 5].all()
    assert {res.assigned_id(k + 1, r) for r in range(2)} == {"L+R"}
    assert {res.assigned_id(k - 1, r) for r in range(2)} == {"L", "R"}
    jump, both = _max_tracking_jump(res, k - 20, k + 20)
    # reference speed * dt plus what the curve moved (5 cm/s * 0.25 s) plus the merge's
    # local change of the curve near the robots: a few centimetres, not a restart
    assert both.all()
    assert jump < 0.3 * res.dt + 0.05


def test_reference_is_continuous_through_a_split(split_run):
    res = split_run
    splits = [e for e in res.events if e.kind == "split"]
    assert len(splits) == 1
    ev = splits[0]
    k = round(ev.t / res.dt)
    after = {res.assigned_id(k + 1, r) for r in range(res.n_robots)}
    assert after <= set(ev.after)
    jump, both = _max_tracking_jump(res, k - 20, k + 1)
    assert both[-1].any()
    assert jump < 0.3 * res.dt + 0.05
    # at the end each piece is covered by a tracking robot
    final = res.summary()["coverage"][-1]
    assert final["n_perimeters"] == 2 and final["n_covered"] == 2


def test_split_pieces_get_robots(split_run):
    res = split_run
    ends = [r["final_perimeter"] for r in res.summary()["robots"]]
    assert all(e is not None and e.startswith("E.") for e in ends)
    assert len(set(ends)) == 2


def test_log_reloads_identically(dynamic_run, tmp_path):
    res = dynamic_run
    back = pc.SimulationResult.load(res.save(tmp_path / "log.npz"))
    for name in _ARRAYS:
        assert_array_equal(getattr(res, name), getattr(back, name))
    assert back.summary() == res.summary()
    assert len(back.snapshots) == len(res.snapshots)
    for a, b in zip(res.snapshots, back.snapshots, strict=True):
        assert a.t == b.t and a.ids == b.ids
        for pid in a.ids:
            assert_array_equal(a.calculated[pid], b.calculated[pid])


def test_same_seed_same_run_and_seed_matters():
    sc = pc.load_scenario("dynamic_demo").with_overrides(duration=3.0)
    a = pc.World.from_scenario(sc).run()
    b = pc.World.from_scenario(sc).run()
    assert_array_equal(a.poses, b.poses)
    c = pc.World.from_scenario(sc.with_overrides(seed=99)).run()
    assert not np.array_equal(a.snapshots[-1].samples["circle"], c.snapshots[-1].samples["circle"])


def test_summary_names_the_robots_in_scenario_order(dynamic_run):
    # The exact key set is checked in tests/test_result.py.
    s = dynamic_run.summary()
    assert [r["name"] for r in s["robots"]] == ["red", "green", "blue", "black"]
    assert len(s["coverage"]) == 21  # t = 0, 1, ..., 20 s
    last = s["coverage"][-1]
    assert last["n_perimeters"] == 3
    assert last["n_covered"] == 3 and last["n_tracking"] == 4  # every perimeter covered


def test_non_finite_state_raises_a_named_error(monkeypatch):
    import perimctl.sim._engine as engine
    from perimctl._kernels.team import TeamArrays

    real = engine.team_step
    calls = []

    def broken(arrays, *args):
        calls.append(1)
        finite, left = real(arrays, *args)
        if len(calls) == 6:  # the sixth step goes wrong
            TeamArrays(*arrays).new_poses[0, 1] = np.nan  # (the record crosses flattened)
            finite = False
        return finite, left

    monkeypatch.setattr(engine, "team_step", broken)
    with pytest.raises(
        pc.SimulationError,
        match=r"robot 'red': non-finite pose or command at step 5 \(t = 0\.250 s\)",
    ):
        pc.World.from_scenario(pc.load_scenario("single_circle")).run(duration=2.0)


SWAP = """
[simulation]
duration = 40.0
dt = 0.05
[[robots]]
name = "a"
pose = [-3.5, -2.5, 0.0]
[[robots]]
name = "b"
pose = [-3.5, 2.5, 0.0]
[[robots]]
name = "c"
pose = [-6.0, 0.0, 0.0]
[[robots]]
name = "d"
pose = [-1.0, -3.0, 0.0]
[[perimeters]]
name = "big"
shape = { kind = "circle", radius = 2.5, n = 50, center = [-3.5, 0.0] }
[[perimeters]]
name = "small"
shape = { kind = "circle", radius = 1.5, n = 40, center = [2.5, 0.0] }
"""


@pytest.mark.parametrize("exit_swaps", [True, False])
def test_exit_point_swap_rebalances_three_one_into_two_two(exit_swaps):
    """Printed Eq. 3.7 crowds three robots on the big circle; at its exit point one
    robot compares C_e per robot (Sec. 3.3.5) and moves to the small one, once."""
    text = SWAP + f"[allocation]\nexit_swaps = {str(exit_swaps).lower()}\n"
    res = pc.World.from_scenario(pc.scenario_from_toml(text, source="swap.toml")).run()
    assert [res.assigned_id(0, r) for r in range(4)] == ["big", "big", "big", "small"]
    final = [r["final_perimeter"] for r in res.summary()["robots"]]
    if exit_swaps:
        assert len(res.swaps) == 1
        (sw,) = res.swaps
        assert (sw.before, sw.after) == ("big", "small")
        assert sorted(final) == ["big", "big", "small", "small"]
        k = round(sw.t / res.dt)
        assert res.assigned_id(k + 1, res.robot_names.index(sw.robot)) == "small"
    else:
        assert res.swaps == () and final == ["big", "big", "big", "small"]
    assert res.interrobot_distance().min() >= 2 * res.robot_radius


@pytest.mark.parametrize("seed", range(5))
def test_local_projection_matches_the_closest_point(seed):
    """The cheap Newton carry after a refit (the world's batched kernel) equals the
    windowed closest point."""
    from perimctl._kernels.frames import _carry_many
    from perimctl.perimeter.fasteval import SplineTables

    rng = np.random.default_rng(seed)
    per = pc.Perimeter(pc.rough_circle(n=60, radius=2.0, seed=seed), degree=20)
    moved = per.refit(per.samples + rng.normal(scale=0.01, size=per.samples.shape))
    u = rng.uniform(0, 1, 16)
    q = per.evaluate(u)
    slot = np.zeros(u.size, dtype=np.int64)
    old_tab = SplineTables().batch([per]).kernel_tables()
    new_tab = SplineTables().batch([moved]).kernel_tables()
    got = u.copy()
    _carry_many(old_tab, slot, new_tab, slot, got, 3, 0.05)
    cp = moved.closest_point(q, near=u)
    # same point to well below a micrometre, and never farther than the closest point
    assert np.linalg.norm(moved.evaluate(got) - cp.point, axis=1).max() < 1e-8
    assert np.all(np.linalg.norm(moved.evaluate(got) - q, axis=1) <= cp.distance + 1e-12)


def test_failed_perimeter_update_names_the_step(monkeypatch):
    from perimctl.perimeter import PerimeterSet

    def boom(self, dt):
        raise pc.InputError("perimeter 'X'", "exploded")

    monkeypatch.setattr(PerimeterSet, "step", boom)
    with pytest.raises(
        pc.SimulationError, match=r"perimeter update at step 5 \(t = 0\.250 s\).*'X': exploded"
    ):
        pc.World.from_scenario(pc.load_scenario("single_circle")).run(duration=1.0)


@pytest.mark.parametrize("name", sorted(pc.list_scenarios()))
def test_every_builtin_runs_short_within_limits_and_apart(name):
    duration = 2.0 if name.startswith("swarm") else 10.0  # (the swarm: 512 robots)
    res = pc.World.from_scenario(pc.load_scenario(name)).run(duration=duration)
    assert np.all(np.abs(res.commands[..., 0]) <= res.v_max * (1 + 1e-12))
    assert np.all(np.abs(res.commands[..., 1]) <= res.w_max * (1 + 1e-12))
    if res.n_robots > 1:
        assert res.interrobot_distance().min() >= 2 * res.robot_radius


def test_parts_given_with_a_scenario_replace_its_parts():
    sc = pc.load_scenario("single_circle")
    plan = pc.HazardAwareTransit()
    alloc = pc.GreedyAllocation()
    w = pc.World.from_scenario(sc, transit=plan, allocation=alloc, avoidance=None, idleness=None)
    assert w.transit is plan and w.allocation is alloc and w.avoidance is None
    assert w.scenario is sc and w.dt == sc.simulation.dt
    # a planner with paths ranks the default allocation by them
    assert pc.World.from_scenario(sc, transit=plan).allocation.travel is not None
    assert pc.World.from_scenario(sc).allocation.travel is None


@pytest.mark.parametrize("extra", [{}, {"dt": 0.1}, {"name": "x"}])
def test_a_scenario_is_refused_by_the_constructor(extra):
    """World() takes parts only; a scenario has one path, World.from_scenario, whose
    settings change with Scenario.with_overrides (it has no dt= or name= keywords)."""
    sc = pc.load_scenario("single_circle")
    with pytest.raises(pc.InputError, match=r"^perimeters: is a Scenario: .*from_scenario"):
        pc.World(sc, **extra)
    with pytest.raises(TypeError, match="dt"):
        pc.World.from_scenario(sc, dt=0.1)  # type: ignore[call-arg]
    with pytest.raises(pc.InputError, match=r"^scenario: must be a Scenario"):
        pc.World.from_scenario({"robots": []})  # type: ignore[arg-type]


def test_team_counts_are_one_object_until_the_assignment_changes():
    """The swap policy's statistics are computed once per counts object: the engine hands
    out the same counts while the assignment stands and new, correct ones after it moves."""
    from collections import Counter

    w = pc.World.from_scenario(pc.grid_scenario(12, duration=1.0))
    w.reset()
    eng = w._engine
    first = eng._counts()
    assert first == dict(Counter(a for a in eng.assigned if a is not None))
    assert eng._counts() is first
    i = next(k for k, a in enumerate(eng.assigned) if a is not None)
    other = next(n for n in eng.pset.perimeters if n != eng.assigned[i])
    eng.assigned[i], eng.assigned_arr[i] = other, eng._pid(other)  # (as a swap does)
    moved = eng._counts()
    assert moved is not first
    assert moved == dict(Counter(a for a in eng.assigned if a is not None))
    eng._set_exits()  # (a reallocation): counted afresh
    assert eng._counts() is not moved and eng._counts() == moved


# ------------------------------------------------- commands and assignments from outside


def _arc(pose, v, w, dt):
    """Exact unicycle step with constant (v, w), written out (w != 0)."""
    x, y, th = pose
    return np.array([x + v / w * (np.sin(th + w * dt) - np.sin(th)),
                     y - v / w * (np.cos(th + w * dt) - np.cos(th)), th + w * dt])  # fmt: skip


def test_commands_from_outside_replace_the_parts_and_keep_the_limits():
    """A finite row is executed (saturated to the limits); a NaN row keeps the parts'."""
    sc = pc.load_scenario("transit_two_regions")
    given, own = pc.World.from_scenario(sc), pc.World.from_scenario(sc)
    p0 = given.state.poses.copy()
    cmd = np.array([[0.3, 0.1], [np.nan, np.nan], [5.0, -3.0]])
    s = given.step(commands=cmd)
    ref = own.step()
    assert_allclose(s.commands[0], [0.3, 0.1], atol=1e-12)
    assert_allclose(s.commands[1], ref.commands[1], atol=1e-12)
    # the unicycle's limits, scaled by one factor min(1, 0.5 / 5, (pi / 8) / 3) = 0.1
    assert_allclose(s.commands[2], [0.5, -0.3], atol=1e-12)
    assert_allclose(s.poses[0], _arc(p0[0], 0.3, 0.1, sc.simulation.dt), atol=1e-12)
    assert_allclose(s.poses[2], _arc(p0[2], 0.5, -0.3, sc.simulation.dt), atol=1e-12)
    assert_allclose(s.poses[1], ref.poses[1], atol=1e-12)


@pytest.mark.parametrize("avoidance", [True, False])
def test_commands_from_outside_pass_the_safety_layer(avoidance):
    """Driving the two robots of collision_course head-on: avoidance keeps them apart."""
    sc = pc.load_scenario("collision_course")
    w = pc.World.from_scenario(sc) if avoidance else pc.World.from_scenario(sc, avoidance=None)
    full = np.array([[0.5, 0.0], [0.5, 0.0]])
    gaps = [np.linalg.norm(np.subtract(*w.step(commands=full).poses[:, :2])) for _ in range(60)]
    if avoidance:
        assert min(gaps) >= 2 * w.team.radius - 1e-9
    else:
        assert min(gaps) < 0.1  # they drive through each other


def test_assign_sends_a_robot_to_another_perimeter():
    sc = pc.load_scenario("transit_two_regions")
    w = pc.World.from_scenario(sc, allocation=pc.GreedyAllocation(exit_swaps=False))
    s = w.assign("blue", "far")
    assert s.assignment == ("far", "a", "far") and s.phase_names[2] == "transit"
    assert np.isnan(s.params[2])
    for _ in range(1200):
        s = w.step()
    assert s.assignment[2] == "far" and s.phase_names[2] == "tracking"
    far = s.perimeters["far"]
    d = np.linalg.norm(far.calculated_samples - s.poses[2, :2], axis=1).min()
    assert d < 0.05  # on the boundary it was sent to
    assert_array_equal(w.result().assigned[1:, 2], w.result().perimeter_ids.index("far"))
    # with exit-point swaps the thesis's policy decides again: two on "far" are one too many
    w = pc.World.from_scenario(sc)
    w.assign("blue", "far")
    for _ in range(1200):
        w.step()
    assert [(s.robot, s.before) for s in w.result().swaps][:1] == [("blue", "far")]


def test_assign_to_none_parks_the_robot():
    w = pc.World.from_scenario(pc.load_scenario("transit_two_regions"))
    w.assign(0, None)
    for _ in range(5):
        s = w.step()
    assert s.assignment[0] is None and s.phase_names[0] == "idle"
    assert_array_equal(s.commands[0], [0.0, 0.0])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda w: w.step(commands="fast"), r"^commands: must be an \(3, 2\) array"),
        (lambda w: w.step(commands=[[0.1, 0.0]]), r"^commands: must have shape \(3, 2\)"),
        (lambda w: w.step(commands=[[0.1], [0.1, 0.2], [1, 2]]), r"^commands: must be an \(3, 2\)"),
        (lambda w: w.step(commands=np.full((3, 2), np.inf)), r"^commands: contain infinite"),
        (lambda w: w.assign("nobody", "a"), r"^robot: no robot named 'nobody'"),
        (lambda w: w.assign(7, "a"), r"^robot: index 7 is not in 0..2"),
        (lambda w: w.assign(1.5, "a"), r"^robot: must be a robot name or team index"),
        (lambda w: w.assign("red", "nowhere"), r"^perimeter: no perimeter 'nowhere' now"),
    ],
)
def test_bad_outside_input_is_one_named_line(call, match):
    with pytest.raises(pc.InputError, match=match):
        call(pc.World.from_scenario(pc.load_scenario("transit_two_regions")))


def test_boundary_idleness_counts_from_the_last_sighting():
    """Static robot beside a static circle: the points it sees stay fresh, the others age."""
    sc = pc.load_scenario("single_circle")
    w = pc.World.from_scenario(sc)
    stop = np.zeros((1, 2))
    for _ in range(60):  # 3 s parked where it starts
        s = w.step(commands=stop)
    idle = w.boundary_idleness()["circle"]
    pts = w._engine.idle.points("circle")
    fov = w.team.fov_radius
    seen = np.linalg.norm(pts - s.poses[0, :2], axis=1) <= fov
    assert_allclose(idle[~seen], s.t, atol=1e-9)  # never seen: the whole run
    assert (idle[seen] <= 1.0 + 1e-9).all()  # observed at least once a second
    assert idle.shape == (pc.IdlenessConfig().points,)


def test_boundary_idleness_as_one_array_is_the_same_numbers():
    w = pc.World.from_scenario(pc.grid_scenario(4, duration=2.0))
    for _ in range(30):
        s = w.step()
    names, rows = w.boundary_idleness_array()
    by_name = w.boundary_idleness()
    assert names == tuple(s.perimeters) == tuple(by_name)
    assert_array_equal(rows, np.array([by_name[n] for n in names]))
    off = pc.World.from_scenario(pc.grid_scenario(1, duration=1.0), idleness=None)
    assert off.boundary_idleness_array()[0] == () and off.boundary_idleness() == {}
