"""Seeded recovery with the calibrator's default model (log-normal strength, VSI progeny).

A known log-normal granite (``E50_ref`` 3.0 kJ/kg, ``sigma`` 0.5, ``phi`` 0.8) with
vsikit's default t-family progeny per impact and surface breakage makes 69 / 79 m/s cuts
on the 0/16 example feed, sampled like real sieving (1 %-point, relative at the fine end),
20 seeded draws; ``Calibrator()`` fits them with Table 3's granite prior. Every parameter
labelled ``cuts`` in at least five draws holds the truth inside its 90 % interval in at
least 80 % of them (issue 19), the fit's own factor-2 check having labelled ``prior``
every parameter whose doubling leaves the fit within the noise.
"""

from __future__ import annotations

import pytest
from test_recovery_lognormal import coverage_of_cuts_labels

from vsikit.breakage import RockParameters
from vsikit.breakage.params import VSI_DEFAULTS
from vsikit.calibration.parameters import VSI_NAMES

STRENGTH = {"e50_kj_kg": 3.0, "strength_sd": 0.5, "strength_size_exp": 0.8}
TRUE = RockParameters(0.0, 0.0, 0.0, selection="lognormal", progeny="t10", **STRENGTH,
                      **{k: VSI_DEFAULTS[k] for k in VSI_NAMES})  # type: ignore[arg-type]
TRUE_VALUES = {**STRENGTH, **{k: float(getattr(TRUE, k)) for k in VSI_NAMES}}


def test_the_truth_carries_the_default_progeny() -> None:
    assert all(TRUE_VALUES[k] == pytest.approx(float(VSI_DEFAULTS[k])) for k in VSI_NAMES
               if k in VSI_DEFAULTS)
    assert TRUE.surface_model.active


@pytest.mark.slow
def test_default_model_parameters_labelled_cuts_cover_the_truth() -> None:
    coverage = coverage_of_cuts_labels(TRUE, TRUE_VALUES)  # Calibrator()'s own models
    assert coverage, "no parameter labelled cuts in 20 draws"
    assert all(share >= 0.8 for share, n in coverage.values() if n >= 5), coverage
