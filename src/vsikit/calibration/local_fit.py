"""Bounded local least squares on a batched residual function.

Every search of the calibrator (the multistart's local runs, the refinement, the doubling
check's refits) is ``scipy.optimize.least_squares`` (trust-region reflective,
``x_scale="jac"``) on residuals that can be evaluated for many vectors at once
(``residuals_many``: ``(k, d)`` to ``(k, n_rows)``, :mod:`vsikit.calibration.batched`).
The Jacobian is a forward difference with the steps scipy's ``"2-point"`` scheme takes
for a relative step ``diff_step`` (``h = diff_step |z|``, turned back inside the bounds),
but its ``d`` stepped vectors are one batched evaluation, and the point's own residuals
are the ones the search has just computed. The search therefore follows the path it
followed with scipy's own differences, at about two model calls per iteration instead
of ``d + 1``. Nothing here knows which parameters are fitted.

Examples
--------
>>> import numpy as np
>>> many = lambda zs: np.column_stack([zs[:, 0] - 2.0, zs[:, 1] * zs[:, 0] - 2.0])
>>> fit = local_fit(many, np.array([0.5, 0.5]), (np.zeros(2), np.full(2, 5.0)))
>>> [round(float(v), 4) for v in fit.x]
[2.0, 1.0]
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import OptimizeResult, least_squares

#: Residuals of many vectors: ``(k, d)`` to ``(k, n_rows)``.
ManyResiduals = Callable[[NDArray[np.float64]], NDArray[np.float64]]

#: Relative step of the forward differences (as ``least_squares``'s ``diff_step``).
DIFF_STEP = 1e-5


def forward_steps(z: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64],
                  rel_step: float = DIFF_STEP) -> NDArray[np.float64]:
    """The forward-difference steps of scipy's ``"2-point"`` scheme with relative step
    ``rel_step`` at ``z``: ``rel_step sign(z) |z|`` (the default step where that rounds
    to nothing), reversed where it would leave the bounds and the other side has room,
    else the distance to the farther bound.

    >>> forward_steps(np.array([1.0, 0.0, 2.0]), np.zeros(3), np.array([2.0, 1.0, 2.0]))
    array([ 1.00000000e-05,  1.49011612e-08, -2.00000000e-05])
    """
    z = np.asarray(z, dtype=float)
    sign = (z >= 0).astype(float) * 2 - 1
    h = rel_step * sign * np.abs(z)
    tiny = ((z + h) - z) == 0
    h = np.where(tiny, np.sqrt(np.finfo(float).eps) * sign * np.maximum(1.0, np.abs(z)), h)
    lower, upper = z - lo, hi - z
    stepped = z + h
    violated = (stepped < lo) | (stepped > hi)
    fitting = np.abs(h) <= np.maximum(lower, upper)
    h = np.where(violated & fitting, -h, h)
    h = np.where(~fitting & (upper >= lower), upper, h)
    return np.where(~fitting & (upper < lower), -lower, h)


def forward_jacobian(many: ManyResiduals, z: NDArray[np.float64], r0: NDArray[np.float64],
                     bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
                     rel_step: float = DIFF_STEP) -> NDArray[np.float64]:
    """Forward-difference Jacobian ``(n_rows, d)`` at ``z`` (residuals ``r0`` there): the
    ``d`` stepped vectors of :func:`forward_steps` in one call of ``many``."""
    z = np.asarray(z, dtype=float)
    h = forward_steps(z, bounds[0], bounds[1], rel_step)
    stepped = z[None, :] + np.diag(h)
    dz = np.diagonal(stepped) - z  # the step as it is represented
    return np.asarray((many(stepped) - r0[None, :]).T / dz[None, :])


class _Batched:
    """``fun`` and ``jac`` for ``least_squares``; ``jac`` reuses the last point's residuals."""

    def __init__(self, many: ManyResiduals, bounds: tuple[NDArray[np.float64],
                                                           NDArray[np.float64]],
                 rel_step: float) -> None:
        self.many, self.bounds, self.rel_step = many, bounds, rel_step
        self._z: NDArray[np.float64] | None = None
        self._r: NDArray[np.float64] | None = None

    def fun(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        r = np.asarray(self.many(np.asarray(z, dtype=float)[None, :])[0])
        self._z, self._r = np.array(z, dtype=float), r
        return r

    def jac(self, z: NDArray[np.float64], *_args: Any) -> NDArray[np.float64]:
        if self._z is None or self._r is None or not np.array_equal(z, self._z):
            self.fun(z)
        assert self._r is not None
        return forward_jacobian(self.many, z, self._r, self.bounds, self.rel_step)


def local_fit(many: ManyResiduals, z0: NDArray[np.float64],
              bounds: tuple[NDArray[np.float64], NDArray[np.float64]], *,
              max_nfev: int | None = None, tol: float = 1e-8,
              rel_step: float = DIFF_STEP) -> OptimizeResult:
    """``least_squares`` (trf, ``x_scale="jac"``, ``ftol = xtol = gtol = tol``) of the
    residuals ``many`` from ``z0`` (moved just inside ``bounds``), with the batched
    forward-difference Jacobian of :func:`forward_jacobian`."""
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    margin = 1e-9 * (hi - lo)
    start = np.clip(np.asarray(z0, dtype=float), lo + margin, hi - margin)
    b = _Batched(many, (lo, hi), rel_step)
    return least_squares(b.fun, start, jac=b.jac, bounds=(lo, hi), method="trf",
                         x_scale="jac", ftol=tol, xtol=tol, gtol=tol, max_nfev=max_nfev)
