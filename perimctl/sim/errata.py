"""Where the thesis leaves the integrated simulation unspecified (thesis Ch. 3-4).

Examples
--------
>>> from perimctl.sim.errata import ERRATA
>>> all(e.id.startswith("SIM-") for e in ERRATA)
True
"""

from __future__ import annotations

from perimctl.errata import Erratum

__all__ = ["ERRATA"]

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        id="SIM-LOOP",
        where="Sec. 3.3, Fig. 1.2 (pipeline)",
        printed=(
            "The pipeline (representation -> allocation -> navigation) is described per module; "
            "the time discretisation, the order of the modules within a step and when the "
            "perimeters are re-interpolated relative to the robots' motion are not given."
        ),
        correct=(
            "Fixed step dt: navigation_step at t_k, exact unicycle step to t_k+1, then the "
            "perimeter set advances (every perimeter.update_interval, a whole number of steps); "
            "on merge/split: successors, reallocation and exit points are recomputed before the "
            "next navigation step; references are carried onto every refitted curve by "
            "projection (never restarted)."
        ),
        evidence=(
            "Design choice documented in perimctl.sim.world; tests/test_world.py "
            "test_reference_is_continuous_through_a_merge and "
            "test_reference_is_continuous_through_a_split show the reference jumps by no more "
            "than reference_speed*dt plus the local curve change at the events."
        ),
        status="clarified",
        kind="design",
    ),
    Erratum(
        id="SIM-EQ3.2-RATE",
        where="Eq. 3.2 (boundary much slower than the robots)",
        printed="||x_dot(t)|| >> ||dB(Omega)/dt||, used only to justify trackability.",
        correct=(
            "Also used as the justification of a multi-rate simulation: perimeters are "
            "re-interpolated every update_interval (default 0.25 s) while control runs every "
            "dt; with boundary speeds of a few cm/s a curve moves by millimetres per update. "
            "update_interval = dt restores per-step re-interpolation."
        ),
        evidence=(
            "Profiling of dynamic_demo (analysis/bench_simulation.py): motion, refit and "
            "re-projection every 0.05 s cost more than the navigation itself; "
            "tests/test_world.py test_small_error_decays_at_the_designed_rate runs with "
            "update_interval = dt."
        ),
        status="clarified",
        kind="design",
    ),
)
