"""The version has one source (perimctl/_version.py) that the package metadata reads."""

from __future__ import annotations

import importlib.metadata
import re
import tomllib
from pathlib import Path

import perimctl as pc


def test_one_version_source():
    meta = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    assert re.fullmatch(r"\d+\.\d+\.\d+", pc.__version__)
    assert importlib.metadata.version("perimctl") == pc.__version__


def test_changelog_names_the_current_version():
    text = (Path(__file__).parents[1] / "CHANGELOG.md").read_text()
    assert f"## {pc.__version__}" in text
