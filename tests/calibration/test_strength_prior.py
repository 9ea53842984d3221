"""The log-normal strength's prior: from the rock type's rocks, never from earlier priors."""

from __future__ import annotations

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.breakage.params import thesis_table3
from vsikit.breakage.strength import eq1_strength
from vsikit.calibration.prior import STRENGTH_SD_PRIOR, Prior, strength_prior
from vsikit.materials.models import modelled_rock

EVERY = [r.params for r in thesis_table3() if not r.flags]


def _lognormal(sd: float, label: str) -> RockParameters:
    base = RockParameters(1.0, 15.0, 0.9)
    sources = tuple(sorted({"e50_kj_kg": "cuts", "strength_sd": label,
                            "strength_size_exp": "prior", "f_mat": "held", "e0_min": "held",
                            "alpha": "held"}.items()))
    return modelled_rock(base, "cubic", (), (), sources,  # type: ignore[arg-type]
                         (("e50_kj_kg", 3.0), ("strength_sd", sd), ("strength_size_exp", 0.7)))


def test_eq1_rows_give_e50_and_phi_and_no_spread():
    granites = [r.params for r in thesis_table3() if r.rock_type == "Granite" and not r.flags]
    pr = strength_prior(granites, EVERY)
    e50 = [eq1_strength(p.f_mat, p.e0_min, p.alpha)[0] for p in granites]
    assert pr["e50_kj_kg"][0] == pytest.approx(float(np.median(np.log(e50))))
    assert 0.85 < pr["strength_size_exp"][0] < 0.95
    assert pr["strength_sd"] == STRENGTH_SD_PRIOR


def test_a_spread_labelled_prior_never_enters_the_next_prior():
    from_priors = [_lognormal(0.35, "prior") for _ in range(3)]
    pr = strength_prior(from_priors, EVERY + from_priors)
    assert pr["strength_sd"] == STRENGTH_SD_PRIOR
    # their E50 came from the cuts: it counts; their phi did not: Table 3's does
    assert pr["e50_kj_kg"][0] == pytest.approx(np.log(3.0))
    assert pr["strength_size_exp"][0] > 0.85
    fitted = [_lognormal(sd, "cuts") for sd in (0.3, 0.4, 0.5)]
    pr = strength_prior(fitted, EVERY + fitted)
    assert pr["strength_sd"][0] == pytest.approx(np.log(0.4))


def test_the_calibration_prior_carries_the_strength():
    p = Prior.from_rocks(EVERY[:3], EVERY)
    assert {"e50_kj_kg", "strength_sd", "strength_size_exp"} <= set(p.mean)
