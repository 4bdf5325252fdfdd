"""The compiled kernels stay behind one internal boundary, ``perimctl._kernels``.

Every numba kernel is defined there, no public package imports another public package's
private names, and no kernel reads raw memory addresses.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1] / "perimctl"
MODULES = sorted(ROOT.rglob("*.py"))


def _package(rel: Path) -> str:
    return rel.parts[0] if len(rel.parts) > 1 else ""


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_numba_only_in_the_kernel_package(path):
    rel = path.relative_to(ROOT)
    text = path.read_text()
    if _package(rel) != "_kernels":
        assert "@njit" not in text and "numba.njit" not in text and "@intrinsic" not in text
    assert "getrefcount" not in text and "carray(" not in text  # no raw-memory plumbing


def _private_imports(path: Path) -> list[str]:
    rel = path.relative_to(ROOT)
    own = _package(rel)
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            parts = list(rel.parts[:-1])
            base = parts[: len(parts) - (node.level - 1)] if node.level > 1 else parts
            target = [*base, *(node.module or "").split(".")]
        elif (node.module or "").startswith("perimctl."):
            target = node.module.split(".")[1:]
        else:
            continue
        top = next((t for t in target if t), "")
        if top.startswith("_") or top == own:
            continue  # the kernel boundary, the private helpers, or the package itself
        found += [f"{rel}:{node.lineno} {a.name}" for a in node.names
                  if a.name.startswith("_") and a.name != "__version__"]  # fmt: skip
    return found


def test_no_private_names_across_packages():
    bad = [hit for path in MODULES for hit in _private_imports(path)]
    assert bad == []
