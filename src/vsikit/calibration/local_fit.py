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



def _jacobians(many: ManyResiduals, zs: NDArray[np.float64],
               bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
               rel_step: NDArray[np.float64],
               res: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Jacobians ``(k, n_rows, d)`` at the rows of ``zs`` ``(k, d)`` (row ``i`` with relative
    step ``rel_step[i]``): central differences, the ``2 k d`` vectors in one call, or, given
    the residuals ``res`` ``(k, n_rows)`` at ``zs``, forward ones (``k d`` vectors; a step
    that would leave the box goes the other way)."""
    lo, hi = bounds
    k, d = zs.shape
    h = rel_step[:, None] * np.maximum(1.0, np.abs(zs))
    idx = np.arange(d)
    up = np.repeat(zs[:, None, :], d, axis=1)
    if res is not None:
        up[:, idx, idx] = np.where(zs + h <= hi, zs + h, zs - h)
        diff = np.asarray(many(up.reshape(k * d, d))).reshape(k, d, -1) - res[:, None, :]
        return np.swapaxes(diff / (up[:, idx, idx] - zs)[:, :, None], 1, 2)
    down = up.copy()
    up[:, idx, idx] = np.minimum(zs + h, hi)
    down[:, idx, idx] = np.maximum(zs - h, lo)
    res = many(np.concatenate([up.reshape(k * d, d), down.reshape(k * d, d)]))
    diff = (res[:k * d] - res[k * d:]).reshape(k, d, -1)
    return np.swapaxes(diff / (up[:, idx, idx] - down[:, idx, idx])[:, :, None], 1, 2)


def central_jacobian(many: ManyResiduals, z: NDArray[np.float64],
                     bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
                     rel_step: float) -> NDArray[np.float64]:
    """Central-difference Jacobian ``(n_rows, d)`` at ``z`` with steps
    ``rel_step max(1, |z|)`` (one-sided at a bound): its ``2 d`` vectors in one call."""
    z = np.asarray(z, dtype=float)
    return np.asarray(_jacobians(many, z[None, :], bounds, np.array([rel_step]))[0])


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


def _trial_steps(jac: NDArray[np.float64], r: NDArray[np.float64], free: NDArray[np.bool_],
                 multiples: tuple[float, ...] = GN_MULTIPLES,
                 dampings: tuple[float, ...] = DAMPINGS) -> NDArray[np.float64]:
    """Steps ``(k, n_trials, d)`` of ``k`` fits: ``multiples`` of the Gauss-Newton step and
    Marquardt-damped ones (``dampings``, each parameter damped by its own curvature), zero
    on the parameters held at a bound (``free`` False)."""
    k, _n, d = jac.shape
    idx = np.arange(d)
    a = np.einsum("kni,knj->kij", jac, jac)
    a = np.where(free[:, :, None] & free[:, None, :], a, 0.0)
    a[:, idx, idx] = np.where(free, a[:, idx, idx], 1.0)  # a held parameter: step 0
    g = np.where(free, np.einsum("kni,kn->ki", jac, r), 0.0)
    diag = a[:, idx, idx]
    curv = np.maximum(diag, 1e-12 * np.maximum(diag.max(axis=1, keepdims=True), 1e-300))
    mus = np.array((1e-12, *dampings))
    mats = a[:, None] + mus[None, :, None, None] * (curv[:, None, :, None] * np.eye(d))
    with np.errstate(all="ignore"):
        steps = -np.linalg.solve(mats, np.broadcast_to(g[:, None, :, None],
                                                       (k, mus.size, d, 1)))[..., 0]
    gn = steps[:, :1]
    full = np.concatenate([m * gn for m in multiples] + [steps[:, 1:]], axis=1)
    return np.where(np.isfinite(full) & free[:, None, :], full, 0.0)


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


def _trust_region(many: ManyResiduals, z0: NDArray[np.float64],
                  bounds: tuple[NDArray[np.float64], NDArray[np.float64]], max_nfev: int,
                  tol: float) -> LocalFit:
    """scipy's trust-region reflective least squares from ``z0`` (imported only here)."""
    from scipy.optimize import least_squares

    lo, hi = bounds
    margin = 1e-9 * (hi - lo)
    fit = least_squares(lambda z: np.asarray(many(z[None, :])[0]),
                        np.clip(z0, lo + margin, hi - margin), bounds=(lo, hi), method="trf",
                        diff_step=1e-5, x_scale="jac", ftol=tol, xtol=tol, gtol=tol,
                        max_nfev=max_nfev)
    return LocalFit(np.asarray(fit.x), np.asarray(fit.fun), float(fit.cost),
                    bool(fit.success), int(fit.nfev))


def local_fit(many: ManyResiduals, z0: NDArray[np.float64],
              bounds: tuple[NDArray[np.float64], NDArray[np.float64]], *,
              max_iterations: int = 50, tol: float = 1e-8,
              steps: tuple[float, ...] = JACOBIAN_STEPS, cycles: int = 1,
              lean: bool = False) -> LocalFit:
    """Bounded least squares of the residuals ``many`` from ``z0``: :func:`local_fits` of
    one start."""
    z0 = np.asarray(z0, dtype=float)
    return local_fits(many, z0[None, :], bounds, max_iterations=max_iterations, tol=tol,
                      steps=steps, cycles=cycles, lean=lean)[0]


def local_fits(many: ManyResiduals, z0s: NDArray[np.float64],
               bounds: tuple[NDArray[np.float64], NDArray[np.float64]], *,
               max_iterations: int = 50, tol: float = 1e-8,
               steps: tuple[float, ...] = JACOBIAN_STEPS, cycles: int = 1,
               lean: bool = False) -> list[LocalFit]:
    """Bounded least squares of the residuals ``many`` from each row of ``z0s`` ``(k, d)``,
    the ``k`` fits in lockstep: Gauss-Newton steps on central-difference Jacobians, each
    iteration trying several step lengths and Marquardt dampings and keeping the best
    point; one iteration of every running fit is two batched model calls.

    The model's selection is piecewise in the parameters (a class's threshold passing one
    of the equally likely energies), so the objective has small kinks: a Jacobian over a
    tiny step describes one piece and a trust region shrinks to crawl along a valley of
    them. The Jacobian's step therefore starts coarse (``steps[0]`` of each value, seeing
    across the kinks) and becomes finer whenever an iteration improves the objective by
    less than ``tol`` (relative); a fit ends after the finest of ``steps``, or after
    ``max_iterations``. With ``cycles`` above 1 a fit that gained more than ``tol`` over
    its pass through ``steps`` starts again from the coarsest step (at most ``cycles``
    passes): a fine step may have led into a valley the coarse one then crosses. Steps
    are projected onto the bounds, and a parameter at a bound that the gradient pushes
    outwards is held there for the iteration. The objective never rises.

    ``lean`` is for a model whose vectors do not batch (each costs a model call, and this
    method's ``2 d + 10`` vectors an iteration would cost more than they save): each start
    is then scipy's trust-region reflective least squares with its own forward
    differences (``diff_step`` 1e-5, ``x_scale="jac"``, tolerances ``tol``, at most
    ``max_iterations d`` evaluations), as every fit was before the batched model.
    """
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    zs = np.clip(np.atleast_2d(np.asarray(z0s, dtype=float)), lo, hi)
    k, d = zs.shape
    if lean:
        return [_trust_region(many, z, (lo, hi), max_iterations * d, tol) for z in zs]
    res = np.asarray(many(zs))
    fs = np.einsum("ij,ij->i", res, res)
    level = np.zeros(k, dtype=int)
    its = np.zeros(k, dtype=int)
    done = np.zeros(k, dtype=bool)
    rel = np.asarray(steps, dtype=float)
    passes = np.ones(k, dtype=int)
    f_pass = fs.copy()  # the objective at the start of each fit's pass
    while True:
        act = np.flatnonzero(~done & (its < max_iterations))
        if act.size == 0:
            break
        its[act] += 1
        z, r = zs[act], res[act]
        jac = _jacobians(many, z, (lo, hi), rel[level[act]])
        g = np.einsum("kni,kn->ki", jac, r)
        free = ~(((z <= lo) & (g > 0)) | ((z >= hi) & (g < 0)))
        cand = np.clip(z[:, None, :] + _trial_steps(jac, r, free), lo, hi)
        t = cand.shape[1]
        rc = np.asarray(many(cand.reshape(-1, d))).reshape(act.size, t, -1)
        fc = np.einsum("ktn,ktn->kt", rc, rc)
        best = np.argmin(np.where(np.isfinite(fc), fc, np.inf), axis=1)
        rows = np.arange(act.size)
        gain = fs[act] - fc[rows, best]
        up = gain > 0.0
        zs[act[up]] = cand[rows[up], best[up]]
        res[act[up]] = rc[rows[up], best[up]]
        fs[act[up]] = fc[rows[up], best[up]]
        small = act[~(gain > tol * np.maximum(fs[act], 1e-300))]
        level[small] += 1
        end = small[level[small] == rel.size]
        rerun = ((f_pass[end] - fs[end] > tol * np.maximum(fs[end], 1e-300))
                 & (passes[end] < cycles))
        again = end[rerun]
        level[again], passes[again], f_pass[again] = 0, passes[again] + 1, fs[again]
        done[end[~rerun]] = True
    return [LocalFit(zs[i].copy(), res[i].copy(), 0.5 * float(fs[i]), bool(done[i]),
                     int(its[i])) for i in range(k)]
