"""Bounded local least squares on a batched residual function.

Every local search of the calibrator (the multistart's runs, the refinement, the doubling
check's refits) minimises ``r(z) @ r(z)`` over a box, with residuals that can be
evaluated for many vectors at once (``residuals_many``: ``(k, d)`` to ``(k, n_rows)``,
:mod:`vsikit.calibration.batched`). :func:`local_fit` is a Gauss-Newton method built on
that: at each iteration one call evaluates the ``2 d`` vectors of a central-difference
Jacobian, and one call evaluates a set of trial steps (multiples of the Gauss-Newton
step and Marquardt-damped steps), of which the best is kept. So an iteration costs two
model calls whatever ``d`` is, and a poor step length or damping costs no extra
iteration. It needs numpy only. Nothing here knows which parameters are fitted.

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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Residuals of many vectors: ``(k, d)`` to ``(k, n_rows)``.
ManyResiduals = Callable[[NDArray[np.float64]], NDArray[np.float64]]

#: Relative steps of the central-difference Jacobians, coarse first (see :func:`local_fit`).
JACOBIAN_STEPS = (1e-3, 1e-4, 1e-5, 1e-6)
#: Multiples of the Gauss-Newton step tried at each iteration.
GN_MULTIPLES = (2.0, 1.0, 0.5, 0.25)
#: Marquardt dampings (times each parameter's own curvature) tried at each iteration.
DAMPINGS = (1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0)


def central_jacobian(many: ManyResiduals, z: NDArray[np.float64],
                     bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
                     rel_step: float) -> NDArray[np.float64]:
    """Central-difference Jacobian ``(n_rows, d)`` at ``z`` with steps
    ``rel_step max(1, |z|)`` (one-sided at a bound): its ``2 d`` vectors in one call."""
    lo, hi = bounds
    d = z.size
    h = rel_step * np.maximum(1.0, np.abs(z))
    idx = np.arange(d)
    up = np.repeat(z[None, :], d, axis=0)
    down = up.copy()
    up[idx, idx] = np.minimum(z + h, hi)
    down[idx, idx] = np.maximum(z - h, lo)
    res = many(np.vstack([up, down]))
    return np.asarray((res[:d] - res[d:]).T / (up[idx, idx] - down[idx, idx])[None, :])


@dataclass
class LocalFit:
    """The end of a :func:`local_fit`: ``x``, residuals ``fun`` there, ``cost`` =
    ``0.5 fun @ fun`` (as scipy reports it), whether it converged within its iterations,
    and how many iterations (two batched model calls each) it took."""

    x: NDArray[np.float64]
    fun: NDArray[np.float64]
    cost: float
    success: bool
    n_iterations: int


def _trial_steps(jac: NDArray[np.float64], r: NDArray[np.float64],
                 free: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Steps ``(n_trials, d)``: multiples of the Gauss-Newton step and Marquardt-damped ones
    (each parameter damped by its own curvature), zero on the parameters held at a bound."""
    d = jac.shape[1]
    out = np.zeros((len(GN_MULTIPLES) + len(DAMPINGS), d))
    jf = jac[:, free]
    if jf.shape[1] == 0:
        return out
    a = jf.T @ jf
    g = jf.T @ r
    curv = np.maximum(np.diag(a), 1e-12 * max(float(np.max(np.diag(a))), 1e-300))
    mats = np.array([a + 1e-12 * np.diag(curv)] + [a + mu * np.diag(curv) for mu in DAMPINGS])
    with np.errstate(all="ignore"):
        steps = -np.linalg.solve(mats, np.broadcast_to(g, (len(mats), g.size))[..., None])[..., 0]
    gn = steps[0]
    full = np.vstack([m * gn for m in GN_MULTIPLES] + [steps[1:]])
    out[:, free] = np.where(np.isfinite(full), full, 0.0)
    return out


def latin_hypercube(n: int, bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
                    seed: int) -> NDArray[np.float64]:
    """``n`` points of a random Latin hypercube in the box ``bounds`` ``(n, d)``: on every
    axis each of ``n`` equal strata holds one point, at a uniform position inside it
    (the multistart's candidates; the same ``seed`` gives the same points).

    >>> pts = latin_hypercube(4, (np.zeros(2), np.array([1.0, 8.0])), seed=0)
    >>> np.sort(np.floor(pts * np.array([4.0, 0.5])), axis=0).tolist()
    [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]
    """
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    rng = np.random.default_rng(seed)
    d = lo.size
    strata = np.argsort(rng.random((n, d)), axis=0)  # a random permutation per axis
    unit = (strata + rng.random((n, d))) / n
    return np.asarray(lo + unit * (hi - lo))


def local_fit(many: ManyResiduals, z0: NDArray[np.float64],
              bounds: tuple[NDArray[np.float64], NDArray[np.float64]], *,
              max_iterations: int = 50, tol: float = 1e-8,
              steps: tuple[float, ...] = JACOBIAN_STEPS) -> LocalFit:
    """Bounded least squares of the residuals ``many`` from ``z0``: Gauss-Newton steps on
    central-difference Jacobians, each iteration trying several step lengths and
    Marquardt dampings in one batched call and keeping the best point.

    The model's selection is piecewise in the parameters (a class's threshold passing one
    of the equally likely energies), so the objective has small kinks: a Jacobian over a
    tiny step describes one piece and a trust region shrinks to crawl along a valley of
    them. The Jacobian's step therefore starts coarse (``JACOBIAN_STEPS[0]`` of each
    value, seeing across the kinks) and becomes finer whenever an iteration improves the
    objective by less than ``tol`` (relative); the fit ends after the finest of ``steps``,
    or after ``max_iterations``. Steps are projected onto the bounds, and a parameter at a bound
    that the gradient pushes outwards is held there for the iteration. The objective
    never rises.
    """
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    z = np.clip(np.asarray(z0, dtype=float), lo, hi)
    r = np.asarray(many(z[None, :])[0])
    f = float(r @ r)
    level, it, converged = 0, 0, False
    while it < max_iterations:
        it += 1
        jac = central_jacobian(many, z, (lo, hi), steps[level])
        g = jac.T @ r
        free = ~(((z <= lo) & (g > 0)) | ((z >= hi) & (g < 0)))
        cand = np.clip(z[None, :] + _trial_steps(jac, r, free), lo, hi)
        res = np.asarray(many(cand))
        fs = np.einsum("ij,ij->i", res, res)
        best = int(np.argmin(np.where(np.isfinite(fs), fs, np.inf)))
        gain = f - float(fs[best])
        if gain > 0.0:
            z, r, f = cand[best], res[best], float(fs[best])
        if gain <= tol * max(f, 1e-300):
            level += 1
            if level == len(steps):
                converged = True
                break
    return LocalFit(z, r, 0.5 * f, converged, it)
