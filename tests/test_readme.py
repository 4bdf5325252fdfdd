"""The README's Python example runs and prints what it claims."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_the_two_commands():
    text = README.read_text()
    assert "make figures" in text and "make test" in text


def test_readme_example_runs_and_matches_the_analytic_answers():
    (block,) = _python_blocks()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, str(README), "exec"), {})
    lines = out.getvalue().splitlines()
    length, area = map(float, lines[0].split())
    assert abs(length - 6 * 3.141592653589793) < 1e-2  # 2 pi r, r = 3
    assert abs(area - 9 * 3.141592653589793) < 1e-2  # pi r^2
    assert lines[1] == "[2.]"
    assert lines[2].startswith("True")
    assert lines[3] == "('A', 'A')"
