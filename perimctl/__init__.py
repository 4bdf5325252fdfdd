"""perimctl: multiple dynamic perimeter surveillance with mobile robots.

The package follows the pipeline of the thesis (Chapter 3):

* :mod:`perimctl.perimeter` -- closed B-spline perimeters, sample motion,
  merge and split, the evolving set (Sec. 3.1);
* :mod:`perimctl.allocation` -- coverage efficiency and greedy allocation,
  exit points and perimeter swapping (Sec. 3.2, 3.3.5);
* :mod:`perimctl.control` -- symbolic derivation and verification of the
  tangent-linearisation tracking controller (Sec. 3.3.4);
* :mod:`perimctl.navigation` -- unicycle robots, references, collision
  avoidance and the tracker (Sec. 3.3.2-3.3.4);
* :mod:`perimctl.sim` -- the simulation loop built from parts, and scenario files;
* :mod:`perimctl.registry` -- the parts a scenario file names, and the plug-ins' parts;
* :mod:`perimctl.bridge` -- the pipeline on live robots: a ROS 2 bridge over DDS;
* :mod:`perimctl.recording` -- MCAP recordings of runs for Foxglove;
* :mod:`perimctl.study` -- studies: many seeded runs on Dask into one table;
* :mod:`perimctl.envs` -- PettingZoo and Gymnasium environments over the same world;
* :mod:`perimctl.figures` -- the Chapter 4 figures and the report.

Subpackages, their modules and the names re-exported here are imported on first use
(:mod:`perimctl._lazy`), so that a command imports only what it runs.

Examples
--------
>>> import perimctl as pc
>>> issubclass(pc.InputError, pc.PerimctlError)
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

# _startup first: importing it guards the perimctl command's start-up against Ctrl-C and sets
# the BLAS thread counts before numpy loads
from . import _startup
from ._version import __version__
from .errata import Erratum
from .errors import CorruptFileError, InputError, PerimctlDeprecationWarning, PerimctlError

if TYPE_CHECKING:
    from . import (  # noqa: F401
        _io,
        _kernels,
        _lazy,
        _startup,
        _validate,
        _version,
        allocation,
        bridge,
        control,
        envs,
        errata,
        errors,
        navigation,
        perimeter,
        recording,
        registry,
        sim,
        study,
    )
    from .allocation import *  # noqa: F403
    from .control import *  # noqa: F403
    from .navigation import *  # noqa: F403
    from .perimeter import *  # noqa: F403
    from .registry import (
        BUILTINS,
        ENTRY_POINTS,
        KINDS,
        REGISTRY,
        KeyInfo,
        NoKeys,
        Part,
        PartKind,
        Registry,
        key_doc,
        register,
        setting,
    )
    from .sim import *  # noqa: F403

    __all__ = [
        "BUILTINS",
        "ENTRY_POINTS",
        "KINDS",
        "REGISTRY",
        "CorruptFileError",
        "Erratum",
        "InputError",
        "KeyInfo",
        "NoKeys",
        "Part",
        "PartKind",
        "PerimctlDeprecationWarning",
        "PerimctlError",
        "Registry",
        "__version__",
        "allocation",
        "bridge",
        "control",
        "envs",
        "errata",
        "key_doc",
        "navigation",
        "perimeter",
        "recording",
        "register",
        "registry",
        "setting",
        "sim",
        "study",
    ]
    __all__ += allocation.__all__ + control.__all__ + navigation.__all__
    __all__ += perimeter.__all__ + sim.__all__
else:
    from ._lazy import attach as _attach

    # The subpackages load on first use (perimctl._lazy). __all__: the names below, then the
    # public names of the five subpackages the package re-exports (which it imports).
    __getattr__, __dir__ = _attach(
        __name__,
        (
            "_io", "_kernels", "_lazy", "_startup", "_validate", "_version", "allocation",
            "bridge", "control", "envs", "errata", "errors", "navigation", "perimeter",
            "recording", "registry", "sim", "study",
        ),
        ("allocation", "control", "navigation", "perimeter", "sim"),
        names={
            "BUILTINS": "registry", "ENTRY_POINTS": "registry", "KINDS": "registry",
            "REGISTRY": "registry", "KeyInfo": "registry", "NoKeys": "registry",
            "Part": "registry", "PartKind": "registry", "Registry": "registry",
            "key_doc": "registry", "register": "registry", "setting": "registry",
        },
        public=(
            "BUILTINS", "ENTRY_POINTS", "KINDS", "REGISTRY", "CorruptFileError", "Erratum",
            "InputError", "KeyInfo", "NoKeys", "Part", "PartKind", "PerimctlDeprecationWarning",
            "PerimctlError", "Registry", "__version__", "allocation", "bridge", "control",
            "envs", "errata", "key_doc", "navigation", "perimeter", "recording", "register",
            "registry", "setting", "sim", "study",
        ),
    )  # fmt: skip
