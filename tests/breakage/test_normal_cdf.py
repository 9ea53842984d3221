"""The numpy normal CDF gives scipy's ndtr to 1e-14 everywhere, tails and infinities too."""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from vsikit.breakage.normal_cdf import normal_cdf
from vsikit.breakage.strength import lognormal_selection


def test_normal_cdf_is_scipys_ndtr() -> None:
    z = np.concatenate([np.linspace(-40.0, 40.0, 400001),
                        np.random.default_rng(0).normal(0.0, 3.0, 10000)])
    assert np.max(np.abs(normal_cdf(z) - ndtr(z))) < 1e-14
    tails = normal_cdf(np.array([-np.inf, -9.0, 9.0, np.inf]))
    assert tails[0] == 0.0 and tails[-1] == 1.0
    assert 0.0 <= tails[1] < 1e-18 and 1.0 - 1e-15 < tails[2] <= 1.0
    assert np.isnan(normal_cdf(np.array([np.nan]))[0])


def test_normal_cdf_is_monotone_and_symmetric() -> None:
    z = np.linspace(0.0, 10.0, 100001)
    p = normal_cdf(np.concatenate([-z[::-1], z]))
    assert np.all(np.diff(p) >= 0.0)
    assert np.max(np.abs(normal_cdf(z) + normal_cdf(-z) - 1.0)) < 1e-14


def test_lognormal_selection_needs_no_scipy() -> None:
    e = np.array([[0.0, 1500.0, 3000.0, 6000.0]])
    s = lognormal_selection([0.01], e, 3.0, 0.5, 0.5)
    expected = ndtr(np.log(np.array([1500.0, 3000.0, 6000.0]) / 3000.0) / 0.5)
    assert s[0, 0] == 0.0
    assert np.max(np.abs(s[0, 1:] - expected)) < 1e-14
