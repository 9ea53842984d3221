"""The covariance a fit's prediction bands draw from: the Laplace one, checked and corrected.

The Laplace approximation (:func:`~vsikit.calibration.diagnose.laplace_covariance`) takes
the posterior as Gaussian around the MAP point with the curvature of a linearised model.
Where the objective's valley bends (the t-family's ``t10_max`` and ``t10_rate_t_kwh``
trade along a curve: at low impact energies only their product counts), draws from that
Gaussian leave the valley: on a synthetic site fitted with the VSI model the draws raised
the objective by a median of 19.7 residual variances where a Gaussian posterior of seven
parameters gives about 6.3, and the prediction bands came out lopsided (a 90 % P50 band of
-1 to +33 % around the fit at a training speed; docs/model.md, "Prediction bands").

:func:`band_covariance` corrects it by adaptive importance sampling (population Monte
Carlo), with the Laplace Gaussian as the first proposal: each draw is weighted by the true
posterior density (the objective at the draw, prior rows included) over the proposal's,
and each round's weighted second moment about the MAP point estimates the posterior
covariance. The rounds' estimates are pooled, each weighted by its effective sample size,
and the next round draws from the pooled estimate widened by :data:`PROPOSAL_WIDENING`
(heavier tails than the target, as a proposal needs), until the pooled effective sample
size reaches :data:`MIN_EFFECTIVE_DRAWS` (after at least two rounds) or
:data:`MAX_ROUNDS` have run. Draws outside the bounds get no weight (the posterior is
truncated there). If the pool stays below that, the Laplace covariance is kept and a note
says so. The MAP point stays the centre: a band is around the fit's own prediction.

>>> import numpy as np
>>> class Quadratic:  # a posterior that is Gaussian: the correction returns its covariance
...     def residuals_many(self, zs):
...         return zs / np.array([1.0, 0.5])
>>> cov, ess, notes = band_covariance(Quadratic(), np.zeros(2), np.diag([1.0, 0.25]), 1.0,
...                                   (np.full(2, -9.0), np.full(2, 9.0)))
>>> np.round(np.sqrt(np.diag(cov)), 1).tolist(), ess > 100, notes
([1.0, 0.5], True, [])
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Draws per importance-sampling round.
N_BAND_DRAWS = 300
#: Each later round's proposal is the pooled estimate times this factor (heavier tails
#: than the target, as an importance proposal needs).
PROPOSAL_WIDENING = 1.5
#: The pooled effective sample size the correction needs.
MIN_EFFECTIVE_DRAWS = 60.0
#: Rounds at most (each costs :data:`N_BAND_DRAWS` model evaluations, batched).
MAX_ROUNDS = 6


def _round(post: Any, z: NDArray[np.float64], proposal: NDArray[np.float64], s2: float,
           bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
           rng: np.random.Generator) -> tuple[NDArray[np.float64], float]:
    """One importance round: the weighted second moment about ``z`` and the effective
    sample size."""
    zs = rng.multivariate_normal(z, proposal, size=N_BAND_DRAWS, method="eigh")
    inside = np.all((zs >= bounds[0]) & (zs <= bounds[1]), axis=1)
    if not inside.any():
        return proposal, 0.0
    zs = zs[inside]
    r = post.residuals_many(np.vstack([z[None, :], zs]))
    obj = np.sum(r * r, axis=1)
    d = zs - z
    mahal = np.einsum("ij,jk,ik->i", d, np.linalg.pinv(proposal), d)
    logw = -(obj[1:] - obj[0]) / (2.0 * s2) + 0.5 * mahal
    w = np.exp(logw - np.max(logw))
    w /= w.sum()
    return (w[:, None] * d).T @ d, float(1.0 / np.sum(w * w))


def band_covariance(post: Any, z: NDArray[np.float64], cov_z: NDArray[np.float64], s2: float,
                    bounds: tuple[NDArray[np.float64], NDArray[np.float64]], seed: int = 0
                    ) -> tuple[NDArray[np.float64], float, list[str]]:
    """The covariance (fitted space) a fit's bands draw from, the pooled effective sample
    size of the rounds, and notes.

    ``post`` gives ``residuals_many(zs)`` whose sum of squares over ``s2`` (the residual
    variance the Laplace covariance ``cov_z`` was computed with) is minus twice the log
    posterior up to a constant (:class:`~vsikit.calibration.problem.Posterior` with
    ``sigma_pct = sqrt(s2)``); ``z`` is the MAP point, ``bounds`` the fitted space's box.
    """
    z = np.asarray(z, dtype=float)
    cov = np.asarray(cov_z, dtype=float)
    if not (np.all(np.isfinite(cov)) and np.isfinite(s2) and s2 > 0):
        return cov, 0.0, []
    rng = np.random.default_rng(seed)
    proposal = cov
    pooled, total = np.zeros_like(cov), 0.0
    for k in range(MAX_ROUNDS):
        estimate, ess = _round(post, z, proposal, s2, bounds, rng)
        if ess > 1.0:  # a round carried by a single draw says nothing about the spread
            pooled, total = pooled + ess * estimate, total + ess
        if total >= MIN_EFFECTIVE_DRAWS and k >= 1:
            break
        proposal = PROPOSAL_WIDENING * pooled / total if total > 0 else 0.5 * proposal
    if total < MIN_EFFECTIVE_DRAWS:
        return cov, total, [
            f"prediction bands: the Laplace covariance is kept (importance sampling could "
            f"not correct it: {total:.0f} effective of {MAX_ROUNDS * N_BAND_DRAWS} draws)"]
    return pooled / total, total, []
