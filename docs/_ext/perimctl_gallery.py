"""What the examples gallery calls by name (sphinx-gallery resolves these from ``conf.py``).

The example scripts take their output folder as their first argument (``examples/_common.py``)
and write their figures there; run by the gallery they write into one scratch folder of this
build, removed when the build ends, so the documentation build leaves nothing in the tree.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
from typing import Any

_OUT: list[str] = []


def example_argv(gallery_conf: dict[str, Any], script_vars: dict[str, Any]) -> list[str]:
    """The command-line arguments of an example run by the gallery: the scratch folder."""
    if not _OUT:
        _OUT.append(tempfile.mkdtemp(prefix="perimctl-gallery-"))
        atexit.register(shutil.rmtree, _OUT[0], True)
    return [_OUT[0]]


def close_figures(gallery_conf: dict[str, Any], fname: Any) -> None:
    """Close every open matplotlib figure before an example runs.

    The gallery shows the figures open after a script; a build inside a test process (or
    after another example) may have figures open already, which would be shown as the
    example's.
    """
    import matplotlib.pyplot as plt

    plt.close("all")
