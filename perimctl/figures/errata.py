"""Where the thesis's Chapter 4 (the experiments) is wrong or ambiguous."""

from __future__ import annotations

from perimctl.errata import Erratum

__all__ = ["ERRATA"]

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        id="EXP-SINGLE",
        where="Sec. 4.2 (Experiment 1, actuators)",
        printed="'we detected the same behavior as for the single robot experiment'",
        correct="Chapter 4 has no single-robot experiment; the sentence refers to nothing. "
        "The report checks the actuator claim on the controller's demand of each "
        "experiment itself (claim 'limits').",
        evidence="Sections 4.1-4.7 list every experiment: all use four robots.",
        status="clarified",
    ),
    Erratum(
        id="EXP7-SIMUL",
        where="Sec. 4.6 (Experiment 7) with Sec. 4.7, Fig. 4.24d",
        printed="'Simultaneously to the merge of two perimeters, the remaining one splits'",
        correct="Fig. 4.24d and its text put the merge at about 80 s and the split at about "
        "90 s: ten seconds apart, merge first. The scenario and the claims follow the "
        "figure (claims 'merge', 'split', 'order').",
        evidence="Sec. 4.7: 'at approximately second 80.0 ... a merge happens ... Then, at "
        "approximately second 90.0 when a split occurs'.",
        status="clarified",
    ),
)
