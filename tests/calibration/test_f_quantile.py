"""The numpy-only F quantile of the fine-row test is scipy's, to 1e-10."""

from __future__ import annotations

import itertools

import pytest
from scipy.stats import f

from vsikit.calibration.f_quantile import f_cdf, f_quantile


@pytest.mark.parametrize(("p", "dfn", "dfd"), list(itertools.product(
    (0.01, 0.5, 0.999, 0.9999), (1, 4, 17, 120, 1000), (1, 10, 26, 300))))
def test_f_quantile_is_scipys(p: float, dfn: int, dfd: int) -> None:
    q = f_quantile(p, dfn, dfd)
    assert q == pytest.approx(float(f.ppf(p, dfn, dfd)), rel=1e-10)
    assert f_cdf(q, dfn, dfd) == pytest.approx(p, rel=1e-10)


def test_f_quantile_refuses_what_has_no_quantile() -> None:
    for args in ((0.0, 3, 4), (1.0, 3, 4), (0.5, 0, 4)):
        with pytest.raises(ValueError):
            f_quantile(*args)
