"""Quantiles of the F distribution, in numpy alone (the calibration's fine-row test).

The F distribution with ``(m, n)`` degrees of freedom has the CDF
``P(F <= q) = I_x(m / 2, n / 2)`` with ``x = m q / (m q + n)`` and ``I`` the regularised
incomplete beta function. :func:`regularized_beta` evaluates ``I`` by its continued
fraction (modified Lentz iteration, on the side of ``x`` where it converges fast) and
:func:`f_quantile` inverts the CDF by bisection in ``log q`` to 1e-15. This replaces
``scipy.stats.f.ppf``, whose import (all of ``scipy.stats``) costs more than a whole
calibration; ``tests/calibration/test_f_quantile.py`` checks it against scipy.

>>> round(f_quantile(0.999, 10, 20), 6)
5.075246
>>> round(regularized_beta(0.5, 2.0, 3.0), 6)
0.6875
"""

from __future__ import annotations

import math

#: Iterations of the continued fraction and of the bisection.
_MAX_TERMS = 300
_BISECTIONS = 200


def _beta_fraction(x: float, a: float, b: float) -> float:
    """The continued fraction of ``I_x(a, b)`` (converges for ``x < (a + 1) / (a + b + 2)``)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, _MAX_TERMS + 1):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-16:
            break
    return h


def regularized_beta(x: float, a: float, b: float, one_minus_x: float | None = None) -> float:
    """The regularised incomplete beta function ``I_x(a, b)`` for ``0 <= x <= 1``, ``a, b > 0``
    (``one_minus_x``: ``1 - x`` where it is known more precisely than ``x``)."""
    y = 1.0 - x if one_minus_x is None else one_minus_x
    if x <= 0.0:
        return 0.0
    if y <= 0.0:
        return 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                 + a * math.log(x) + b * math.log(y))
    front = math.exp(log_front)
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(x, a, b) / a
    return 1.0 - front * _beta_fraction(y, b, a) / b


def f_cdf(q: float, dfn: float, dfd: float) -> float:
    """``P(F <= q)`` for the F distribution with ``(dfn, dfd)`` degrees of freedom."""
    if q <= 0.0:
        return 0.0
    total = dfn * q + dfd
    return regularized_beta(dfn * q / total, 0.5 * dfn, 0.5 * dfd, dfd / total)


def f_quantile(p: float, dfn: float, dfd: float) -> float:
    """The ``p`` quantile (``0 < p < 1``) of the F distribution with ``(dfn, dfd)`` degrees of
    freedom (``scipy.stats.f.ppf(p, dfn, dfd)``), by bisection in ``log q``."""
    if not 0.0 < p < 1.0 or dfn <= 0 or dfd <= 0:
        raise ValueError("need 0 < p < 1 and positive degrees of freedom")
    lo, hi = -1.0, 1.0
    while f_cdf(math.exp(lo), dfn, dfd) > p:
        lo *= 2.0
    while f_cdf(math.exp(hi), dfn, dfd) < p:
        hi *= 2.0
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if f_cdf(math.exp(mid), dfn, dfd) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return math.exp(0.5 * (lo + hi))
