"""The log-normal strength per size: its selection, its size scaling and its checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsikit.breakage.params import RockParameters
from vsikit.breakage.strength import (
    X_REF_MM,
    lognormal_selection,
    median_strength_j_kg,
    normalised_energy_factor,
)
from vsikit.errors import InputError


def _phi(z: float) -> float:
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))


@pytest.mark.parametrize("x_mm", [0.1, 1.0, 10.0, 30.0])
def test_half_of_every_size_breaks_at_its_median_energy(x_mm):
    e50 = median_strength_j_kg(x_mm / 1e3, 3.0, 0.55)
    assert float(lognormal_selection(x_mm / 1e3, e50, 3.0, 0.6, 0.55)) == pytest.approx(0.5)
    # E50(x) = E50_ref (x / 10 mm)^-phi, in J/kg
    assert float(e50) == pytest.approx(3000.0 * (x_mm / X_REF_MM) ** -0.55, rel=1e-12)


def test_selection_is_the_normal_cdf_of_log_energy_over_strength():
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0005, 0.03, 50)
    e = rng.uniform(100.0, 20000.0, 50)
    got = lognormal_selection(x, e, 2.5, 0.7, 0.4)
    want = [_phi(math.log(ei / (2500.0 * (xi * 1e3 / 10.0) ** -0.4)) / 0.7)
            for xi, ei in zip(x, e, strict=True)]
    assert np.allclose(got, want, rtol=0, atol=1e-12)


def test_larger_particles_are_weaker_and_more_energy_breaks_more():
    x = np.array([0.016, 0.008, 0.004, 0.002])
    s = lognormal_selection(x[:, None], np.array([[2000.0, 4000.0, 8000.0]]), 3.0, 0.5, 0.5)
    assert np.all(np.diff(s, axis=0) < 0)      # finer: stronger, fewer break
    assert np.all(np.diff(s, axis=1) > 0)      # more energy: more break
    assert float(lognormal_selection(0.01, 0.0, 3.0, 0.5, 0.5)) == 0.0


def test_normalised_energy_keeps_e_over_e50():
    x = np.array([0.02, 0.01, 0.002])
    ratio = normalised_energy_factor(x, 0.55)
    e = 4000.0
    # the normalised energy over E50_ref equals the impact energy over the particle's E50
    assert np.allclose(e * ratio / 3000.0, e / median_strength_j_kg(x, 3.0, 0.55))


@pytest.mark.parametrize(("changes", "field"), [
    ({"selection": "weibull"}, "selection"),
    ({"selection": "lognormal", "strength_sd": 0.0}, "strength_sd"),
    ({"selection": "lognormal", "e50_kj_kg": -1.0}, "e50_kj_kg"),
    ({"selection": "lognormal", "strength_size_exp": float("nan")}, "strength_size_exp"),
    ({"selection": "lognormal", "convention": "si-vtip2"}, "convention"),
])
def test_rock_refuses_a_bad_strength(changes, field):
    with pytest.raises(InputError) as info:
        RockParameters(1.0, 10.0, 0.9, **changes)
    assert info.value.field == field


def test_rock_reads_the_model_name_in_any_case():
    rock = RockParameters(1.0, 10.0, 0.9, selection=" LogNormal ", e50_kj_kg=4.0)
    assert rock.selection == "lognormal" and rock.as_dict()["e50_kj_kg"] == 4.0
