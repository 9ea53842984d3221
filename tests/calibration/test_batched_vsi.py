"""The VSI model (appearance "vsi": the rock's t-family per impact energy quantile and
surface breakage) batched over many parameter vectors gives the one-vector-at-a-time
numbers, under Eq. 1 and under the log-normal strength."""

from __future__ import annotations

from unittest.mock import patch

import numpy as np
import pytest
from test_batched_model import (
    _random_z,
    assert_batched_bands_are_the_machines,
    assert_batched_residuals_are_the_one_by_one,
)

from vsikit.breakage import RockParameters
from vsikit.calibration import BeltCut, Calibrator, synthetic_cuts
from vsikit.calibration.batched import BatchedModel
from vsikit.calibration.parameters import STRENGTH_NAMES, VSI_NAMES
from vsikit.psd import RosinRammler
from vsikit.vsi.energy import FixedEnergy

ROCK = RockParameters(0.5, 18.0, 0.9)
FEED = RosinRammler(7.0, 1.1).to_psd()
#: Every value the VSI model reads varied (the surface progeny's shape too).
ALL_EQ1 = ("f_mat", "e0_min", "alpha", *VSI_NAMES)
ALL_LOGNORMAL = (*STRENGTH_NAMES, *VSI_NAMES)


def _cuts(speeds: tuple[float, ...] = (60.0, 70.0, 80.0)) -> list[BeltCut]:
    cuts = synthetic_cuts(ROCK, FEED, list(speeds), noise_pct=0.5, seed=3)
    # a second rotor radius: two groups of cuts, each its own array expression
    return cuts + [BeltCut(c.tip_speed_m_s, 0.3, c.feed, c.product, c.label + " r2")
                   for c in cuts[:1]]


@pytest.mark.parametrize(("selection", "vary", "impacts"), [
    ("eq1", None, 1), ("lognormal", None, 1), ("eq1", ALL_EQ1, 2),
    ("lognormal", ALL_LOGNORMAL, 2)])
def test_batched_vsi_residuals_are_the_one_by_one_residuals(
        selection: str, vary: tuple[str, ...] | None, impacts: int) -> None:
    """On the default energy source (analytic exit energy with the DEM's spread)."""
    cal = Calibrator(appearance="vsi", selection=selection, impacts=impacts, vary=vary)
    prob = cal.problem(_cuts())
    zs = assert_batched_residuals_are_the_one_by_one(prob)
    sim_many = prob.simulated_pct_many(zs[:5])
    assert np.max(np.abs(sim_many[3] - prob.simulated_pct(zs[3]))) < 1e-9


@pytest.mark.parametrize("selection", ["eq1", "lognormal"])
def test_batched_vsi_on_energies_per_class(selection: str) -> None:
    """A source whose energies differ per class (no shared row of quantiles)."""
    cal = Calibrator(appearance="vsi", selection=selection, energy_source=FixedEnergy(2500.0))
    prob = cal.problem(_cuts())
    zs = _random_z(prob, 9, seed=2)
    many = prob.residuals_many(zs)
    assert isinstance(prob._batched, BatchedModel)
    assert np.max(np.abs(many - np.array([prob.residuals(z) for z in zs]))) < 1e-9


def test_a_vsi_cascade_goes_vector_by_vector() -> None:
    cascade = [BeltCut(c.tip_speed_m_s, c.rotor_radius_m, c.feed, c.product, c.label,
                       cascade_pct=10.0) for c in _cuts()]
    prob = Calibrator(appearance="vsi", selection="lognormal").problem(cascade)
    zs = _random_z(prob, 2)
    assert np.array_equal(prob.residuals_many(zs)[1], prob.residuals(zs[1]))
    assert prob._batched is False


@pytest.mark.parametrize("selection", ["eq1", "lognormal"])
def test_batched_vsi_band_draws_give_the_machines_bands(selection: str) -> None:
    cuts = _cuts((60.0, 70.0, 80.0))
    cal = Calibrator(seed=0, appearance="vsi", selection=selection).fit([cuts[0], cuts[2]])
    assert_batched_bands_are_the_machines(cal, cuts[1], rtol=1e-9, atol=1e-9)


def test_a_vsi_fit_searches_with_batched_jacobians() -> None:
    """The VSI model's fit no longer runs scipy's one-vector trust region: every local
    run's Jacobian is one batched call, and the fit's numbers are the problem's own."""
    cuts = _cuts((60.0, 70.0, 80.0))
    cal = Calibrator(seed=0, appearance="vsi", selection="lognormal")
    with patch("vsikit.calibration.local_fit._trust_region",
               side_effect=AssertionError("one-vector search")):
        cal.fit([cuts[0], cuts[2]])
    prob = cal._problem
    assert prob.batchable
    res = prob.residuals(cal.result_.z)
    assert cal.result_.objective == pytest.approx(float(res @ res), rel=1e-12)
