"""Can the log-normal strength represent a VSI that is not vsikit's, on two feeds at once?

:mod:`independent_pbm` (log-normal strength with its own energy spread, Rosin-Rammler
progeny, abrasion) makes noise-free belt cuts at 69 and 79 m/s on the 0/16 example feed
and on a finer 0/8 feed. vsikit's model with ``selection="lognormal"`` (the t-family at
the size-normalised energy, surface breakage) is fitted to all four cuts by least squares
on every sieve (%-points) and on the log of the three finest sieves' passing, and then
predicts 65, 74 and 85 m/s on both feeds within issue 19's transfer targets. Thesis Eq. 1
fitted the same way misses P20 by 15 - 34 % and P50 by up to 26 % (docs/model.md,
"Log-normal strength per size").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from independent_pbm import SIEVES_MM, product_passing
from scipy.optimize import least_squares

from vsikit.breakage.params import VSI_DEFAULTS, RockParameters
from vsikit.psd import PSD
from vsikit.vsi import VSICrusher

REPO = Path(__file__).resolve().parents[2]
FEED_A = np.interp(SIEVES_MM, *np.loadtxt(REPO / "examples" / "feeds" / "feed_0_16.csv",
                                          delimiter=",", skiprows=1).T)
FEED_B = np.array([1.2, 2.2, 3.8, 6.5, 11, 20, 42, 62, 92, 100, 100, 100.0])
NAMES = ("e50_kj_kg", "strength_sd", "strength_size_exp", "t10_max", "t10_rate_t_kwh",
         "fine_slope", "surface_rate_kg_kj")
LOG = {"e50_kj_kg", "t10_rate_t_kwh", "surface_rate_kg_kj"}
START = {"e50_kj_kg": 3.0, "strength_sd": 0.5, "strength_size_exp": 0.5, "t10_max": 0.3,
         "t10_rate_t_kwh": 1.0, "fine_slope": 0.6, "surface_rate_kg_kj": 0.01}
BOUNDS = {"e50_kj_kg": (0.2, 50.0), "strength_sd": (0.05, 2.0),
          "strength_size_exp": (-0.5, 1.5), "t10_max": (0.05, 0.95),
          "t10_rate_t_kwh": (0.05, 20.0), "fine_slope": (0.1, 2.0),
          "surface_rate_kg_kj": (1e-4, 0.5)}


def _z(values):
    return np.array([np.log(values[n]) if n in LOG else values[n] for n in NAMES])


def _rock(z):
    v = {n: float(np.exp(zi)) if n in LOG else float(zi) for n, zi in zip(NAMES, z,
                                                                             strict=True)}
    return RockParameters(0.0, 0.0, 0.0, **{**VSI_DEFAULTS, **v, "selection": "lognormal"})


def _product(z, feed_pct, v):
    return VSICrusher(0.255, v, _rock(z)).product(PSD.from_passing(SIEVES_MM, feed_pct))


def _true(feed_pct, v):
    return PSD.from_passing(SIEVES_MM, 100 * product_passing(SIEVES_MM, feed_pct / 100, v))


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_lognormal_strength_fits_two_feeds_and_predicts_other_speeds():
    cuts = [(f, v, np.array([_true(f, v).percent_below(s) for s in SIEVES_MM]))
            for f in (FEED_A, FEED_B) for v in (69.0, 79.0)]

    def residuals(z):
        out = []
        for f, v, meas in cuts:
            p = _product(z, f, v)
            sim = np.array([p.percent_below(s) for s in SIEVES_MM])
            inside = (meas > 0) & (meas < 99.95)
            out += [(sim - meas)[inside], 30.0 * np.log(sim[:3] / meas[:3])]
        return np.concatenate(out)

    lo, hi = _z({n: b[0] for n, b in BOUNDS.items()}), _z({n: b[1] for n, b in BOUNDS.items()})
    fit = least_squares(residuals, _z(START), bounds=(lo, hi), x_scale="jac")
    errors = {}
    for name, f in (("0/16", FEED_A), ("0/8", FEED_B)):
        for v in (65.0, 74.0, 85.0):
            p, t = _product(fit.x, f, v), _true(f, v)
            errors[name, v] = (p.filler_pct - t.filler_pct,
                               *(100 * (p.pxx_mm(x) / t.pxx_mm(x) - 1) for x in (20, 50, 80)))
    print({k: tuple(round(e, 2) for e in es) for k, es in errors.items()},
          "phi", round(_rock(fit.x).strength_size_exp, 3))
    for fines, p20, p50, p80 in errors.values():
        assert abs(fines) < 1.0 and abs(p20) < 12.0 and abs(p50) < 8.0 and abs(p80) < 8.0
    # the size exponent the two feeds fix is near the generator's 0.55
    assert 0.35 < _rock(fit.x).strength_size_exp < 0.75
