"""Seeded recovery of the parameters a calibration labels as fixed by the cuts.

Two-speed sites (69 / 79 m/s) from a known granite (Table 3 Källered, the thesis's cubic)
on the 0/16 example feed, products sampled like real sieving (1 %-point, relative at the
fine end; :func:`vsikit.calibration.synthetic.sieving_sd_pct`), 20 seeded draws, the
granite prior of Table 3 **without** the Källered row. Every parameter labelled ``cuts``
(posterior/prior SD at most 0.8) holds the truth inside its 90 % interval in at least
80 % of the draws; and no parameter is labelled ``cuts`` whose change by a factor 2 (with
the others refitted) leaves the fit within the noise. "The fit" is the objective's data
rows, the cumulative-passing rows and the fine end's log-ratio rows together (what the
calibration minimises), as an RMS in %-points.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.calibration import Calibrator, synthetic_cuts
from vsikit.calibration.prior import table3_prior
from vsikit.psd.io import read_psd_csv

TRUE = RockParameters(1.36, 15.45, 0.85)  # Table 3 Granite, Källered (16 mm)
TRUE_VALUES = {"f_mat": 1.36, "e0_min": 15.45, "alpha": 0.85, "beta2": 1.5, "beta3": -0.9}
FEED = read_psd_csv(Path(__file__).resolve().parents[2] / "examples" / "feeds" /
                    "feed_0_16.csv")
PRIOR = table3_prior("granite", exclude=("Granite, Källered (16 mm)",))


def _data_rms(res: object) -> float:
    """RMS (%-points) over every data row of the objective (passing and fine rows)."""
    return float(np.sqrt(res.objective / res.n_residuals))  # type: ignore[attr-defined]


def _fit(seed: int, **kw: object) -> Calibrator:
    cuts = synthetic_cuts(TRUE, FEED, [69.0, 79.0], noise_pct=1.0, feed_noise_pct=0.0,
                          seed=seed, sieving=True)
    model = {"appearance": "cubic", "selection": "eq1", **kw}  # the thesis's model
    return Calibrator(seed=0, prior=PRIOR, n_candidates=32, n_starts=3, **model).fit(cuts)


@pytest.mark.slow
def test_parameters_labelled_cuts_cover_the_truth() -> None:
    hits: dict[str, list[bool]] = {}
    for seed in range(20):
        res = _fit(seed).result_
        for k, d in res.determination.items():
            if res.sources[k] == "cuts":
                hits.setdefault(k, []).append(d.interval[0] <= TRUE_VALUES[k] <= d.interval[1])
    coverage = {k: (float(np.mean(v)), len(v)) for k, v in hits.items()}
    print("coverage of parameters labelled cuts (share, draws):", coverage)
    assert {"e0_min", "beta2"} <= set(coverage), coverage
    assert all(share >= 0.8 for share, n in coverage.values() if n >= 5), coverage


@pytest.mark.slow
def test_a_parameter_labelled_cuts_moves_the_fit_when_doubled() -> None:
    cal = _fit(3)
    res = cal.result_
    sd = res.residual_sd_pct
    base = _data_rms(res)
    rows = {}
    for k in res.varied:
        for factor in (2.0, 0.5):
            value = res.values[k] * factor
            lo, hi = cal.space_.bounds[cal.space_.names.index(k)]
            if not lo < value < hi:
                continue
            start = {**res.values, k: value}
            refit = Calibrator(appearance="cubic", selection="eq1", seed=0, prior=PRIOR,
                               n_candidates=16, n_starts=2, start=start,
                               vary=[n for n in res.varied if n != k]).fit(
                synthetic_cuts(TRUE, FEED, [69.0, 79.0], noise_pct=1.0, feed_noise_pct=0.0,
                               seed=3, sieving=True))
            rows[(k, factor)] = _data_rms(refit.result_)
    print("labels", res.sources, "RMS", round(base, 3), "sd", round(sd, 3),
          {k: round(v, 3) for k, v in rows.items()})
    for (k, _f), rms in rows.items():
        # within noise: the refit RMS grows by less than a fifth of the residual SD
        within = rms - base < 0.2 * sd
        assert not (within and res.sources[k] == "cuts"), (k, rms, base, sd)
    assert rows, "no parameter could be doubled inside its bounds"
