"""The parts every claim check shares: the :class:`Claim` record and its verdicts, the
:class:`Evidence` a check may need besides the run, and the readings of a run the checks
take (which rows are tracking, the tracking controller's demand, the perimeters at an
instant).

The checks themselves are in :mod:`perimctl.figures.claims` (the claims of every
experiment, and :func:`~perimctl.figures.claims.assess_experiment`) and
:mod:`perimctl.figures.claims_experiments` (those of one experiment each).

Examples
--------
>>> from perimctl.figures.claims_base import Claim, claims_from_dicts
>>> c = Claim("robots never collide", "no collision", "0.45 m", "reproduced", id="collision")
>>> claims_from_dicts([c.as_dict()]) == (c,)
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING

import numpy as np
import shapely

from ..sim.result import PerimeterSnapshot, SimulationResult
from .windows import window_by_name as _window_by_name

if TYPE_CHECKING:
    from ..control.gains import GainSchedule
    from ..sim.scenario.schema import Scenario

__all__ = [
    "DIFFERS",
    "NOT_TESTABLE",
    "REPRODUCED",
    "VERDICTS",
    "Claim",
    "Evidence",
    "claims_from_dicts",
    "evidence_for",
    "tracking_demand",
]

REPRODUCED, DIFFERS, NOT_TESTABLE = "reproduced", "differs", "not testable"
#: The three verdicts a claim can get.
VERDICTS: tuple[str, ...] = (REPRODUCED, DIFFERS, NOT_TESTABLE)

#: Defaults of the checks' tolerances (the thesis gives no numbers): the checks read the
#: current values with :func:`perimctl.figures.windows.window`, which the report's
#: window-sensitivity table varies.
TRACKING_TOL = _window_by_name("tracking_tol").value  #: m, per-robot RMS position error
SPIKE = 0.10  #: m, a position error above this while tracking counts as a spike (shown only)
LIMIT_TOL = _window_by_name("limit_tol").value  #: fraction of steps beyond a limit
BOUNDARY_RATIO = _window_by_name("boundary_ratio").value  #: Eq. 3.2: "much slower"


@dataclass(frozen=True)
class Claim:
    """One statement of the thesis checked against a run.

    Attributes
    ----------
    claim : str
        The statement.
    thesis : str
        What the thesis reports (value or description).
    measured : str
        What the run measured.
    verdict : str
        ``"reproduced"``, ``"differs"`` or ``"not testable"`` (:data:`VERDICTS`).
    note : str
        Why it differs or is not testable, or how it was measured.
    id : str
        Stable key of the claim within its experiment (the seed study counts verdicts
        per id).
    kind : str
        ``"prediction"`` (the pipeline produces it), ``"input"`` (the scenario's motion
        or geometry was designed to produce it, e.g. an event time) or ``"designed"``
        (it follows from the start poses or a scene laid out to produce it);
        :mod:`perimctl.figures.claim_kinds` gives every claim its kind, with the argument.
    group : str
        Claims that hinge on one event share a group (counted once in the overview);
        ``""``: the claim stands alone.
    """

    claim: str
    thesis: str
    measured: str
    verdict: str
    note: str = ""
    id: str = ""
    kind: str = "prediction"
    group: str = ""

    def as_dict(self) -> dict[str, str]:
        """Plain dict (for ``claims.json``)."""
        return asdict(self)


def claims_from_dicts(items: Sequence[dict]) -> tuple[Claim, ...]:
    """Inverse of :meth:`Claim.as_dict` over a list (unknown keys are ignored)."""
    names = {f.name for f in fields(Claim)}
    return tuple(Claim(**{k: v for k, v in d.items() if k in names}) for d in items)


@dataclass(frozen=True)
class Evidence:
    """What some checks need besides the run itself.

    Attributes
    ----------
    without_avoidance : SimulationResult or None
        The same scenario, seed and start poses run without the potential field (its
        repulsion and Algorithm 6's slowing off, the safety layer on,
        :func:`perimctl.figures.without_field`): the counterfactual of the collision claim
        and of Experiment 4's push.
    schedule : GainSchedule or None
        The gain schedule of the run's controller (to recompute the demand,
        :func:`tracking_demand`); ``None``: the default :class:`perimctl.GainSchedule`.
    nonlinear : bool
        Whether the run used the nonlinear control law.
    avoidance_distance : float
        Distance (m) below which the potential field acts.
    clearance_margin : float
        Clearance (m) the safety layer keeps beyond two radii.
    """

    without_avoidance: SimulationResult | None = None
    schedule: GainSchedule | None = None
    nonlinear: bool = False
    avoidance_distance: float = 1.0
    clearance_margin: float = 0.02


def evidence_for(scenario: Scenario, without_avoidance: SimulationResult | None) -> Evidence:
    """The :class:`Evidence` of a run of ``scenario`` (its controller and avoidance settings)."""
    from ..control.gains import GainSchedule

    c = scenario.controller
    cfg = scenario.tracker_config()
    dist, margin = 1.0, 0.02
    if cfg.avoidance is not None:
        dist = float(getattr(cfg.avoidance, "distance", dist))
        margin = float(getattr(cfg.avoidance, "margin", margin))
    return Evidence(
        without_avoidance=without_avoidance,
        schedule=GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form),
        nonlinear=bool(cfg.nonlinear),
        avoidance_distance=dist,
        clearance_margin=margin,
    )


def _verdict(ok: bool) -> str:
    return REPRODUCED if ok else DIFFERS


def _tracking(res: SimulationResult) -> np.ndarray:
    if "tracking" not in res.phase_names:
        return np.zeros(res.assigned.shape, dtype=bool)
    return res.phase == res.phase_code("tracking")


def _pos_err(res: SimulationResult) -> np.ndarray:
    return np.hypot(res.errors[..., 0], res.errors[..., 1])


def tracking_demand(res: SimulationResult, evidence: Evidence | None = None) -> np.ndarray:
    """What the tracking controller demanded, before saturation and avoidance, (T, R, 2).

    Recomputed from the logged error and feed-forward (Eq. 3.13, 3.15 with the gains of
    Eq. 3.21-3.22): ``v = v_d cos(e_theta) + k1 e_x``, ``w = w_d + k2 e_y + k3 e_theta``.
    NaN where the robot is not tracking. Where neither saturation nor avoidance acted it
    equals the logged command (a test checks it).

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> pf.tracking_demand(_example_result()).shape
    (3, 1, 2)
    """
    from ..control.gains import GainSchedule, control_law

    ev = evidence or Evidence()
    sched = ev.schedule if ev.schedule is not None else GainSchedule()
    out = np.full(res.commands.shape, np.nan)
    tr = _tracking(res)
    if not tr.any():
        return out
    ref = res.references[tr]
    vd, wd = ref[:, 3], ref[:, 4]
    g = sched(vd, wd)
    v, w = control_law(res.errors[tr], vd, wd, g, nonlinear=ev.nonlinear)
    out[tr, 0], out[tr, 1] = v, w
    return out


def _settled(res: SimulationResult, tr: np.ndarray, after: float) -> np.ndarray:
    """Tracking rows of robots that have been tracking for more than ``after`` s in a row."""
    n = round(after / res.dt)
    k = np.arange(tr.shape[0])[:, None]
    # index of the last row that was not tracking, carried forward
    last_off = np.maximum.accumulate(np.where(tr, -1, k), axis=0)
    return tr & (k - last_off > n)


def _snap_at(res: SimulationResult, t: float) -> PerimeterSnapshot:
    """The snapshot at or right after ``t`` (the last one if none is later)."""
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    if not snaps:
        raise ValueError(f"run {res.scenario!r} stored no perimeter snapshots to check")
    for s in snaps:
        if s.t >= t - 1e-6:
            return s
    return snaps[-1]


def _snap_before(res: SimulationResult, t: float) -> PerimeterSnapshot | None:
    """The last snapshot strictly before ``t``."""
    snaps = [s for s in sorted(res.snapshots, key=lambda s: s.t) if s.t < t - 1e-6]
    return snaps[-1] if snaps else None


def _polys(snap: PerimeterSnapshot) -> dict[str, shapely.Polygon]:
    return {pid: shapely.Polygon(np.asarray(c)) for pid, c in snap.calculated.items()}


def _final_ids(res: SimulationResult) -> list[str | None]:
    return [res.assigned_id(len(res.time) - 1, r) for r in range(res.n_robots)]


def _name_index(res: SimulationResult, name: str) -> int | None:
    return res.robot_names.index(name) if name in res.robot_names else None


def _row(res: SimulationResult, t: float) -> int:
    return int(np.clip(np.searchsorted(res.time, t - 1e-9), 0, len(res.time) - 1))


def _sequence(res: SimulationResult, r: int, k0: int) -> list[str]:
    """Distinct consecutive perimeters robot ``r`` was assigned from row ``k0`` on."""
    ids = res.assigned[k0:, r]
    out: list[str] = []
    for i in ids[np.r_[True, ids[1:] != ids[:-1]]]:
        if i >= 0:
            name = res.perimeter_ids[int(i)]
            if not out or out[-1] != name:
                out.append(name)
    return out
