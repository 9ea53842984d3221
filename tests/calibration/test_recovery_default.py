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

from pathlib import Path

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.breakage.params import VSI_DEFAULTS
from vsikit.calibration import Calibrator, synthetic_cuts
from vsikit.calibration.parameters import VSI_NAMES
from vsikit.calibration.prior import table3_prior
from vsikit.psd.io import read_psd_csv

STRENGTH = {"e50_kj_kg": 3.0, "strength_sd": 0.5, "strength_size_exp": 0.8}
TRUE = RockParameters(0.0, 0.0, 0.0, selection="lognormal", progeny="t10", **STRENGTH,
                      **{k: VSI_DEFAULTS[k] for k in VSI_NAMES})  # type: ignore[arg-type]
TRUE_VALUES = {**STRENGTH, **{k: float(getattr(TRUE, k)) for k in VSI_NAMES}}
FEED = read_psd_csv(Path(__file__).resolve().parents[2] / "examples" / "feeds" /
                    "feed_0_16.csv")


def test_the_truth_carries_the_default_progeny() -> None:
    assert all(TRUE_VALUES[k] == pytest.approx(float(VSI_DEFAULTS[k])) for k in VSI_NAMES
               if k in VSI_DEFAULTS)
    assert TRUE.surface_model.active


@pytest.mark.slow
def test_default_model_parameters_labelled_cuts_cover_the_truth() -> None:
    prior = table3_prior("granite")
    hits: dict[str, list[bool]] = {}
    for seed in range(20):
        cuts = synthetic_cuts(TRUE, FEED, [69.0, 79.0], noise_pct=1.0, feed_noise_pct=0.0,
                              seed=seed, sieving=True)
        res = Calibrator(seed=0, prior=prior, n_candidates=32, n_starts=3).fit(cuts).result_
        for k, d in res.determination.items():
            if res.sources[k] == "cuts":
                hits.setdefault(k, []).append(d.interval[0] <= TRUE_VALUES[k] <= d.interval[1])
    coverage = {k: (float(np.mean(v)), len(v)) for k, v in hits.items()}
    print("coverage of parameters labelled cuts (share, draws):", coverage)
    assert coverage, "no parameter labelled cuts in 20 draws"
    assert all(share >= 0.8 for share, n in coverage.values() if n >= 5), coverage
