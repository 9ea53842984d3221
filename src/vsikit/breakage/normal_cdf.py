"""The standard normal CDF in numpy alone (the log-normal strength's selection).

``Phi(z) = 1 - Phi(-z)`` and, for ``z <= 0`` with ``u = -z / sqrt(2)``,
``Phi(z) = erfc(u) / 2 = exp(-u^2) erfcx(u) / 2``. The scaled complementary error function
``erfcx`` is smooth and slowly varying on ``u >= 0``; in the variable
``t = (u - K) / (u + K)`` (:data:`MAP_SCALE` ``K``) it is interpolated by a Chebyshev
series of degree :data:`DEGREE` on ``0 <= u <=`` :data:`U_MAX`, whose coefficients are
computed once from :func:`math.erfc` at the Chebyshev nodes. Beyond :data:`U_MAX`
(``|z| > 8.5``) ``Phi`` is taken as 0 or 1 (off by less than ``erfc(6) / 2`` = 1e-17).
Absolute error below 1e-14 everywhere (``tests/breakage/test_normal_cdf.py`` checks it
against scipy's ``ndtr``): this replaces ``scipy.special.ndtr``, whose import costs
more than a calibration's VSI-model evaluations.

>>> normal_cdf(np.array([-1.0, 0.0, 1.959963984540054])).round(6).tolist()
[0.158655, 0.5, 0.975]
>>> normal_cdf(np.array([-np.inf, np.inf])).tolist()
[0.0, 1.0]
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: ``K`` of the map ``t = (u - K) / (u + K)`` from ``u >= 0`` to ``t >= -1``.
MAP_SCALE = 2.0
#: ``u`` beyond which ``erfc(u)`` (< 2.2e-17) is taken as 0.
U_MAX = 6.0
#: Degree of the Chebyshev series of ``erfcx`` in ``t``.
DEGREE = 17
_T_MAX = (U_MAX - MAP_SCALE) / (U_MAX + MAP_SCALE)


@lru_cache(maxsize=1)
def _coefficients() -> tuple[float, ...]:
    """Chebyshev coefficients of ``erfcx`` in ``s``, ``t = (s + 1) (T_MAX + 1) / 2 - 1``:
    the interpolant at the ``DEGREE + 1`` Chebyshev nodes of the first kind."""
    n = DEGREE + 1
    theta = [math.pi * (j + 0.5) / n for j in range(n)]
    values = []
    for th in theta:
        t = (math.cos(th) + 1.0) * (_T_MAX + 1.0) / 2.0 - 1.0
        u = MAP_SCALE * (1.0 + t) / (1.0 - t)
        values.append(math.erfc(u) * math.exp(u * u))
    coef = [2.0 / n * sum(f * math.cos(k * th) for f, th in zip(values, theta, strict=True))
            for k in range(n)]
    coef[0] /= 2.0
    return tuple(coef)


def _erfcx(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``erfcx(u)`` for ``0 <= u <= U_MAX`` (Clenshaw's recurrence); finite beyond."""
    with np.errstate(invalid="ignore"):
        t = (u - MAP_SCALE) / (u + MAP_SCALE)
    s2 = 2.0 * ((t + 1.0) * (2.0 / (_T_MAX + 1.0)) - 1.0)
    c = _coefficients()
    b1 = np.zeros_like(u)
    b2 = np.zeros_like(u)
    for ck in c[:0:-1]:
        b0 = s2 * b1
        b0 -= b2
        b0 += ck
        b1, b2 = b0, b1
    return np.asarray(0.5 * s2 * b1 - b2 + c[0])


def normal_cdf(z: ArrayLike) -> NDArray[np.float64]:
    """``Phi(z)``, the standard normal CDF, element-wise (``-inf`` gives 0, ``inf`` 1).

    >>> float(normal_cdf(-8.0)) < 1e-15, float(normal_cdf(0.5) + normal_cdf(-0.5))
    (True, 1.0)
    """
    x = np.asarray(z, dtype=float)
    u = np.abs(x) * (1.0 / math.sqrt(2.0))
    tail = 0.5 * np.exp(-u * u) * _erfcx(u)  # Phi(-|z|)
    tail = np.where(u > U_MAX, 0.0, tail)
    return np.asarray(np.where(x < 0.0, tail, 1.0 - tail))
