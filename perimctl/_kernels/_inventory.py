"""The inventory of the compiled kernels: every numba dispatcher this package defines.

A kernel is an *entry* when Python calls it; the others are called only from inside other
kernels, and numba compiles them into their callers (a caller loaded from the on-disk cache
never compiles them at all). :func:`perimctl.warmup` uses the inventory to say which entry
kernels a warm-up left uncompiled.

Examples
--------
>>> from perimctl._kernels._inventory import entry_kernels, kernels
>>> "team.team_step" in kernels() and "team.team_step" in entry_kernels()
True
>>> "frames._frame_at" in entry_kernels()  # called from inside other kernels only
False
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from types import CodeType
from typing import Any

from numba.core.dispatcher import Dispatcher

__all__ = ["compiled", "entry_kernels", "kernels"]


def kernels() -> dict[str, Dispatcher]:
    """Every kernel of :mod:`perimctl._kernels`, as ``"module.name" -> dispatcher``, sorted.

    A kernel belongs to the module that defines it (a module's imports of another module's
    kernels are not listed twice).
    """
    package = __name__.rpartition(".")[0]
    out: dict[str, Dispatcher] = {}
    for info in sorted(pkgutil.iter_modules([str(Path(__file__).parent)]), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{package}.{info.name}")
        for name, obj in sorted(vars(module).items()):
            if isinstance(obj, Dispatcher) and obj.py_func.__module__ == module.__name__:
                out[f"{info.name}.{name}"] = obj
    return out


def _names(code: CodeType) -> set[str]:
    """The global names ``code`` and its nested functions refer to."""
    out = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, CodeType):
            out |= _names(const)
    return out


def entry_kernels() -> dict[str, Dispatcher]:
    """The kernels no other kernel calls (the ones Python calls), sorted by name."""
    everything = kernels()
    called: set[int] = set()
    for disp in everything.values():
        scope: dict[str, Any] = disp.py_func.__globals__
        for name in _names(disp.py_func.__code__):
            obj = scope.get(name)
            if isinstance(obj, Dispatcher) and obj is not disp:
                called.add(id(obj))
    return {k: d for k, d in everything.items() if id(d) not in called}


def compiled(dispatcher: Dispatcher) -> bool:
    """Whether ``dispatcher`` has a compiled (or cache-loaded) version in this process."""
    return bool(dispatcher.signatures)
