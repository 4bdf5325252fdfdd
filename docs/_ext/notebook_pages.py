"""Notebooks as pages: an ``.ipynb`` source parser for Sphinx built on MyST-Parser.

The notebooks are committed without outputs and executed by the tests, so the site shows
them as they are: every markdown cell as MyST markdown, every code cell as a Python code
block. (myst-nb does the same with execution switched off, but its import alone brings in
its execution and caching machinery, a large share of the time budget of the docs build
the tests run; reading a notebook is a few lines with nbformat.)
"""

from __future__ import annotations

from typing import Any

import nbformat
from myst_parser.parsers.sphinx_ import MystParser


def notebook_to_myst(text: str) -> str:
    """The MyST markdown of a notebook's JSON text (markdown cells, then code blocks)."""
    nb = nbformat.reads(text, as_version=4)
    parts = []
    for cell in nb.cells:
        src = cell.source.rstrip()
        if not src:
            continue
        if cell.cell_type == "markdown":
            parts.append(src)
        elif cell.cell_type == "code":
            fence = "````" if "```" in src else "```"
            parts.append(f"{fence}python\n{src}\n{fence}")
    return "\n\n".join(parts) + "\n"


class NotebookParser(MystParser):
    """Parses ``.ipynb`` files as the MyST text of :func:`notebook_to_myst`."""

    supported = ("ipynb",)

    def parse(self, inputstring: str, document: Any) -> None:
        super().parse(notebook_to_myst(inputstring), document)


def setup(app: Any) -> dict[str, Any]:
    app.add_source_suffix(".ipynb", "ipynb")
    app.add_source_parser(NotebookParser)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
