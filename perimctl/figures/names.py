"""The Chapter 4 experiments and the names of every file ``make figures`` writes.

One table drives both the driver (:mod:`perimctl.figures.__main__`) and the
tests: :data:`EXPERIMENTS` (thesis Sec. 4.2-4.6) and
:data:`INTERPOLATION_SCENES` (Sec. 4.1, Tables 4.1-4.2), and
:func:`figure_names` lists the figure files in thesis order.

Examples
--------
>>> from perimctl.figures import figure_names
>>> figure_names()[:3]
('fig1-03b-degrees.png', 'fig4-01-interpolation.png', 'fig4-02-interpolation-reduced.png')
>>> figure_names(["exp3"])[-1]
'fig4-24-coverage.png'
>>> len(FIGURE_NAMES)
25
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ..errors import InputError

__all__ = [
    "COVERAGE_EXPERIMENTS",
    "EXPERIMENTS",
    "FIGURE_NAMES",
    "INTERPOLATION_SCENES",
    "ExperimentSpec",
    "InterpolationScene",
    "experiment_by_key",
    "experiment_figure_names",
    "figure_names",
]


@dataclass(frozen=True)
class ExperimentSpec:
    """One Chapter 4 experiment.

    Attributes
    ----------
    key : str
        Short key used on the command line (``--only exp3``) and in file names.
    scenario : str
        Built-in scenario name (``perimctl/sim/scenarios/<scenario>.toml``).
    section : str
        Thesis section.
    first_figure : int
        Number ``n`` of its trajectories figure 4.n; actuators are 4.(n+1) and
        tracking errors 4.(n+2).
    title : str
        Short title.
    panels : int
        Number of panels of the trajectories figure.
    """

    key: str
    scenario: str
    section: str
    first_figure: int
    title: str
    panels: int = 3


@dataclass(frozen=True)
class InterpolationScene:
    """One scene of Fig. 4.1/4.2 and Tables 4.1/4.2.

    Attributes
    ----------
    key : str
        Short key (``"exp1-3"``).
    scenario : str
        Built-in scenario whose initial samples are the scene.
    label : str
        Row label of the thesis's tables.
    thesis_full_s, thesis_reduced_s : float
        Interpolation time printed in Table 4.1 (all samples) and Table 4.2
        (15 % removed), seconds.
    """

    key: str
    scenario: str
    label: str
    thesis_full_s: float
    thesis_reduced_s: float


EXPERIMENTS: tuple[ExperimentSpec, ...] = (
    ExperimentSpec("exp1", "exp1_expanding", "4.2", 3, "expanding perimeter, severe perturbation"),
    ExperimentSpec("exp2", "exp2_shrinking", "4.2", 6, "shrinking perimeter, severe perturbation"),
    ExperimentSpec("exp3", "exp3_split", "4.3", 9, "a perimeter splits", 4),
    ExperimentSpec("exp4", "exp4_merge", "4.4", 12, "two perimeters merge"),
    ExperimentSpec("exp5", "exp5_static_top", "4.5", 15, "three static perimeters, start at top"),
    ExperimentSpec(
        "exp6", "exp6_static_bottom", "4.5", 18, "three static perimeters, start at bottom"
    ),
    ExperimentSpec("exp7", "exp7_dynamic_multi", "4.6", 21, "three dynamic perimeters", 4),
)

#: Experiments shown in Fig. 4.24 (Sec. 4.7), in panel order.
COVERAGE_EXPERIMENTS: tuple[str, ...] = ("exp3", "exp5", "exp6", "exp7")

INTERPOLATION_SCENES: tuple[InterpolationScene, ...] = (
    InterpolationScene("exp1-3", "exp1_expanding", "Experiment 1 and 3", 0.121, 0.083),
    InterpolationScene("exp2", "exp2_shrinking", "Experiment 2", 0.112, 0.092),
    InterpolationScene("exp4", "exp4_merge", "Experiment 4", 0.130, 0.097),
    InterpolationScene("exp5-7", "exp5_static_top", "Experiment 5, 6 and 7", 0.141, 0.101),
)

_STATIC_NAMES = (
    "fig1-03b-degrees.png",
    "fig4-01-interpolation.png",
    "fig4-02-interpolation-reduced.png",
)
_COVERAGE_NAME = "fig4-24-coverage.png"
_KINDS = ("trajectories", "actuators", "tracking-errors")


def experiment_by_key(key: str) -> ExperimentSpec:
    """The :class:`ExperimentSpec` with ``key`` (``"exp1"`` ... ``"exp7"``).

    Raises
    ------
    InputError
        Unknown key.

    Examples
    --------
    >>> from perimctl.figures import experiment_by_key
    >>> experiment_by_key("exp3").scenario
    'exp3_split'
    """
    for spec in EXPERIMENTS:
        if spec.key == key:
            return spec
    known = ", ".join(s.key for s in EXPERIMENTS)
    raise InputError(f"experiment {key!r}", f"is unknown (known: {known})")


def experiment_figure_names(key: str) -> tuple[str, str, str]:
    """File names of the trajectories, actuators and tracking-error figures of one experiment.

    Examples
    --------
    >>> from perimctl.figures import experiment_figure_names
    >>> for name in experiment_figure_names("exp1"):
    ...     print(name)
    fig4-03-exp1-trajectories.png
    fig4-04-exp1-actuators.png
    fig4-05-exp1-tracking-errors.png
    """
    spec = experiment_by_key(key)
    n = spec.first_figure
    traj, act, err = (f"fig4-{n + i:02d}-{spec.key}-{kind}.png" for i, kind in enumerate(_KINDS))
    return traj, act, err


def figure_names(experiments: Iterable[str] | None = None) -> tuple[str, ...]:
    """Every figure file ``make figures`` writes into ``report/figures/``, in thesis order.

    Parameters
    ----------
    experiments : iterable of str, optional
        Restrict to these experiment keys (``--only``); all seven by default.
        Fig. 4.24 is included when any of :data:`COVERAGE_EXPERIMENTS` is.

    Returns
    -------
    tuple of str
    """
    keys = [s.key for s in EXPERIMENTS] if experiments is None else list(experiments)
    for k in keys:
        experiment_by_key(k)
    out = list(_STATIC_NAMES)
    for spec in EXPERIMENTS:
        if spec.key in keys:
            out.extend(experiment_figure_names(spec.key))
    if any(k in COVERAGE_EXPERIMENTS for k in keys):
        out.append(_COVERAGE_NAME)
    return tuple(out)


#: All figure names of a full ``make figures`` run.
FIGURE_NAMES: tuple[str, ...] = figure_names()
