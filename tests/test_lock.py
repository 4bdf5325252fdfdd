"""The committed lock (``uv.lock``) against ``pyproject.toml`` and the running environment.

``make test`` installs the environment from ``uv.lock`` with ``uv sync --frozen``, which
takes the lock as it is, stale or not. These tests are what fails when ``pyproject.toml``
names a dependency the lock lacks, or a range the locked version no longer satisfies,
so a dependency and its lock entry land in the same commit (``make lock`` refreshes it).
"""

from __future__ import annotations

import os
import tomllib
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest
from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parent.parent


def _pyproject() -> dict[str, Any]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _lock() -> dict[str, Any]:
    return tomllib.loads((ROOT / "uv.lock").read_text())


def requirements(pyproject: dict[str, Any]) -> list[tuple[str | None, Requirement]]:
    """Every requirement of the project, as (extra or None, requirement)."""
    project = pyproject["project"]
    out: list[tuple[str | None, Requirement]] = [
        (None, Requirement(r)) for r in project["dependencies"]
    ]
    for extra, reqs in project.get("optional-dependencies", {}).items():
        out += [(extra, Requirement(r)) for r in reqs]
    return out


def locked_versions(lock: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """Locked package entries by canonical name (a name may be locked at several versions,
    one per range of Python versions)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for pkg in lock["package"]:
        out.setdefault(canonicalize_name(pkg["name"]), []).append(pkg)
    return out


def missing_or_unsatisfied(pyproject: dict[str, Any], lock: dict[str, Any]) -> list[str]:
    """One line per requirement of ``pyproject`` that ``lock`` lacks or does not satisfy."""
    locked = locked_versions(lock)
    problems: list[str] = []
    for extra, req in requirements(pyproject):
        where = f"[{extra}] " if extra else ""
        entries = locked.get(canonicalize_name(req.name))
        if not entries:
            problems.append(f"{where}{req}: not in uv.lock")
            continue
        for entry in entries:
            version = entry.get("version")
            if version is not None and not req.specifier.contains(version, prereleases=True):
                problems.append(f"{where}{req}: uv.lock has {req.name} {version}")
        for wanted in sorted(req.extras):
            if not any(wanted in entry.get("optional-dependencies", {}) for entry in entries):
                problems.append(f"{where}{req}: uv.lock lacks the extra [{wanted}]")
            for entry in entries:
                for dep in entry.get("optional-dependencies", {}).get(wanted, []):
                    if canonicalize_name(dep["name"]) not in locked:
                        problems.append(f"{where}{req}: {dep['name']} of [{wanted}] not locked")
    return problems


def _as_metadata(pyproject: dict[str, Any]) -> set[tuple[str, tuple[str, ...], str, str]]:
    """The requirements as uv records them under the project's ``requires-dist``."""
    out = set()
    for extra, req in requirements(pyproject):
        marker = f"extra == '{extra}'" if extra else ""
        if req.marker is not None:
            marker = f"({req.marker}) and {marker}" if marker else str(req.marker)
        out.add(
            (canonicalize_name(req.name), tuple(sorted(req.extras)), str(req.specifier), marker)
        )
    return out


def _lock_metadata(lock: dict[str, Any]) -> set[tuple[str, tuple[str, ...], str, str]]:
    (project,) = [p for p in lock["package"] if p["name"] == "perimctl"]
    return {
        (
            canonicalize_name(d["name"]),
            tuple(sorted(d.get("extras", []))),
            str(Requirement(f"x{d.get('specifier', '')}").specifier),
            d.get("marker", ""),
        )
        for d in project["metadata"]["requires-dist"]
    }


def test_every_requirement_is_locked_and_satisfied() -> None:
    assert missing_or_unsatisfied(_pyproject(), _lock()) == []


def test_lock_was_made_from_this_pyproject() -> None:
    # uv records the requirements it locked; an edit of pyproject.toml without `make lock`
    # leaves them behind (the check uv's own `uv lock --check` makes)
    assert _lock_metadata(_lock()) == _as_metadata(_pyproject())
    extras = set(_pyproject()["project"]["optional-dependencies"])
    (project,) = [p for p in _lock()["package"] if p["name"] == "perimctl"]
    assert set(project["metadata"]["provides-extras"]) == extras


@pytest.mark.parametrize(
    ("edit", "problem"),
    [
        (
            lambda p: p["project"]["dependencies"].append("not-a-locked-package>=1"),
            "not in uv.lock",
        ),
        (lambda p: p["project"]["dependencies"].append("numpy>=999"), "uv.lock has numpy"),
        (
            lambda p: p["project"]["optional-dependencies"]["dev"].append("pytest<1"),
            "[dev] pytest<1",
        ),
        (lambda p: p["project"]["dependencies"].append("shapely[nonexistent]"), "lacks the extra"),
    ],
)
def test_a_stale_lock_is_caught(edit: Any, problem: str) -> None:
    pyproject = _pyproject()
    edit(pyproject)
    found = missing_or_unsatisfied(pyproject, _lock())
    assert any(problem in line for line in found), found
    assert _lock_metadata(_lock()) != _as_metadata(pyproject)


def _applies(entry: dict[str, Any]) -> bool:
    """Whether the project's locked dependency ``entry`` applies to this interpreter."""
    marker = entry.get("marker")
    return marker is None or Marker(marker).evaluate()


@pytest.mark.skipif(
    os.environ.get("PERIMCTL_UNLOCKED") == "1", reason="make test-latest: the newest releases"
)
def test_the_environment_is_the_lock() -> None:
    """Every direct dependency is installed at the version the lock names for this Python."""
    lock = _lock()
    (project,) = [p for p in lock["package"] if p["name"] == "perimctl"]
    entries = list(project["dependencies"])
    for deps in project.get("optional-dependencies", {}).values():
        entries += deps
    locked = locked_versions(lock)
    checked = 0
    for entry in entries:
        if not _applies(entry):
            continue
        name = canonicalize_name(entry["name"])
        versions = {Version(p["version"]) for p in locked[name]}
        if "version" in entry:
            versions = {Version(entry["version"])}
        installed = Version(metadata.version(name))
        assert installed in versions, f"{name} {installed} installed, uv.lock has {versions}"
        checked += 1
    assert checked >= len(_pyproject()["project"]["dependencies"])
