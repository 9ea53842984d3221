"""Seeded recovery of the log-normal strength from two-speed cuts.

A known log-normal granite (``E50_ref`` 3.0 kJ/kg, ``sigma`` 0.5, ``phi`` 0.8, the
thesis's cubic progeny) makes 69 / 79 m/s cuts on the 0/16 example feed, sampled like
real sieving (1 %-point, relative at the fine end), 20 seeded draws; the calibrator fits
``selection="lognormal"`` with Table 3's granite prior. Every parameter labelled ``cuts``
holds the truth inside its 90 % interval in at least 80 % of the draws (issue 19).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.calibration import Calibrator, synthetic_cuts
from vsikit.calibration.prior import table3_prior
from vsikit.psd.io import read_psd_csv

STRENGTH = {"e50_kj_kg": 3.0, "strength_sd": 0.5, "strength_size_exp": 0.8}
TRUE = RockParameters(0.0, 0.0, 0.0, selection="lognormal", **STRENGTH)
TRUE_VALUES = {**STRENGTH, "beta2": 1.5, "beta3": -0.9}
FEED = read_psd_csv(Path(__file__).resolve().parents[2] / "examples" / "feeds" /
                    "feed_0_16.csv")


def coverage_of_cuts_labels(true: RockParameters, true_values: dict[str, float],
                            **model: str) -> dict[str, tuple[float, int]]:
    """Per parameter labelled ``cuts`` in any of 20 seeded draws (69 + 79 m/s, sieving
    noise, Table 3's granite prior): the share of those draws whose 90 % interval holds
    the truth, and their number."""
    prior = table3_prior("granite")
    hits: dict[str, list[bool]] = {}
    for seed in range(20):
        cuts = synthetic_cuts(true, FEED, [69.0, 79.0], noise_pct=1.0, feed_noise_pct=0.0,
                              seed=seed, sieving=True)
        res = Calibrator(seed=0, prior=prior, n_candidates=32, n_starts=3, **model
                         ).fit(cuts).result_
        for k, d in res.determination.items():
            if res.sources[k] == "cuts":
                hits.setdefault(k, []).append(d.interval[0] <= true_values[k] <= d.interval[1])
    coverage = {k: (float(np.mean(v)), len(v)) for k, v in hits.items()}
    print("coverage of parameters labelled cuts (share, draws):", coverage)
    return coverage


@pytest.mark.slow
def test_lognormal_parameters_labelled_cuts_cover_the_truth() -> None:
    coverage = coverage_of_cuts_labels(TRUE, TRUE_VALUES, appearance="cubic",
                                       selection="lognormal")
    assert "e50_kj_kg" in coverage, coverage
    assert all(share >= 0.8 for share, n in coverage.values() if n >= 5), coverage
