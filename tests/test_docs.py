"""The documentation site builds without a single warning and documents every public name.

Runs what ``make docs`` runs (``sphinx-build -W``) into a temporary folder: a docstring
that docutils or numpydoc cannot parse, a broken cross-reference, a guide page missing from
the toctree, a notebook that does not render or an example of the gallery that fails
fails here.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("myst_parser")
pytest.importorskip("sphinx_gallery")

# myst-parser still uses an API Sphinx 11 removes (not ours to fix)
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


GUIDE = sorted(p.stem for p in (ROOT / "docs" / "guide").glob("*.md"))
EXAMPLES = sorted(p.stem for p in (ROOT / "examples").glob("[0-9]*.py"))


def test_pages_exist(site):
    pages = ["index", "api/bridge", "notebooks/01_error_dynamics", "notebooks/04_study_analysis",
             "auto_examples/index", *(f"guide/{g}" for g in GUIDE),
             *(f"auto_examples/{e}" for e in EXAMPLES)]  # fmt: skip
    for page in pages:
        assert (site / f"{page}.html").exists(), page
    for page in ("simulation", "scenarios", "control", "transit", "patrol", "reproduction"):
        assert page in GUIDE, page
    bridge = (site / "guide/bridge.html").read_text()
    assert "nav_msgs::msg::dds_::Odometry_" in bridge and "rt/tb3_0/odom" in bridge
    nb = (site / "notebooks/02_pole_placement.html").read_text()
    assert "highlight-python" in nb  # code cells rendered as code


def test_guide_pages_are_pages_of_their_own():
    """Every guide page is written as a page (no slice of the README) and is in the toctree."""
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for page in GUIDE:
        text = (ROOT / "docs" / "guide" / f"{page}.md").read_text(encoding="utf-8")
        assert "{include}" not in text, page
        assert text.startswith("# "), page
        assert f"guide/{page}\n" in index, page


def test_the_gallery_shows_every_example_with_its_output(site):
    index = (site / "auto_examples/index.html").read_text()
    for name in EXAMPLES:
        assert f"{name}.html" in index, name
        page = (site / f"auto_examples/{name}.html").read_text()
        # the script was run: its own check printed "ok: ...", never "FAILED"
        assert "ok: " in page and "FAILED" not in page, name
    figures = (site / "auto_examples/01_run_a_scenario.html").read_text()
    # the run's figure, scraped from matplotlib and copied into the site
    assert "sphx_glr_01_run_a_scenario_001.png" in figures
    assert (site / "_images/sphx_glr_01_run_a_scenario_001.png").stat().st_size > 1000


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
