"""Identifiability checks of a calibration: sensitivity before the fit, flags after it.

Before fitting, :func:`sensitivity_pct` gives the largest change of any passing value
(%-points) for a one-prior-SD step of each parameter; below :data:`MIN_SENSITIVITY_PCT`
the cuts do not determine it. After the fit, :func:`diagnose` flags parameters at a
bound, poorly identified or poorly determined ones (relative standard error in the
fitted space, :attr:`~vsikit.calibration.identify.ParameterDetermination.relative_stderr`,
above :data:`POOR_RELATIVE_STDERR` / :data:`UNDETERMINED_RELATIVE_STDERR`), values that
come from the prior, strong correlations, and feeds whose every class is fully broken or
unbroken.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.calibration.identify import ParameterDetermination
from vsikit.calibration.prior import Prior
from vsikit.calibration.problem import CalibrationProblem

#: Relative standard errors (:attr:`~vsikit.calibration.identify.ParameterDetermination.
#: relative_stderr`: the SD of the logarithm for log-fitted parameters) above this are
#: reported as "poorly identified".
POOR_RELATIVE_STDERR = 0.5
#: Above this relative standard error a parameter is "poorly determined": ``--save`` refuses.
UNDETERMINED_RELATIVE_STDERR = 1.0
#: A parameter whose one-prior-SD step moves no passing by more than this (%-points) is
#: not determined by the cuts (its value comes from the prior).
MIN_SENSITIVITY_PCT = 0.2
#: A fitted value within this share of its bounds' span (in the fitted space) of a bound
#: is at the bound.
AT_BOUND_SHARE = 1e-3


def jacobian(prob: Any, z: NDArray[np.float64]) -> NDArray[np.float64]:
    """Central-difference Jacobian of ``prob.residuals`` at ``z`` (kept inside the bounds),
    its ``2 d`` stepped vectors in one call of ``prob.residuals_many``."""
    lo, hi = prob.space.z_bounds
    z = np.asarray(z, dtype=float)
    d = z.size
    h = 1e-4 * np.maximum(1.0, np.abs(z))
    zp = np.repeat(z[None, :], d, axis=0)
    zm = zp.copy()
    idx = np.arange(d)
    zp[idx, idx] = np.minimum(z + h, hi)
    zm[idx, idx] = np.maximum(z - h, lo)
    res = prob.residuals_many(np.vstack([zp, zm]))  # the 2d stepped vectors at once
    return np.asarray((res[:d] - res[d:]).T / (zp[idx, idx] - zm[idx, idx])[None, :])


def laplace_covariance(jac: NDArray[np.float64], res: NDArray[np.float64], dof: int,
                       precision: NDArray[np.float64] | None, names: tuple[str, ...],
                       messages: list[str]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                     float]:
    """Covariance in the fitted space, its SDs and the residual variance ``s^2``.

    With a prior (``precision``, diagonal): ``(J'J / s^2 + P)^-1``, ``s^2`` at least
    :data:`~vsikit.calibration.problem.MIN_RESIDUAL_SD_PCT` squared. Without: ``s^2 (J'J)^-1``
    by SVD, flat directions reported in ``messages`` with infinite SDs.
    """
    from vsikit.calibration.problem import MIN_RESIDUAL_SD_PCT

    s2 = float(res @ res) / dof if dof > 0 else float("nan")
    if precision is not None:
        s2w = max(float(res @ res) / max(dof, 1), MIN_RESIDUAL_SD_PCT**2)
        cov = np.asarray(np.linalg.inv(jac.T @ jac / s2w + np.diag(precision)), np.float64)
        return cov, np.sqrt(np.clip(np.diag(cov), 0.0, None)), s2w
    _u, sv, vt = np.linalg.svd(jac, full_matrices=False)
    tol = max(jac.shape) * np.finfo(float).eps * 1e3 * (sv[0] if sv.size else 1.0)
    inv_s2 = np.where(sv > tol, 1.0 / np.where(sv > tol, sv, 1.0) ** 2, np.inf)
    cov_z = (vt.T * np.where(np.isfinite(inv_s2), inv_s2, 0.0)) @ vt * s2
    se_z = np.sqrt(np.clip(np.diag(cov_z), 0.0, None))
    for k in np.where(~np.isfinite(inv_s2))[0]:
        involved = [names[j] for j in np.argsort(-np.abs(vt[k]))[:2] if abs(vt[k, j]) > 0.3]
        messages.append("the data do not constrain " + " and ".join(involved) +
                        " (a flat direction of the objective): their standard errors "
                        "are undefined")
        for j in range(len(names)):
            if abs(vt[k, j]) > 0.3:
                se_z[j] = np.inf
    return cov_z, se_z, s2


def sensitivity_pct(prob: CalibrationProblem, prior: Prior | None,
                    messages: list[str]) -> dict[str, float]:
    """Largest change of % passing for a one-prior-SD step of each parameter (at start)."""
    z0 = np.clip(prob.space.start_z(), *prob.space.z_bounds)
    jac = jacobian(prob, z0)
    out = {}
    for k, nm in enumerate(prob.space.names):
        step = prior.sd[nm] if prior is not None else (
            0.3 if nm in ("f_mat", "e0_min") else 0.05)
        out[nm] = float(np.max(np.abs(jac[:, k])) * step) if jac.size else 0.0
        if out[nm] < MIN_SENSITIVITY_PCT:
            messages.append(
                f"sensitivity check at the start of the fit: a change of {nm} by one prior "
                f"SD moves no passing of these cuts by more than {out[nm]:.2g} %-points "
                f"there; if the fit stays near it, {nm} is not determined by the cuts (the "
                "fit's 'source' says where its value ended up coming from)")
    return out


def diagnose(prob: CalibrationProblem, z: NDArray[np.float64],
             det: Mapping[str, ParameterDetermination], corr: NDArray[np.float64],
             dof: int) -> tuple[list[str], tuple[str, ...], tuple[str, ...]]:
    """Notes on the fit, the parameters at a bound, and the poorly determined ones."""
    out = []
    at_bound: list[str] = []
    undetermined: list[str] = []
    names = prob.space.names
    lo, hi = prob.space.z_bounds
    if dof <= 0:
        out.append(f"{prob.n_residuals} residuals for {len(names)} parameters: no degrees "
                   "of freedom left, standard errors are undefined")
    for k, nm in enumerate(names):
        d = det[nm]
        span = hi[k] - lo[k]
        if min(z[k] - lo[k], hi[k] - z[k]) < AT_BOUND_SHARE * span:
            side = "lower" if z[k] - lo[k] < hi[k] - z[k] else "upper"
            at_bound.append(nm)
            out.append(f"{nm} = {d.value:.4g} sits at its {side} bound "
                       f"{prob.space.bounds[k][0 if side == 'lower' else 1]:g}: the data "
                       "push it further; its standard error is not meaningful")
        rse = d.relative_stderr
        if (not np.isfinite(rse) or rse > UNDETERMINED_RELATIVE_STDERR) and \
                d.source != "prior":  # a value from the prior is stored labelled 'prior'
            undetermined.append(nm)
        if np.isfinite(rse) and rse > POOR_RELATIVE_STDERR:
            out.append(f"{nm} is poorly identified: {d.value:.4g}, 90 % interval "
                       f"{d.interval[0]:.3g} - {d.interval[1]:.3g} (relative standard "
                       f"error {100 * rse:.0f} %)")
        if d.source == "prior":
            out.append(f"{nm} = {d.value:.4g} comes from the prior, not the cuts "
                       f"(posterior SD / prior SD {d.shrinkage:.2f}): saved, it is labelled "
                       "'prior' and never enters a later prior")
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > 0.98:
                out.append(f"{names[i]} and {names[j]} are strongly correlated "
                           f"({corr[i, j]:+.3f}): the data fix a combination of the two "
                           "better than each")
    if "f_mat" in names:
        vsi = prob.crusher(prob.space.values(z), prob.cuts[0].rotor_radius_m)
        s = np.concatenate([vsi.selections(prob.grid, [c.tip_speed_m_s])[0][0]
                            [c.feed.fractions > 1e-3] for c in prob.cuts])
        if not np.any((s > 0.02) & (s < 0.98)):
            out.append("every size class in the feeds is either almost fully broken "
                       "(S > 0.98) or unbroken (S < 0.02) at the training speeds: f_mat "
                       "only sets how sharp the change is and is bounded, not pinned, by "
                       "these data")
    return out, tuple(at_bound), tuple(undetermined)
