"""The CLI turns user mistakes into one line and exit code 2."""

from __future__ import annotations

import pytest

from perimctl.cli import main


def test_unknown_command_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["no-such-command"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "invalid choice" in err


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("perimctl ")


def test_an_interrupt_that_escaped_an_exec_still_exits_130(tmp_path):
    # CPython remembers a KeyboardInterrupt that left exec()'d string code (scipy's import
    # does that) and, under `python -m`, would end the process by SIGINT (-2) whatever main
    # returned; the command's interrupt handler forgets it
    import subprocess
    import sys

    pkg = tmp_path / "ki"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "__main__.py").write_text(
        "import sys\n"
        "from perimctl.cli import _interrupted\n"
        "try:\n"
        "    exec('raise KeyboardInterrupt')\n"
        "except KeyboardInterrupt:\n"
        "    sys.exit(_interrupted('simulate'))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "ki"], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 130
    assert proc.stderr == "perimctl simulate: interrupted\n"
