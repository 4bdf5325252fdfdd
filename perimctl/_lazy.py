"""Lazy package attributes (PEP 562): a package ``__init__`` that imports on first use.

Importing every module of every subpackage when ``perimctl`` is imported costs seconds
(scipy.optimize, numba, casadi, python-control, shapely, ...), which every command would
pay, ``perimctl --help`` included. A package ``__init__`` instead hands :func:`attach`
what it offers and binds the two functions it returns as its module-level ``__getattr__``
and ``__dir__``:

* a *submodule* name (``perimctl.allocation.greedy``) imports just that submodule;
* a name of the *names* table (an explicit ``from .sub import name`` of the package)
  imports just the submodule that defines it;
* any other public name is looked up in the *re-exported* submodules, the ones the package
  star-imports (``from .sub import *``): they are imported in the listed order, each one's
  ``__all__`` names stored in the package, until one of them defines the name (no two of
  them export the same name, ``tests/test_lazy.py`` checks, so this is the object the
  star imports bound; ``perimctl.control.GainSchedule`` imports the gains, not CasADi);
* ``__all__`` is ``public`` followed by the ``__all__`` of every re-exported submodule in
  the listed order (the list the star imports used to build); asking for it imports them
  all.

Whatever is found is stored in the package's globals, so a second lookup is a plain
dictionary hit that never reaches ``__getattr__``. That cache -- names added to the
package's namespace as they are first used -- is the module state PEP 562 is made for and
the only state this module keeps; :func:`attach` itself stores nothing. A name that no
submodule defines raises :class:`AttributeError` with Python's standard message. Private
and dunder names (``_x``, ``__wrapped__``, ...) are never looked up in the re-exported
submodules, so introspection that probes them (pytest, :mod:`inspect`, :mod:`doctest`)
imports nothing; only public names are re-exported.

For type checkers the ``__init__`` keeps its real imports under ``if TYPE_CHECKING:`` and
calls :func:`attach` in the ``else`` branch (``tests/test_lazy.py`` checks that both name
the same submodules and names). There ``__all__`` is only declared: its value would be
the ``__all__`` of submodules that mypy, inside the package's import cycle, may not have
inferred yet.

A submodule imported directly (``import package.sub``) is bound in its package by the
import system, as always; a re-exported name equal to a submodule's name would replace that
binding only once the package has loaded the re-exported names, so a package should not
re-export a name that is also one of its submodules.

Examples
--------
A package ``__init__``::

    from typing import TYPE_CHECKING

    if TYPE_CHECKING:
        from . import greedy, optimal
        from .greedy import *
        from .optimal import *

        __all__: list[str]
    else:
        from .._lazy import attach

        __getattr__, __dir__ = attach(__name__, ("greedy", "optimal"), ("greedy", "optimal"))

And its use:

>>> import perimctl.control as control
>>> control.GainSchedule.__module__  # imports perimctl.control.gains (not casadi)
'perimctl.control.gains'
>>> control.verify  # a submodule
<module 'perimctl.control.verify' from ...>
>>> control.no_such_name
Traceback (most recent call last):
...
AttributeError: module 'perimctl.control' has no attribute 'no_such_name'
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import Any

__all__ = ["attach"]


def attach(
    package: str,
    submodules: Sequence[str],
    reexports: Sequence[str] = (),
    *,
    names: Mapping[str, str] | None = None,
    public: Sequence[str] = (),
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for the package ``package`` (see the module doc).

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    submodules : sequence of str
        Its submodules (and subpackages) that attribute access may import: the name is the
        submodule.
    reexports : sequence of str
        The submodules whose ``__all__`` the package re-exports, in star-import order. One
        whose ``__all__`` holds its own name (a function named like its module) stays out
        of ``submodules``: the name is then the re-exported object.
    names : mapping of str to str, optional
        Names the package re-exports one by one: name -> the submodule that defines it.
    public : sequence of str
        The names ``__all__`` starts with, before those of ``reexports`` (names the
        package's globals or ``names`` already provide, or submodule names).

    Returns
    -------
    getattr : callable
        The package's ``__getattr__(name)``.
    dir : callable
        The package's ``__dir__()``: its globals, submodules, ``names`` and ``__all__``
        (which imports the re-exported submodules).

    Examples
    --------
    >>> from perimctl._lazy import attach
    >>> getattr_, dir_ = attach("perimctl.sim", ("result", "team"), ("result",))
    >>> getattr_("SimulationResult").__name__
    'SimulationResult'
    >>> getattr_("team").__name__
    'perimctl.sim.team'
    """
    subs = frozenset(submodules)
    order = tuple(reexports)
    table = dict(names or {})
    head = tuple(public)

    def namespace() -> dict[str, Any]:
        return vars(sys.modules[package])

    def submodule(name: str) -> ModuleType:
        module = importlib.import_module(f"{package}.{name}")
        namespace()[name] = module  # (the import system binds it too; a reload may not)
        return module

    def reexport(name: str) -> ModuleType:
        """Import the re-exported submodule ``name``; store its ``__all__`` names."""
        module = importlib.import_module(f"{package}.{name}")
        namespace().update((n, getattr(module, n)) for n in module.__all__)
        return module

    def __getattr__(name: str) -> Any:
        if name in table:
            value = getattr(importlib.import_module(f"{package}.{table[name]}"), name)
            namespace()[name] = value
            return value
        if name in subs:
            return submodule(name)
        if name == "__all__":
            everything = list(head)
            for sub in order:
                everything += reexport(sub).__all__
            namespace()["__all__"] = everything
            return everything
        if not name.startswith("_"):
            for sub in order:
                if name in reexport(sub).__all__:
                    return namespace()[name]
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        everything = namespace().get("__all__")
        if everything is None:
            everything = __getattr__("__all__")
        return sorted({*namespace(), *subs, *table, *everything})

    return __getattr__, __dir__
