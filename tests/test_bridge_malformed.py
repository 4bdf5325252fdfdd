"""Malformed options and configurations of ``perimctl bridge`` and ``perimctl bridge-play``.

Every case is refused in one line naming the option or key, with exit code 2, before the
command joins the DDS graph (a stand-in replaces ``_need_dds``, the first step towards a
participant, and records whether it was reached) and without writing anything.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import perimctl.bridge._cli as bridge_cli
from perimctl.cli import main

CONFIG = '[[robots]]\nname = "red"\n[[perimeters]]\nname = "circle"\n'


class _Joined(Exception):
    """Raised by the stand-in where the command would start joining the graph."""


@pytest.fixture
def joined(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Commands that got as far as ``_need_dds`` (none should)."""
    seen: list[str] = []
    monkeypatch.setenv("CYCLONEDDS_URI", "x")  # (recorded, so it is restored afterwards)
    monkeypatch.delenv("CYCLONEDDS_URI")  # (--loopback sets it once the checks pass)

    def stand_in(command: str) -> None:
        seen.append(command)
        raise _Joined(command)

    monkeypatch.setattr(bridge_cli, "_need_dds", stand_in)
    return seen


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _refused(argv: list[str], tmp_path: Path, capsys, joined: list[str], name: str) -> str:
    """Run ``perimctl ARGV``; assert exit 2, one stderr line naming ``name``, nothing
    joined and nothing written; the line."""
    before = _files(tmp_path)
    try:
        code = main([a.format(tmp=tmp_path) for a in argv])
    except _Joined:
        code = None
    err = capsys.readouterr().err
    assert not joined, f"reached the DDS graph: {err}"
    assert "CYCLONEDDS_URI" not in os.environ, "set --loopback's configuration before a check"
    assert code == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert f"{name}:" in err, err
    assert _files(tmp_path) == before
    return err


@pytest.fixture
def cfg(tmp_path: Path) -> Path:
    path = tmp_path / "bridge.toml"
    path.write_text(CONFIG)
    return path


OPTIONS = [
    (["--duration", "nan"], "--duration"),
    (["--duration", "inf"], "--duration"),
    (["--duration", "-1"], "--duration"),
    (["--duration", "0"], "--duration"),
    (["--idle-exit", "nan"], "--idle-exit"),
    (["--idle-exit", "-5"], "--idle-exit"),
    (["--status-every", "1e300"], "--status-every"),
    (["--mcap", "{tmp}/rec.mcap"], "--mcap"),  # a folder of that name (made below)
    (["--mcap", "{tmp}/bridge.toml/x.mcap"], "--mcap"),  # under a file
    (["--mcap", "{tmp}/rec.txt"], "--mcap"),
]


@pytest.mark.parametrize(("extra", "name"), OPTIONS, ids=[" ".join(o[0]) for o in OPTIONS])
def test_bad_bridge_option(extra, name, tmp_path, cfg, capsys, joined):
    (tmp_path / "rec.mcap").mkdir()
    _refused(["bridge", str(cfg), "--loopback", *extra], tmp_path, capsys, joined, name)


@pytest.mark.skipif(not Path("/sys").is_dir(), reason="needs /sys")
def test_mcap_into_an_unwritable_system_folder(tmp_path, cfg, capsys, joined):
    """``/sys`` refuses new files even to root (where a read-only mode would not)."""
    try:
        Path("/sys/.perimctl-probe").touch()
    except OSError:
        pass
    else:  # pragma: no cover - a writable /sys
        Path("/sys/.perimctl-probe").unlink()
        pytest.skip("/sys is writable here")
    err = _refused(
        ["bridge", str(cfg), "--mcap", "/sys/run.mcap"], tmp_path, capsys, joined, "--mcap"
    )
    assert "cannot write into '/sys'" in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_mcap_into_a_read_only_folder(tmp_path, cfg, capsys, joined):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        err = _refused(
            ["bridge", str(cfg), "--mcap", f"{ro}/run.mcap"], tmp_path, capsys, joined, "--mcap"
        )
    finally:
        ro.chmod(0o755)
    assert "permission denied" in err


PLAY = [
    (["--duration", "nan"], "--duration"),
    (["--duration", "-1"], "--duration"),
    (["--rate", "nan"], "--rate"),
    (["--rate", "0"], "--rate"),
    (["--wait", "-1"], "--wait"),
    (["--wait", "inf"], "--wait"),
]


@pytest.mark.parametrize(("extra", "name"), PLAY, ids=[" ".join(o[0]) for o in PLAY])
def test_bad_bridge_play_option(extra, name, tmp_path, capsys, joined):
    argv = ["bridge-play", "single_circle", "--loopback", *extra]
    _refused(argv, tmp_path, capsys, joined, name)


CONFIGS = [
    ("rate 1e12", CONFIG.replace("[[robots]]", "[bridge]\nrate = 1e12\n[[robots]]"), "bridge.rate"),
    ("rate 1e6", CONFIG.replace("[[robots]]", "[bridge]\nrate = 1e6\n[[robots]]"), "bridge.rate"),
    (
        "odom_timeout 1e300",
        CONFIG.replace("[[robots]]", "[bridge]\nodom_timeout = 1e300\n[[robots]]"),
        "bridge.odom_timeout",
    ),
]


@pytest.mark.parametrize(("case", "text", "key"), CONFIGS, ids=[c[0] for c in CONFIGS])
def test_bad_config_value(case, text, key, tmp_path, capsys, joined):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    err = _refused(["bridge", str(path), "--loopback"], tmp_path, capsys, joined, key)
    assert str(path) in err and "simulation." not in err


@pytest.mark.parametrize(
    "data", [b"\xff\xfe[bridge]\n", CONFIG.encode("utf-16"), b'[[robots]]\nname = "r\xe9d"\n']
)
def test_config_that_is_not_utf8(data, tmp_path, capsys, joined):
    path = tmp_path / "bad.toml"
    path.write_bytes(data)
    err = _refused(["bridge", str(path), "--loopback"], tmp_path, capsys, joined, str(path))
    assert "not UTF-8" in err


def test_a_valid_command_line_gets_to_the_graph(cfg, tmp_path, joined):
    """The stand-in is reached once every check has passed (so the cases above test
    the checks, not a broken stand-in)."""
    with pytest.raises(_Joined):
        main(["bridge", str(cfg), "--loopback", "--duration", "1", "--mcap", f"{tmp_path}/r.mcap"])
    assert joined == ["bridge"]
