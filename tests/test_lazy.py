"""Lazy package attributes (perimctl._lazy): the packages offer what they did, and the
command imports only what a command uses.

The lazy ``__init__`` files are found by parsing: every ``perimctl/**/__init__.py`` whose
``else`` branch of ``if TYPE_CHECKING:`` calls ``attach``. Their ``attach`` arguments (the
run-time lists) are read from the syntax tree, so they must stay literals.
"""

from __future__ import annotations

import ast
import importlib
import json
import os
import subprocess
import sys
import textwrap
import types
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "perimctl"

#: Must be lazy (so that the parsing below cannot find nothing and pass).
EXPECTED = {
    "perimctl",
    "perimctl.allocation",
    "perimctl.bridge",
    "perimctl.control",
    "perimctl.control.design",
    "perimctl.figures",
    "perimctl.envs",
    "perimctl.navigation",
    "perimctl.perimeter",
    "perimctl.recording",
    "perimctl.sim",
    "perimctl.sim.scenario",
    "perimctl.study",
}

#: What building the parser (``perimctl --help``, ``perimctl design --help``) must not load.
HEAVY = ("casadi", "control", "dask", "pandas", "cyclonedds", "scipy.optimize", "numba")


def _is_type_checking(node: ast.stmt) -> bool:
    return (
        isinstance(node, ast.If)
        and isinstance(node.test, ast.Name)
        and (node.test.id == "TYPE_CHECKING")
    )


def _attach_call(block: list[ast.stmt]) -> ast.Call | None:
    for node in block:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call):
            func = node.value.func
            if isinstance(func, ast.Name) and func.id in ("attach", "_attach"):
                return node.value
    return None


def _lazy_inits() -> dict[str, tuple[Path, ast.If, ast.Call]]:
    """Package name -> (its __init__.py, the ``if TYPE_CHECKING`` node, the attach call)."""
    out = {}
    for init in sorted(PACKAGE.rglob("__init__.py")):
        tree = ast.parse(init.read_text(encoding="utf-8"))
        for node in tree.body:
            if _is_type_checking(node):
                assert isinstance(node, ast.If)
                call = _attach_call(node.orelse)
                if call is not None:
                    rel = init.parent.relative_to(ROOT)
                    out[".".join(rel.parts)] = (init, node, call)
    return out


LAZY = _lazy_inits()


def _runtime(call: ast.Call) -> dict[str, Any]:
    """The literal arguments of an ``attach(__name__, ...)`` call."""
    args = [ast.literal_eval(a) for a in call.args[1:]]
    kw = {k.arg: ast.literal_eval(k.value) for k in call.keywords}
    return {
        "submodules": tuple(args[0]),
        "reexports": tuple(args[1]) if len(args) > 1 else tuple(kw.get("reexports", ())),
        "names": dict(kw.get("names", {})),
        "public": tuple(kw.get("public", ())),
    }


def _checked_imports(node: ast.If) -> dict[str, Any]:
    """What the ``if TYPE_CHECKING:`` block imports: submodules, star imports, names."""
    subs, stars, names, public = set(), set(), {}, None
    for stmt in node.body:
        if isinstance(stmt, ast.ImportFrom) and stmt.level == 1:
            if stmt.module is None:
                subs |= {a.name for a in stmt.names}
            elif stmt.names[0].name == "*":
                stars.add(stmt.module)
            else:
                names.update({a.asname or a.name: stmt.module for a in stmt.names})
        elif isinstance(stmt, ast.Assign) and isinstance(stmt.value, ast.List):
            if any(isinstance(t, ast.Name) and t.id == "__all__" for t in stmt.targets):
                public = tuple(ast.literal_eval(stmt.value))
    return {"submodules": subs, "stars": stars, "names": names, "public": public}


def test_the_lazy_packages_are_found():
    assert set(LAZY) == EXPECTED


@pytest.mark.parametrize("package", sorted(EXPECTED))
def test_type_checking_imports_name_the_runtime_lists(package):
    _, node, call = LAZY[package]
    runtime, checked = _runtime(call), _checked_imports(node)
    assert checked["submodules"] == set(runtime["submodules"])
    assert checked["stars"] == set(runtime["reexports"])
    assert checked["names"] == runtime["names"]
    if checked["public"] is not None:  # a literal __all__ head (the top-level package)
        assert checked["public"] == runtime["public"]


def _source_all(package: str, sub: str) -> list[str]:
    """``__all__`` of ``package.sub``, imported directly."""
    names = importlib.import_module(f"{package}.{sub}").__all__
    assert isinstance(names, list | tuple), (package, sub)
    return list(names)


@pytest.mark.parametrize("package", sorted(EXPECTED))
def test_all_is_the_union_of_the_sources(package):
    _, node, call = LAZY[package]
    runtime, checked = _runtime(call), _checked_imports(node)
    pkg = importlib.import_module(package)
    if checked["stars"]:  # star re-exports: __all__ is the union, each name once
        union = set(runtime["public"])
        for sub in checked["stars"]:
            mod = importlib.import_module(f"{package}.{sub}")
            union |= set(_source_all(package, sub))
            for name in _source_all(package, sub):
                assert getattr(pkg, name) is getattr(mod, name), (package, name)
                assert not name.startswith("_"), (package, name)  # _lazy skips private names
                assert name not in runtime["submodules"], (package, name)
        assert set(pkg.__all__) == union
        assert len(pkg.__all__) == len(union), "a name re-exported twice"
        in_order = list(runtime["public"])  # the order: that of the re-export list
        for sub in runtime["reexports"]:
            in_order += _source_all(package, sub)
        assert pkg.__all__ == in_order
    else:  # names one by one: __all__ is among them, each from its source's __all__
        assert set(pkg.__all__) <= set(checked["names"])
        for name in pkg.__all__:
            assert name in _source_all(package, checked["names"][name]), (package, name)
    for name, sub in checked["names"].items():
        mod = importlib.import_module(f"{package}.{sub}")
        assert getattr(pkg, name) is getattr(mod, name), (package, name)
    for sub in checked["submodules"]:
        assert getattr(pkg, sub) is importlib.import_module(f"{package}.{sub}")


def test_star_import_dir_and_the_familiar_paths():
    import perimctl as pc

    ns: dict[str, Any] = {}
    exec("from perimctl import *", ns)
    assert set(ns) - {"__builtins__"} == set(pc.__all__)
    assert pc.World is pc.sim.World is pc.sim.world.World
    assert isinstance(pc.allocation.greedy, types.ModuleType)
    assert pc.allocation.greedy.__name__ == "perimctl.allocation.greedy"
    assert pc.load_scenario is pc.sim.scenario.files.load_scenario
    assert pc.scenario_from_dict is pc.sim.scenario.validate.validate_scenario
    assert {"World", "sim", "__version__"} <= set(dir(pc))
    with pytest.raises(AttributeError, match=r"^module 'perimctl' has no attribute 'Wrold'$"):
        pc.Wrold  # noqa: B018
    with pytest.raises(AttributeError, match="has no attribute '__wrapped__'"):
        pc.sim.__wrapped__  # noqa: B018


def _fake_package(root: Path, name: str) -> None:
    """A package ``name`` with submodules a, b, c, d: b, a and d star re-exported (d's one
    name is ``d``), x from c."""
    pkg = root / name
    pkg.mkdir()
    (pkg / "__init__.py").write_text(
        "from perimctl._lazy import attach\n"
        "__getattr__, __dir__ = attach(__name__, ('a', 'b', 'c'), ('b', 'a', 'd'),\n"
        "                              names={'x': 'c'}, public=('c',))\n"
    )
    (pkg / "a.py").write_text("__all__ = ['f']\ndef f(): return 'a'\n")
    (pkg / "b.py").write_text("__all__ = ['g']\ndef g(): return 'b'\n")
    (pkg / "c.py").write_text("x = 1\ny = 2\n")
    (pkg / "d.py").write_text("__all__ = ['d']\ndef d(): return 'd'\n")


def test_attach_imports_on_first_use_and_caches(tmp_path, monkeypatch):
    name = "perimctl_lazy_fake"
    _fake_package(tmp_path, name)
    monkeypatch.syspath_prepend(str(tmp_path))
    pkg = importlib.import_module(name)
    try:
        assert f"{name}.a" not in sys.modules
        assert pkg.g() == "b"  # b comes first: a is not needed
        assert f"{name}.a" not in sys.modules and "g" in vars(pkg)
        assert pkg.x == 1 and "x" in vars(pkg) and "y" not in vars(pkg)
        assert isinstance(pkg.a, types.ModuleType)
        assert pkg.d() == "d"  # the function, not the module
        assert pkg.__all__ == ["c", "g", "f", "d"]
        assert "f" in dir(pkg) and "b" in dir(pkg)
        with pytest.raises(AttributeError, match=rf"^module '{name}' has no attribute 'y'$"):
            pkg.y  # noqa: B018
    finally:
        for key in [k for k in sys.modules if k.split(".")[0] == name]:
            del sys.modules[key]


def _loaded_by(code: str) -> set[str]:
    """The modules a fresh interpreter has loaded after running ``code``."""
    child = code + "\nimport sys, json\nprint(json.dumps(sorted(sys.modules)))\n"
    res = subprocess.run(
        [sys.executable, "-c", child], cwd=ROOT, capture_output=True, text=True, check=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    return set(json.loads(res.stdout.splitlines()[-1]))


def test_building_the_parser_loads_no_heavy_dependency():
    loaded = _loaded_by("import perimctl.cli\nperimctl.cli.build_parser()")
    assert "perimctl.control._cli" in loaded  # (the parser was built)
    assert sorted(loaded & set(HEAVY)) == []


def test_listing_the_scenarios_loads_neither_heavy_dependencies_nor_numpy():
    code = textwrap.dedent(
        """\
        import contextlib, io
        from perimctl.cli import main
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main(["scenarios"]) == 0
        assert "single_circle" in out.getvalue()
        """
    )
    loaded = _loaded_by(code)
    assert sorted(loaded & {*HEAVY, "numpy", "scipy"}) == []
