"""The README's Python example runs as printed."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

README = Path(__file__).parents[1] / "README.md"


def test_readme_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    exec(compile(blocks[0], "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    length, area = map(float, out[0].split())
    assert abs(length - 2 * math.pi * 3) < 1e-3 and abs(area - math.pi * 9) < 1e-2
    assert out[-1].startswith("10.0 ") and "tracking" in out[-1]


@pytest.mark.parametrize("page", ["README.md", *sorted(
    str(p.relative_to(README.parent)) for p in (README.parent / "docs" / "guide").glob("*.md"))])
def test_readme_and_guide_name_no_private_paths(page):
    text = (README.parent / page).read_text()
    assert "../shared" not in text
    assert not re.search(r"\(20\d\d-\d\d-\d\d\)", text), "dated timings belong in analysis/"


def test_the_studies_guide_documents_every_study_key():
    from perimctl.study.spec import _TOP

    section = (README.parent / "docs" / "guide" / "studies.md").read_text()
    for key in _TOP:
        assert f"| `{key}` |" in section, key
