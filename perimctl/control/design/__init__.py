"""Design a tracking controller for any planar vehicle (thesis Sec. 3.3.4 generalised).

The thesis derives its controller by hand for one model, the unicycle. This subpackage
derives one for any vehicle given symbolically (CasADi) as kinematics, roles, tracked point
and limits (:class:`VehicleSpec`):

* :mod:`~perimctl.control.design.spec` -- the model record;
* :mod:`~perimctl.control.design.models` -- the built-in unicycle, drone and car;
* :mod:`~perimctl.control.design.dynamics` -- path-frame error dynamics, nominal motion,
  linearisation (Eq. 3.10-3.16 generalised);
* :mod:`~perimctl.control.design.placement` -- design poles, controllability, closed-form and
  numeric pole placement (Eq. 3.17-3.22 generalised);
* :mod:`~perimctl.control.design.pipeline` -- :func:`design_tracking`, the gain schedule over
  (speed, curvature), the runtime law and the verification (eigenvalues, margins, Lyapunov,
  simulated decay rate).

Examples
--------
>>> from perimctl.control.design import car_spec, design_tracking
>>> design = design_tracking(car_spec(wheelbase=0.3), n_s=4, n_kappa=5)
>>> design.verify(simulate=False).passed
True

Too coarse a schedule: the gains interpolated between its nodes lose margin, and the check
says so:

>>> coarse = design_tracking(car_spec(wheelbase=0.3), n_s=3, n_kappa=3).verify(simulate=False)
>>> [name for name, ok in coarse.checks.items() if not ok], round(coarse.min_margin_between, 2)
(['margin_between_nodes'], 0.57)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import dynamics, models, pipeline, placement, spec  # noqa: F401
    from .dynamics import *  # noqa: F403
    from .models import *  # noqa: F403
    from .pipeline import *  # noqa: F403
    from .placement import *  # noqa: F403
    from .spec import *  # noqa: F403

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from ..._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        ("dynamics", "models", "pipeline", "placement", "spec"),
        ("spec", "models", "dynamics", "placement", "pipeline"),
    )  # fmt: skip
