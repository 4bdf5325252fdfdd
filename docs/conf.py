"""Sphinx configuration of the perimctl site (``make docs``; checked by tests/test_docs.py).

The user guide includes sections of the README (one source for both), the API reference is
generated from the numpydoc docstrings, and the notebooks are rendered from their
committed form (without outputs; not executed, so the build is quick and needs no kernel).
"""

from __future__ import annotations

import sys
from pathlib import Path

import perimctl

sys.path.insert(0, str(Path(__file__).parent / "_ext"))  # the local extension below

project = "perimctl"
author = "perimctl developers"
release = version = perimctl.__version__
copyright = "perimctl developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "notebook_pages",  # docs/_ext: the notebooks as pages, as committed (not executed)
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "**/.ipynb_checkpoints"]
root_doc = "index"

# the README's links point at repository files (examples/, analysis/README.md): on the site
# they are plain links, not cross-references to pages
myst_all_links_external = True
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "none"  # the numpydoc sections carry the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = f"perimctl {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path: list[str] = []
