"""The calibrator's global search: Latin-hypercube candidates, short local runs from the
best of them, the two best run to convergence (or differential evolution first).

Every candidate's objective is one batched evaluation (:mod:`vsikit.calibration.batched`);
the local runs are :func:`~vsikit.calibration.local_fit.local_fits`, every start's in
lockstep (two model calls per iteration for all of them). The short runs use the coarse
Jacobian step alone (``JACOBIAN_STEPS[0]``): they only rank the basins, and the two best
are then run through every step to a tolerance of 1e-9 (the better one wins; the
earlier on a tie). Deterministic for
a given seed; nothing here knows which parameters are fitted.

Examples
--------
>>> import numpy as np
>>> class Bowl:  # a stand-in for a Posterior: residuals z - 0.3 in the unit box
...     class space:
...         z_bounds = (np.zeros(2), np.ones(2))
...         @staticmethod
...         def start_z():
...             return np.full(2, 0.9)
...     residuals_many = staticmethod(lambda zs: zs - 0.3)
>>> z, n, ok = multistart(Bowl, n_starts=2, n_candidates=8, seed=0)
>>> [round(float(v), 6) for v in z], n, ok
([0.3, 0.3], 2, True)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.calibration.local_fit import JACOBIAN_STEPS, LocalFit, latin_hypercube, local_fits

#: A local run: ``(prob, z0, max_iterations, tol, steps)`` to its end.
Local = Callable[..., LocalFit]


def multistart(prob: Any, *, n_starts: int, n_candidates: int,
               seed: int) -> tuple[NDArray[np.float64], int, bool]:
    """The best end of the multistart search of ``prob`` (its ``residuals_many`` and
    ``space``): the point, the number of starts and whether its last run converged."""
    lo, hi = prob.space.z_bounds
    cand = np.vstack([prob.space.start_z()[None, :],
                      latin_hypercube(n_candidates, (lo, hi), seed)])
    res = prob.residuals_many(cand)  # every candidate in one batched evaluation
    scores = np.einsum("ij,ij->i", res, res)
    order = np.argsort(scores, kind="stable")[:n_starts]
    many, box = prob.residuals_many, (lo, hi)
    lean = not getattr(getattr(prob, "prob", prob), "batchable", True)
    short = sorted(local_fits(many, cand[order], box, max_iterations=15 if lean else 10,
                              tol=1e-4, steps=JACOBIAN_STEPS[:1], lean=lean),
                   key=lambda r: float(r.cost))
    ends = local_fits(many, np.array([r.x for r in short[:2]]), box, max_iterations=50,
                      tol=1e-9, lean=lean)
    best = ends[0] if len(ends) == 1 or ends[0].cost <= ends[1].cost + 1e-12 else ends[1]
    return np.asarray(best.x), len(order), bool(best.success)


def de_search(prob: Any, local: Local, seed: int) -> tuple[NDArray[np.float64], int, bool]:
    """Differential evolution over the box (scipy, imported only here), then a local run."""
    from scipy.optimize import differential_evolution

    lo, hi = prob.space.z_bounds
    de = differential_evolution(prob.objective, list(zip(lo, hi, strict=True)), seed=seed,
                                polish=False, tol=1e-6, maxiter=150)
    res = local(prob, np.asarray(de.x))
    return np.asarray(res.x), 1, bool(res.success)
