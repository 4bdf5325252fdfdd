"""Sphinx configuration of the perimctl site (``make docs``; checked by tests/test_docs.py).

The user guide is written as pages (``docs/guide``), the API reference is generated from
the numpydoc docstrings, the notebooks are rendered from their committed form (without
outputs; not executed, so the build is quick and needs no kernel), and the examples gallery
is sphinx-gallery's rendering of ``examples/*.py`` (into ``docs/auto_examples``, which is
generated and not committed).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import perimctl

os.environ.setdefault("MPLBACKEND", "Agg")  # the gallery's examples draw without a display
sys.path.insert(0, str(Path(__file__).parent / "_ext"))  # the local extensions below

project = "perimctl"
author = "perimctl developers"
release = version = perimctl.__version__
copyright = "perimctl developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "notebook_pages",  # docs/_ext: the notebooks as pages, as committed (not executed)
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
# the gallery also writes a notebook of every example: those are downloads, not pages
exclude_patterns = ["_build", "_ext", "**/.ipynb_checkpoints", "auto_examples/*.ipynb"]
root_doc = "index"

# links to repository files (examples/, analysis/README.md, report/) are plain links on the
# site, not cross-references to pages
myst_all_links_external = True
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "none"  # the numpydoc sections carry the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# The examples gallery: every examples/NN_*.py is run (Agg backend, its figures written to a
# scratch folder, no figure left open from before it: docs/_ext/perimctl_gallery.py) and
# becomes a page with its output and figures; _common.py is the scripts' shared helper.
# sphinx-gallery reruns only the scripts that changed since the last build of
# docs/auto_examples.
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"[\\/]\d\d_[^\\/]*\.py$",
    "ignore_pattern": r"_common\.py$",
    "within_subsection_order": "FileNameSortKey",
    "reset_argv": "perimctl_gallery.example_argv",
    "download_all_examples": False,
    "write_computation_times": False,
    "remove_config_comments": True,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib", "perimctl_gallery.close_figures"),
}

html_theme = "pydata_sphinx_theme"
html_title = f"perimctl {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path: list[str] = []
