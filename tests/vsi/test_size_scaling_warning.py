"""The warning for a feed much finer than a calibrated rock's: its size scaling is a prior's
or extrapolated (measured: a 0/16 fit predicting a 0/8 feed missed P20 by +35 to +96 %)."""

from __future__ import annotations

import pytest

from vsikit.breakage.params import thesis_table3
from vsikit.materials.models import ModelledRock
from vsikit.psd import GatesGaudinSchuhmann
from vsikit.vsi import VSICrusher
from vsikit.vsi.diagnostics import model_warnings, size_scaling_warning

FINE = GatesGaudinSchuhmann(8.0, 0.8).to_psd()
COARSE = GatesGaudinSchuhmann(16.0, 0.8).to_psd()


def _rock(label: str) -> ModelledRock:
    return ModelledRock(0.0, 0.0, 0.0, selection="lognormal", e50_kj_kg=3.0, strength_sd=0.6,
                        strength_size_exp=0.9, progeny="t10", top_size_mm=16.0,
                        name="Granite, site", param_sources=(("strength_size_exp", label),))


@pytest.mark.parametrize(("label", "code"), [("prior", "size-scaling-from-prior"),
                                             ("held", "size-scaling-from-prior"),
                                             ("cuts", "size-scaling-extrapolated")])
def test_a_much_finer_feed_is_warned_about(label: str, code: str) -> None:
    w = size_scaling_warning(FINE, _rock(label))
    assert w is not None and w.code == code
    assert w.details["parameter"] == "strength_size_exp"
    assert w.details["feed_P98_mm"] * 1.25 < w.details["calibrated_top_size_mm"] == 16.0
    assert "Granite, site" in w.message and "16 mm" in w.message
    codes = [m.code for m in model_warnings(VSICrusher(0.255, 74.0, _rock(label)), FINE)]
    assert code in codes  # what predict, plant runs and the optimiser print


def test_the_calibration_feed_and_published_rows_are_not_warned_about() -> None:
    assert size_scaling_warning(COARSE, _rock("prior")) is None
    row = next(r.params for r in thesis_table3() if r.site == "Källered")
    assert size_scaling_warning(FINE, row) is None  # no labels: nothing to say
    eq1 = ModelledRock(1.0, 20.0, 0.9, top_size_mm=16.0, param_sources=(("alpha", "prior"),))
    w = size_scaling_warning(FINE, eq1)
    assert w is not None and w.details["parameter"] == "alpha"
