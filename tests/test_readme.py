"""The README's Python example runs as printed."""

from __future__ import annotations

import math
import re
from pathlib import Path

README = Path(__file__).parents[1] / "README.md"


def test_readme_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    exec(compile(blocks[0], "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    length, area = map(float, out[0].split())
    assert abs(length - 2 * math.pi * 3) < 1e-3 and abs(area - math.pi * 9) < 1e-2
    assert out[-1].startswith("10.0 ") and "tracking" in out[-1]


def test_readme_names_no_private_paths():
    text = README.read_text()
    assert "../shared" not in text
    assert not re.search(r"\(20\d\d-\d\d-\d\d\)", text), "dated timings belong in analysis/"


def test_readme_documents_every_study_key():
    from perimctl.study.spec import _TOP

    text = README.read_text()
    section = text[text.index("## Studies") :]
    for key in _TOP:
        assert f"| `{key}` |" in section, key
