"""Malformed studies: one line naming the file and the key, exit 2, nothing written."""

from __future__ import annotations

import os

import pytest

from perimctl.cli import main

ONE = 'scenarios = ["single_circle"]\n'
_VALUES = ", ".join(str(1 + i / 1000) for i in range(1000))


def _grid(*keys: str) -> str:
    return ONE + "[grid]\n" + "".join(f'"{k}" = [{_VALUES}]\n' for k in keys)


CASES = {
    "seed axis": (ONE + '[grid]\n"simulation.seed" = [1, 2]\n',
                  "grid.simulation.seed: set by the study's seeds; use seeds"),
    "seed axis sampled": (ONE + '[sample]\nn = 2\n"simulation.seed" = [1, 2]\n',
                          "sample.simulation.seed: set by the study's seeds"),
    "duration axis and duration": (ONE + 'duration = 2.0\n[grid]\n"simulation.duration" = [3, 4]\n',
                                   "grid.simulation.duration: set by the study's duration"),
    "a billion seeds": (ONE + "seeds = 1000000000\n", "seeds: 1000000000 seeds, more than"),
    "a billion samples": (ONE + '[sample]\nn = 1000000000\n"controller.xi" = [0.5]\n',
                          "sample.n: 1000000000 points, more than"),
    "a billion grid points": (_grid("controller.wn", "controller.xi", "controller.reference_speed"),
                              "grid: 1000 x 1000 x 1000 = 1000000000 points"),
    "too many runs": (ONE + "seeds = 1000\n" + _grid("controller.wn")[len(ONE):],
                      "= 1000000 runs, more than the limit"),
    "random robots": ('scenarios = ["random:100000000x3"]\n', "'random:100000000x3': at most"),
    "random perimeters": ('scenarios = ["random:3x100000"]\n', "'random:3x100000': at most"),
    "a later random scene": ('scenarios = ["random:6x4"]\nseeds = 20\n'
                             '[grid]\n"robot.radius" = [0.6]\n',
                             "random:6x4 (seed 19) with robot.radius = 0.6: robots[4].pose"),
    "table value": (ONE + '[grid]\n"perimeters[0].motion" = [{ kind = "static" }]\n',
                    "grid.perimeters[0].motion: a table cannot be an axis value"),
    "same value twice": (ONE + '[grid]\n"controller.wn" = [1, 1.0]\n',
                         "grid.controller.wn: holds the same value twice"),
    "unquoted dotted axis": (ONE + "[grid]\nsimulation.seed = [1]\n",
                             "grid.simulation: is a table, not an axis"),
    "scenario not UTF-8": ('scenarios = ["latin.toml"]\n', "[0]: 'latin.toml' is not UTF-8"),
    "scenario not TOML": ('scenarios = ["broken.toml"]\n', "[0]: 'broken.toml': invalid TOML"),
}  # fmt: skip


def _run(tmp_path, text, *extra):
    (tmp_path / "latin.toml").write_bytes(b"# caf\xe9\n")
    (tmp_path / "broken.toml").write_text("robots = [\n")
    study = tmp_path / "study.toml"
    study.write_text(text)
    out = tmp_path / "out"
    return main(["study", str(study), "--out", str(out), "--workers", "0", *extra]), out


@pytest.mark.parametrize(("text", "fragment"), CASES.values(), ids=CASES.keys())
def test_a_malformed_study_is_one_line_and_exit_2(tmp_path, capsys, text, fragment):
    code, out = _run(tmp_path, text)
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.splitlines()) == 1 and fragment in err, err
    assert f"{tmp_path / 'study.toml'}: " in err  # names the file
    assert not out.exists()


@pytest.mark.parametrize(
    ("address", "fragment"),
    [
        ("http://127.0.0.1:8786", "--scheduler: 'http://127.0.0.1:8786': unknown protocol"),
        ("tcp://127.0.0.1:port", "is not a scheduler address"),
        ("tcp://:8786", "is not a scheduler address"),
        ("two words:1", "is not a scheduler address"),
        ("tcp://host:99999", "is not a scheduler address"),
        # a bare host: Dask's client knows no default port (a traceback from distributed)
        ("notanaddress", "--scheduler: 'notanaddress' is not a scheduler address"),
        ("tcp://127.0.0.1", "is not a scheduler address"),
    ],
)
def test_a_malformed_scheduler_is_one_line_and_exit_2(tmp_path, capsys, address, fragment):
    code, out = _run(tmp_path, ONE, "--scheduler", address)
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and fragment in err, err
    assert not out.exists()


def test_an_out_under_a_file_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "plain").write_text("x")
    study = tmp_path / "study.toml"
    study.write_text(ONE)
    code = main(["study", str(study), "--out", str(tmp_path / "plain" / "out"), "--workers", "0"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "--out:" in err and "a file" in err, err
    assert (tmp_path / "plain").read_text() == "x"


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs a non-root POSIX user")
def test_an_out_in_an_unwritable_folder_is_one_line_and_exit_2(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    study = tmp_path / "study.toml"
    study.write_text(ONE)
    try:
        code = main(["study", str(study), "--out", str(locked / "out"), "--workers", "0"])
    finally:
        locked.chmod(0o700)
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "--out: cannot write" in err, err
    assert not (locked / "out").exists()


_KERNEL_FOLDER = "/sys"  # (a folder even root cannot make entries in: the probe's test)


@pytest.mark.skipif(not os.path.isdir(_KERNEL_FOLDER), reason="needs /sys (Linux)")
def test_an_out_in_a_folder_nothing_can_be_made_in_is_one_line_even_for_root(tmp_path, capsys):
    # os.access says yes to root for /sys; the study's mkdir then raised PermissionError
    # (a traceback): the check makes and removes a hidden folder instead
    try:
        os.mkdir(f"{_KERNEL_FOLDER}/.perimctl-test")
    except OSError:
        pass
    else:  # pragma: no cover (a writable /sys: nothing to test)
        os.rmdir(f"{_KERNEL_FOLDER}/.perimctl-test")
        pytest.skip("/sys is writable here")
    study = tmp_path / "study.toml"
    study.write_text(ONE)
    out = f"{_KERNEL_FOLDER}/perimctl-study"
    code = main(["study", str(study), "--out", out, "--workers", "0"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"--out: cannot write into '{_KERNEL_FOLDER}'" in err, err


@pytest.mark.parametrize("name", ["results.parquet", "results.csv"])
def test_study_plot_of_a_corrupt_table_is_one_line(tmp_path, capsys, name):
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / name).write_bytes(b"PAR1 not a table \xff\x00" if name.endswith("parquet")
                                else b"\xff\xfe\x00\x01")  # fmt: skip
    code = main(["study-plot", str(folder)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"table '{folder / name}': cannot be read (" in err, err
    assert sorted(p.name for p in folder.iterdir()) == [name]


def test_a_resumed_study_with_a_corrupt_part_is_one_line(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text(ONE + "duration = 1.0\n")
    out = tmp_path / "out"
    assert main(["study", str(study), "--out", str(out), "--workers", "0"]) == 0
    capsys.readouterr()
    part = sorted((out / "parts").glob("part-*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:20])
    code = main(["study", str(study), "--out", str(out), "--workers", "0"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and f"table '{part}'" in err, err
