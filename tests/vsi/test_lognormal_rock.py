"""A rock that selects by a log-normal strength per size, through the VSI and a plant."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from vsikit.breakage.params import VSI_DEFAULTS, RockParameters
from vsikit.breakage.strength import lognormal_selection
from vsikit.materials import MaterialDatabase, RockRecord
from vsikit.materials.models import model_fields
from vsikit.materials.use import stored_rock
from vsikit.plant.stream import Stream
from vsikit.plant.units.vsi import VSIUnit
from vsikit.psd import RosinRammler, SizeGrid
from vsikit.vsi import VSICrusher

STRENGTH = {"selection": "lognormal", "e50_kj_kg": 3.5, "strength_sd": 0.6,
            "strength_size_exp": 0.5}
ROCK = RockParameters(0.0, 0.0, 0.0, name="log-normal granite",
                      **{**VSI_DEFAULTS, **STRENGTH})  # type: ignore[arg-type]
GRID = SizeGrid.default()
FEED = RosinRammler(6.0, 1.2).to_psd(GRID, mass_flow_tph=100.0)


def test_selection_is_the_expectation_over_the_energy_quantiles():
    vsi = VSICrusher(0.255, 74.0, ROCK)
    e, w = vsi.energy_source.class_energies(GRID, np.array([74.0]), 0.255)
    want = np.sum(w * lognormal_selection(GRID.representative_m[:, None], e, 3.5, 0.6, 0.5),
                  axis=-1)
    assert np.allclose(vsi.selections(GRID, [74.0])[0], want, rtol=0, atol=1e-14)
    # Eq. 1's values are not used: other f_mat, E0_min, alpha give the same product
    other = VSICrusher(0.255, 74.0, ROCK.with_values(f_mat=5.0, e0_min=50.0, alpha=1.2))
    assert np.array_equal(other.product(FEED).fractions, vsi.product(FEED).fractions)


def test_mass_is_conserved_and_the_product_gets_finer_with_speed():
    prods = [VSICrusher(0.255, v, ROCK).product(FEED) for v in (60.0, 70.0, 80.0, 90.0)]
    for p in prods:
        assert p.fractions.sum() == pytest.approx(FEED.fractions.sum(), abs=1e-12)
        assert np.all(p.fractions >= -1e-15)
    p50 = [p.p50_mm for p in prods]
    fines = [p.filler_pct for p in prods]
    assert all(b < 0.97 * a for a, b in itertools.pairwise(p50))
    assert all(b > a for a, b in itertools.pairwise(fines))
    assert p50[0] < 0.97 * FEED.p50_mm


def test_stronger_rock_breaks_less():
    weak = VSICrusher(0.255, 74.0, ROCK.with_values(e50_kj_kg=2.0))
    strong = VSICrusher(0.255, 74.0, ROCK.with_values(e50_kj_kg=6.0))
    f = FEED.fractions / FEED.fractions.sum()
    broken = [float(f @ v.selections(GRID, [74.0])[0][0]) for v in (weak, strong)]
    assert broken[1] < 0.5 * broken[0]
    assert strong.product(FEED).p50_mm > 1.1 * weak.product(FEED).p50_mm


def test_a_stored_rock_predicts_as_it_was_given(db_path):
    with MaterialDatabase.open(db_path) as db:
        db.add(RockRecord(name="Granite, log-normal", rock_type="granite", f_mat=0.0,
                          e0_min=0.0, alpha=0.0, **model_fields(ROCK)))
        assert dict(db.get("Granite, log-normal").strength) == {
            k: STRENGTH[k] for k in ("e50_kj_kg", "strength_sd", "strength_size_exp")}
    rock = stored_rock("Granite, log-normal", db=str(db_path))
    assert rock.selection == "lognormal" and rock.strength_sd == 0.6
    a = VSICrusher(0.255, 74.0, rock).product(FEED)
    b = VSICrusher(0.255, 74.0, ROCK).product(FEED)
    assert np.array_equal(a.fractions, b.fractions)


def test_plant_unit_takes_the_strength_keys():
    unit = VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=74.0, f_mat=0.0,
                   e0_min=0.0, alpha=0.0, **{**VSI_DEFAULTS, **STRENGTH})
    out = unit.run({"feed": Stream.from_psd(FEED)}, GRID).streams["product"]
    want = VSICrusher(0.255, 74.0, ROCK).product(FEED)
    assert np.allclose(out.fractions, want.fractions, rtol=0, atol=1e-12)
    with pytest.raises(Exception, match="strength_sd"):
        VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=74.0, f_mat=0.0,
                e0_min=0.0, alpha=0.0, selection="lognormal", strength_sd=-1.0)

