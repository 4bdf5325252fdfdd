"""The README's Python example runs as printed; the README stays short, its links lead
somewhere and it names every dependency."""

from __future__ import annotations

import math
import re
import tomllib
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


def test_the_readme_is_short_and_its_links_lead_somewhere():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200, "the manual is docs/guide; the README points there"
    for section in ("## Two commands", "## A short example", "## Where to go next",
                    "## Dependencies"):  # fmt: skip
        assert section in text, section
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    assert any(t.startswith("docs/guide/") for t in targets)
    for target in targets:
        if "://" not in target:
            assert (README.parent / target).exists(), target


def test_the_readme_names_every_dependency():
    meta = tomllib.loads((README.parent / "pyproject.toml").read_text(encoding="utf-8"))
    project = meta["project"]
    specs = [*project["dependencies"], *(
        s for extra in project["optional-dependencies"].values() for s in extra)]
    section = README.read_text(encoding="utf-8").split("## Dependencies", 1)[1].lower()
    for spec in specs:
        name = re.match(r"[A-Za-z0-9_.-]+", spec).group(0).lower()
        name = {"dask": "dask.distributed"}.get(name, name)
        assert name in section, f"{name}: every dependency is named with its reason"
