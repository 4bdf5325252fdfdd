"""What the claim checks share (perimctl.figures.claims_base): the tracking controller's
demand, recomputed from the log, is the logged command wherever nothing clipped it."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf
from perimctl.figures.claims_base import Evidence, evidence_for


@pytest.fixture(scope="module")
def runs():
    """Experiment 4's reference run (full length)."""
    sc = pc.load_scenario(pf.experiment_by_key("exp4").scenario)
    return {"exp4": pc.World.from_scenario(sc).run()}


def _ev(key: str, off=None) -> Evidence:
    return evidence_for(pc.load_scenario(pf.experiment_by_key(key).scenario), off)


def test_demand_is_the_logged_command_where_nothing_clips_it(runs):
    res = runs["exp4"]
    dem = pf.tracking_demand(res, _ev("exp4"))
    tr = res.phase == res.phase_code("tracking")
    free = tr & (np.abs(dem[..., 1]) < 0.99 * res.w_max) & (np.abs(dem[..., 0]) < 0.99 * res.v_max)
    assert free.mean() > 0.5
    np.testing.assert_allclose(dem[free], res.commands[free], rtol=0, atol=1e-9)
