"""The standard normal CDF in numpy alone (the log-normal strength's selection).

``Phi(z) = 1 - Phi(-z)`` and, for ``z <= 0`` with ``u = -z / sqrt(2)``,
``Phi(z) = erfc(u) / 2 = exp(-u^2) erfcx(u) / 2``. The scaled complementary error function
``erfcx`` is smooth and slowly varying on ``u >= 0``; in the variable
``t = (u - K) / (u + K)`` (:data:`MAP_SCALE` ``K``) it is interpolated by a Chebyshev
series of degree :data:`DEGREE` on ``0 <= u <=`` :data:`U_MAX`, whose coefficients are
computed once from :func:`math.erfc` at the Chebyshev nodes (and evaluated as the
polynomial they sum to, by Horner's scheme: two array operations per degree). Beyond :data:`U_MAX`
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


@lru_cache(maxsize=1)
def _power_coefficients() -> tuple[float, ...]:
    """:func:`_coefficients` as a polynomial in ``s`` (constant term first): the
    Chebyshev polynomials expanded by ``T_k+1 = 2 s T_k - T_k-1``. Every coefficient is
    below 1 in magnitude, so Horner's scheme loses nothing to cancellation.

    >>> max(abs(a) for a in _power_coefficients()) < 1.0
    True
    """
    cheb = _coefficients()
    rows = [[1.0], [0.0, 1.0]]
    while len(rows) < len(cheb):
        up = [0.0] + [2.0 * a for a in rows[-1]]
        down = rows[-2] + [0.0] * (len(up) - len(rows[-2]))
        rows.append([a - b for a, b in zip(up, down, strict=True)])
    power = [0.0] * len(cheb)
    for ck, row in zip(cheb, rows, strict=True):
        for i, a in enumerate(row):
            power[i] += ck * a
    return tuple(power)


def _erfcx(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``erfcx(u)`` for ``0 <= u <= U_MAX`` (Horner's scheme in ``s``); finite beyond,
    NaN at ``u = inf``."""
    with np.errstate(invalid="ignore"):
        s = u / (u + MAP_SCALE)  # (t + 1) / 2
    s *= 4.0 / (_T_MAX + 1.0)
    s -= 1.0
    power = _power_coefficients()
    acc = np.full_like(s, power[-1])
    for a in power[-2::-1]:
        acc *= s
        acc += a
    return acc


def normal_cdf(z: ArrayLike) -> NDArray[np.float64]:
    """``Phi(z)``, the standard normal CDF, element-wise (``-inf`` gives 0, ``inf`` 1).

    >>> float(normal_cdf(-8.0)) < 1e-15, float(normal_cdf(0.5) + normal_cdf(-0.5))
    (True, 1.0)
    """
    x = np.array(z, dtype=float, ndmin=1)
    u = np.abs(x)
    u *= 1.0 / math.sqrt(2.0)
    tail = _erfcx(u)  # Phi(-|z|) = exp(-u^2) erfcx(u) / 2, in place
    g = np.square(u)
    np.negative(g, out=g)
    np.exp(g, out=g)
    tail *= g
    tail *= 0.5
    tail[u > U_MAX] = 0.0
    out = 1.0 - tail
    np.copyto(out, tail, where=x < 0.0)
    return out.reshape(np.shape(z))
