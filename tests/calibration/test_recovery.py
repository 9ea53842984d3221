"""Parameter recovery and band coverage on synthetic sites of vsikit's own model family.

Three-speed sites (65, 72, 79 m/s) from a known granite (Table 3 Källered), ~0.5 and
~1 %-point sampling noise on the products (the feed is measured exactly: the model's
assumption), 20 seeded draws each. Train on 65 and 79 m/s with the granite prior of
Table 3 **without** the Källered row (the prior never holds the answer); then in >= 80 %
of the draws

* each fitted parameter's reported 90 % interval (``result_.determination``, from the
  Laplace covariance in the fitted space) holds the true value,
* the 90 % prediction band at the held-out 72 m/s holds the noise-free truth's
  P20/P50/P80 (and stays informative: median P50 width below 25 %),
and in >= 70 % of them the 90 % interval of each derived quantity (feed share selected
at the training speeds, energy breaking half of the class seen half broken) holds its
true value (measured 80 - 100 %; these quantities are fixed by the cuts, so their
intervals rest on the local Laplace covariance of a piecewise model and on the MAP's
pull toward a prior centre 1.4 prior SDs from the truth's f_mat: below the nominal 90 %
at 1 %-point noise, see docs/model.md);

and f_mat, which two belt cuts of this feed cannot fix, is reported as coming from the
prior while the derived quantities are reported as coming from the cuts.
"""

from __future__ import annotations

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.calibration import Calibrator, synthetic_cuts
from vsikit.calibration.identify import breakage_quantities
from vsikit.calibration.prior import table3_prior
from vsikit.psd import GatesGaudinSchuhmann
from vsikit.vsi import VSICrusher

TRUE = RockParameters(1.36, 15.45, 0.85)  # Table 3 Granite, Källered (16 mm)
TRUE_VALUES = {"f_mat": 1.36, "e0_min": 15.45, "alpha": 0.85, "beta2": 1.5, "beta3": -0.9}
FEED = GatesGaudinSchuhmann(16.0, 1.0).to_psd()
SPEEDS = (65.0, 72.0, 79.0)
RADIUS = 0.255


@pytest.mark.parametrize("noise_pct", [0.5, 1.0])
def test_intervals_and_bands_cover_the_truth(noise_pct: float) -> None:
    prior = table3_prior("granite", exclude=("Granite, Källered (16 mm)",))
    truth = VSICrusher(RADIUS, SPEEDS[1], TRUE).product(FEED)
    inside, covered, widths, derived_in, sources, derived_sources = [], [], [], [], [], []
    for seed in range(20):
        cuts = synthetic_cuts(TRUE, FEED, SPEEDS, noise_pct=noise_pct, feed_noise_pct=0.0,
                              seed=seed)
        train = [cuts[0], cuts[2]]
        cal = Calibrator(appearance="cubic", selection="eq1", seed=0, prior=prior,
                         n_candidates=32, n_starts=3).fit(train)
        res = cal.result_
        inside.append([d.interval[0] <= TRUE_VALUES[k] <= d.interval[1]
                       for k, d in res.determination.items()])
        sources.append(res.determination["f_mat"].source)
        band = cal.prediction_bands(cuts[1].feed, [SPEEDS[1]], RADIUS, n_draws=100)[0]
        covered.append([band[f"P{x}_band_mm"][0] <= truth.pxx_mm(x) <= band[f"P{x}_band_mm"][1]
                        for x in (20, 50, 80)])
        lo, hi = band["P50_band_mm"]
        widths.append((hi - lo) / truth.p50_mm)
        prob = cal.problem(train)
        p = len(prob.space.names)
        at_truth = breakage_quantities(prob, prob.space.to_z(TRUE_VALUES), np.zeros((p, p)),
                                       np.full(p, np.nan), reference_z=res.z)
        derived_in.append([q.interval[0] <= t.value <= q.interval[1]
                           for q, t in zip(res.derived, at_truth, strict=True)])
        derived_sources += [q.source for q in res.derived]
    summary = (f"noise {noise_pct}: parameters {np.mean(inside, axis=0)}, bands "
               f"{np.mean(covered, axis=0)}, derived {np.mean(derived_in, axis=0)}, "
               f"P50 width {np.median(widths):.3f}")
    print(summary)
    assert np.all(np.mean(inside, axis=0) >= 0.8), summary
    assert np.all(np.mean(covered, axis=0) >= 0.8), summary
    assert np.all(np.mean(derived_in, axis=0) >= 0.7), summary
    assert np.median(widths) < 0.25, summary  # the band says something: P50 within ~ +/- 12 %
    assert sources.count("prior") >= 16, sources
    assert derived_sources.count("cuts") >= 0.9 * len(derived_sources), derived_sources
