"""Study files: parsing, validation, the derived runs and their scenarios."""

from __future__ import annotations

import pytest

import perimctl as pc
from perimctl.study import (
    StudyError,
    expand_runs,
    list_studies,
    load_study,
    scenario_of,
    study_from_toml,
)

BASE = 'scenarios = ["single_circle", "dynamic_demo"]\nseeds = 2\n'


def test_grid_is_the_product_of_the_axes_in_file_order():
    spec = study_from_toml(BASE + '[grid]\n"controller.wn" = [0.8, 1.2]\n'
                           '"allocation.strategy" = ["greedy", "optimal"]\n', source="g.toml")
    assert spec.axes == ("controller.wn", "allocation.strategy")
    assert spec.points == (
        (("controller.wn", 0.8), ("allocation.strategy", "greedy")),
        (("controller.wn", 0.8), ("allocation.strategy", "optimal")),
        (("controller.wn", 1.2), ("allocation.strategy", "greedy")),
        (("controller.wn", 1.2), ("allocation.strategy", "optimal")),
    )
    runs = expand_runs(spec)
    assert spec.n_runs == len(runs) == 2 * 4 * 2
    assert [r.index for r in runs] == list(range(16))
    assert len({r.run_id for r in runs}) == 16


def test_samples_are_seeded_and_within_their_ranges():
    text = BASE + '[sample]\nn = 6\nseed = 4\n"controller.xi" = { low = 0.5, high = 0.9 }\n' \
        '"allocation.method" = ["rank", "list"]\n'  # fmt: skip
    a, b = study_from_toml(text, source="s.toml"), study_from_toml(text, source="s.toml")
    assert a.points == b.points and len(a.points) == 6
    xi = [dict(p)["controller.xi"] for p in a.points]
    assert all(0.5 <= x <= 0.9 for x in xi) and len(set(xi)) == 6
    assert {dict(p)["allocation.method"] for p in a.points} <= {"rank", "list"}
    c = study_from_toml(text.replace("seed = 4", "seed = 5"), source="s.toml")
    assert c.points != a.points


def test_run_ids_do_not_depend_on_order_or_the_study():
    a = expand_runs(study_from_toml(BASE, source="a.toml"))
    b = expand_runs(study_from_toml('scenarios = ["dynamic_demo", "single_circle"]\nseeds = 2\n',
                                    source="b.toml"))  # fmt: skip
    assert {r.run_id for r in a} == {r.run_id for r in b}


def test_a_run_scenario_has_the_values_written_in():
    spec = study_from_toml('scenarios = ["exp4_merge"]\nseeds = [7]\nduration = 3.0\n[grid]\n'
                           '"navigation.avoidance.yield_rule" = ["smaller"]\n', source="x.toml")
    (run,) = expand_runs(spec)
    sc = scenario_of(run)
    assert sc.simulation.seed == 7 and sc.simulation.duration == 3.0
    assert pc.World.from_scenario(sc).tracker.avoidance.yield_rule == "smaller"
    assert pc.World.from_scenario(
        pc.load_scenario("exp4_merge")
    ).tracker.avoidance.yield_rule == "larger"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("scenarios = []\n", r"bad.toml: scenarios: must be a non-empty list"),
        ('scenarios = ["nope"]\n', r"scenarios\[0\]: 'nope' is neither a built-in scenario"),
        (BASE + "colour = 1\n", r"colour: unknown key"),
        (BASE + 'format = "v9"\n', r"format: must be 'perimctl-study/1'"),
        ('scenarios = ["single_circle"]\nseeds = 0\n', r"seeds: must be a count >= 1"),
        ('scenarios = ["single_circle"]\nseeds = [1, 1]\n', r"seeds: must be"),
        (BASE + 'metrics = ["speed"]\n', r"metrics: unknown metric 'speed'"),
        (BASE + '[grid]\n"controller.wn" = []\n', r"grid.controller.wn: must be a non-empty list"),
        (BASE + '[grid]\n"controller.colour" = [1]\n', r"grid.controller.colour: is not a"),
        (BASE + '[grid]\n"controller.wn" = [1.0]\n[sample]\nn = 2\n', r"sample: .* not both"),
        (BASE + '[sample]\nn = 0\n"controller.xi" = [0.5]\n', r"sample.n: must be a whole"),
        (BASE + '[sample]\nn = 2\n"controller.xi" = { low = 1, high = 0 }\n', r"low < high"),
        ("scenarios = [\n", r"bad.toml: invalid TOML"),
    ],
)
def test_bad_study_files_are_one_line_errors(text, match):
    with pytest.raises(StudyError, match=match) as info:
        study_from_toml(text, source="bad.toml")
    assert "\n" not in str(info.value)


def test_a_value_the_scenario_rejects_names_the_run():
    spec = study_from_toml('scenarios = ["single_circle"]\n[grid]\n"controller.xi" = [1.5]\n',
                           source="v.toml")  # fmt: skip
    with pytest.raises(StudyError, match=r"single_circle.toml with controller.xi = 1.5: "
                       r"controller.xi: "):  # fmt: skip
        scenario_of(expand_runs(spec)[0])


def test_study_paths_are_relative_to_the_study_file(tmp_path):
    (tmp_path / "scene.toml").write_text(
        (pc.sim.scenario.files.builtin_dir() / "single_circle.toml").read_text()
    )
    (tmp_path / "s.toml").write_text('scenarios = ["scene.toml"]\n')
    spec = load_study(tmp_path / "s.toml")
    assert spec.scenarios == (str((tmp_path / "scene.toml").resolve()),)
    assert expand_runs(spec)[0].scenario_name == "scene"
    with pytest.raises(StudyError, match="no such study file"):
        load_study(tmp_path / "missing.toml")


@pytest.mark.parametrize("name", sorted(list_studies()))
def test_every_built_in_study_makes_valid_scenarios(name):
    spec = load_study(name)
    runs = expand_runs(spec)
    assert spec.n_runs == len(runs) > 0 and list_studies()[name]
    for point in spec.points:  # every parameter point of the first seed
        scenario_of(next(r for r in runs if r.params == point), check_paths=True)


def test_random_scenes_are_drawn_from_each_seed():
    spec = study_from_toml('scenarios = ["random:5x3"]\nseeds = 3\n', source="r.toml")
    runs = expand_runs(spec)
    scenes = [scenario_of(r) for r in runs]
    assert all(len(s.robots) == 5 and len(s.perimeters) == 3 for s in scenes)
    assert len({tuple(map(tuple, s.start_poses)) for s in scenes}) == 3  # three layouts
    assert scenario_of(runs[1]).start_poses.tolist() == scenes[1].start_poses.tolist()
    assert runs[0].scenario_name == "random_5x3"
    res = pc.World.from_scenario(scenes[0].with_overrides(duration=2.0)).run()
    assert res.interrobot_distance().min() >= 2 * res.robot_radius
    with pytest.raises(StudyError, match="needs >= 1 robot"):
        study_from_toml('scenarios = ["random:0x3"]\n', source="r.toml")


def test_the_seeds_take_effect_and_a_seed_axis_is_refused():
    spec = study_from_toml('scenarios = ["single_circle", "random:2x1"]\nseeds = [4, 9]\n',
                           source="s.toml")  # fmt: skip
    runs = expand_runs(spec)
    assert [scenario_of(r).simulation.seed for r in runs] == [r.seed for r in runs] == [4, 9] * 2
    with pytest.raises(StudyError, match=r"grid.simulation.seed: set by the study's seeds"):
        study_from_toml(BASE + '[grid]\n"simulation.seed" = [1, 2]\n', source="s.toml")


def test_a_duration_axis_takes_effect_unless_the_study_sets_duration():
    spec = study_from_toml('scenarios = ["single_circle"]\n[grid]\n'
                           '"simulation.duration" = [3, 4]\n', source="d.toml")  # fmt: skip
    assert [scenario_of(r).simulation.duration for r in expand_runs(spec)] == [3.0, 4.0]
    with pytest.raises(StudyError, match=r"grid.simulation.duration: set by the study's"):
        study_from_toml('scenarios = ["single_circle"]\nduration = 2.0\n[grid]\n'
                        '"simulation.duration" = [3, 4]\n', source="d.toml")  # fmt: skip


def test_a_list_valued_axis_is_written_in_and_tabled_as_text(tmp_path):
    from perimctl.study import run_study

    text = 'scenarios = ["single_circle"]\nduration = 0.5\nmetrics = ["n_robots"]\n[grid]\n' \
        '"robots[0].pose" = [[6, 0, 0], [7, 0, 3]]\n'  # fmt: skip
    spec = study_from_toml(text, source="p.toml")
    runs = expand_runs(spec)
    assert [scenario_of(r).start_poses.tolist() for r in runs] == [[[6, 0, 0]], [[7, 0, 3]]]
    assert len({r.run_id for r in runs}) == 2
    res = run_study(spec, tmp_path / "out", workers=0, table_format="csv", progress=None)
    assert res.table["robots[0].pose"].tolist() == ["[6, 0, 0]", "[7, 0, 3]"]
    assert (res.table["status"] == "ok").all()


def test_every_seed_of_a_random_scene_is_validated_before_any_run(tmp_path):
    from perimctl.study import run_study

    spec = study_from_toml('scenarios = ["random:6x4"]\nseeds = 20\n[grid]\n'
                           '"robot.radius" = [0.6]\n', source="r.toml")  # fmt: skip
    with pytest.raises(StudyError, match=r"random:6x4 \(seed 19\) with robot.radius = 0.6"):
        run_study(spec, tmp_path / "out", workers=0, progress=None)
    assert not (tmp_path / "out").exists()


def test_study_sizes_are_bounded_before_expanding():
    from perimctl.study.spec import MAX_RUNS

    with pytest.raises(StudyError, match=rf"seeds: {MAX_RUNS + 1} seeds, more than"):
        study_from_toml(f'scenarios = ["single_circle"]\nseeds = {MAX_RUNS + 1}\n', source="b")
    spec = study_from_toml(f'scenarios = ["single_circle"]\nseeds = {MAX_RUNS}\n', source="b")
    assert spec.n_runs == MAX_RUNS
    assert study_from_toml('scenarios = ["random:16x1"]\n', source="b").n_runs == 1
    with pytest.raises(StudyError, match=r"'random:17x1': at most 16 robots with 1 perimeter"):
        study_from_toml('scenarios = ["random:17x1"]\n', source="b")
