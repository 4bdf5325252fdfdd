"""The documentation site builds without a single warning and documents every public name.

Runs what ``make docs`` runs (``sphinx-build -W``) into a temporary folder: a docstring
that docutils or numpydoc cannot parse, a broken cross-reference, a guide page whose README
section went missing or a notebook that does not render fails here.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("myst_parser")

# myst-parser's include directive still uses an API Sphinx 11 removes (not ours to fix)
pytestmark = pytest.mark.filterwarnings("ignore:'sphinx.environment.BuildEnvironment.app'")

ROOT = Path(__file__).parents[1]
SUBPACKAGES = ("perimeter", "allocation", "control", "navigation", "sim", "study", "bridge",
               "recording")  # fmt: skip


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built in this process (the package and its dependencies are imported once)."""
    from sphinx.cmd.build import build_main

    tmp = tmp_path_factory.mktemp("docs")
    out, warnings = tmp / "html", tmp / "warnings.txt"
    code = build_main(
        ["-b", "html", "-W", "--keep-going", "-q", "-w", str(warnings), str(ROOT / "docs"),
         str(out)]
    )  # fmt: skip
    assert code == 0, warnings.read_text()[-4000:] if warnings.exists() else code
    return out


def test_pages_exist(site):
    for page in ["index", "guide/bridge", "guide/scenarios", "guide/studies", "guide/simulation",
                 "guide/perimeters", "guide/control", "guide/allocation", "api/bridge",
                 "notebooks/01_error_dynamics", "notebooks/04_study_analysis"]:  # fmt: skip
        assert (site / f"{page}.html").exists(), page
    bridge = (site / "guide/bridge.html").read_text()
    assert "nav_msgs::msg::dds_::Odometry_" in bridge and "rt/tb3_0/odom" in bridge
    nb = (site / "notebooks/02_pole_placement.html").read_text()
    assert "highlight-python" in nb  # code cells rendered as code


def test_every_public_name_is_documented(site):
    from sphinx.util.inventory import InventoryFile

    with open(site / "objects.inv", "rb") as fh:
        inv = InventoryFile.load(fh, "", lambda *parts: "/".join(parts))
    documented = {name for kind in inv.data.values() for name in kind} if hasattr(inv, "data") \
        else {name for kind in inv.values() for name in kind}  # fmt: skip
    missing = []
    for sub in SUBPACKAGES:
        mod = importlib.import_module(f"perimctl.{sub}")
        for name in mod.__all__:
            obj = getattr(mod, name)
            if not callable(obj):  # submodules are pages; constants are documented in text
                continue
            # under the subpackage, or under the module of the subpackage defining it
            if not any(d.startswith(f"perimctl.{sub}.") and d.endswith(f".{name}")
                       for d in documented):  # fmt: skip
                missing.append(f"perimctl.{sub}.{name}")
    assert not missing, missing
