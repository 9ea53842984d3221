"""The doubling check: a parameter the cuts fix must move the fit when changed by a factor 2.

The Laplace posterior (:mod:`vsikit.calibration.identify`) is local: two correlated
parameters (the cubic's ``beta2`` and ``beta3``, ``E0_min`` and ``alpha``) can each look
well determined at the MAP while a curved valley of equally good fits runs through it. So
before a value is stored as fixed by the ``cuts``, the calibrator sets it to twice and half
its fitted value (where that lies inside its bounds), refits the other varied parameters
from the MAP (same posterior, a short local least-squares run) and compares the fit's
data RMS over every residual row of the objective (the cumulative-passing rows and the
fine end's log-ratio rows, %-points):

    rise = RMS(refit) - RMS(MAP)

If the rise stays below :data:`NOISE_SHARE` of the residual standard deviation for either
factor, the cuts do not fix the parameter within a factor 2: it is stored as ``prior``
(its value is the prior's and the valley's, and it never enters a later prior).

Examples
--------
>>> within_noise(0.83, 0.84, 0.9), within_noise(0.83, 1.1, 0.9)
(True, False)
>>> loose_messages({"beta3": (0.5, 0.832, 0.838, 0.925)})[0][:45]
'beta3: set to 0.5 x its fitted value (the oth'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.calibration.local_fit import local_fit
from vsikit.calibration.parameters import LOG_PARAMS

#: Share of the residual SD a factor-2 change must raise the data RMS by (%-points/%-points).
NOISE_SHARE = 0.2
#: The factors tried.
FACTORS = (2.0, 0.5)
#: Relative Jacobian steps of the refits (:func:`~vsikit.calibration.local_fit.local_fit`):
#: the rise is compared with a share of the noise, not resolved to the last kink.
REFIT_STEPS = (1e-3,)


def within_noise(base_rms_pct: float, changed_rms_pct: float, sd_pct: float) -> bool:
    """Whether a changed fit's data RMS rises by less than :data:`NOISE_SHARE` x ``sd_pct``."""
    return bool(changed_rms_pct - base_rms_pct < NOISE_SHARE * sd_pct)


def data_rms_pct(residuals: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                 z: NDArray[np.float64]) -> float:
    """RMS (%-points) of the objective's data rows at ``z``."""
    r = residuals(z)
    return float(np.sqrt(np.mean(r * r))) if r.size else float("nan")


def _z_of(name: str, value: float) -> float:
    return float(np.log(value)) if name in LOG_PARAMS else float(value)


def loose_parameters(post: Any, z: NDArray[np.float64], candidates: Sequence[str],
                     values: Mapping[str, float], sd_pct: float,
                     max_iterations: int = 30) -> dict[str, tuple[float, ...]]:
    """The ``candidates`` a factor-2 change leaves within the noise, with the factor, the
    refit's data RMS, the MAP's and the residual SD (%-points) that showed it.

    ``post`` is the search's objective (:class:`~vsikit.calibration.problem.Posterior`:
    ``residuals``, ``prob`` and ``space``), ``z`` the MAP, ``values`` the natural values
    and ``sd_pct`` the residual SD (%-points).
    """
    space = post.space
    names = list(space.names)
    lo, hi = space.z_bounds
    base = data_rms_pct(post.prob.residuals, z)
    out: dict[str, tuple[float, ...]] = {}
    if not np.isfinite(sd_pct) or len(names) < 2:
        return out
    for k in candidates:
        i = names.index(k)
        rest = [j for j in range(len(names)) if j != i]
        for factor in FACTORS:
            value = values[k] * factor
            if value <= 0 and k in LOG_PARAMS:
                continue
            zk = _z_of(k, value)
            if not lo[i] < zk < hi[i]:
                continue

            def full(subs: NDArray[np.float64], zk: float = zk, i: int = i,
                     rest: list[int] = rest) -> NDArray[np.float64]:
                zz = np.repeat(z[None, :], subs.shape[0], axis=0)
                zz[:, i] = zk
                zz[:, rest] = subs
                return zz

            def refit(subs: NDArray[np.float64], full: Callable[..., NDArray[np.float64]]
                      = full) -> NDArray[np.float64]:
                return np.asarray(post.residuals_many(full(subs)))

            fit = local_fit(refit, z[rest], (lo[rest], hi[rest]),
                            max_iterations=max_iterations, tol=1e-6, steps=REFIT_STEPS,
                            lean=not post.prob.batchable)
            rms = data_rms_pct(post.prob.residuals, full(np.asarray(fit.x)[None, :])[0])
            if within_noise(base, rms, sd_pct):
                out[k] = (factor, rms, base, sd_pct)
                break
    return out


def loose_messages(loose: Mapping[str, tuple[float, ...]]) -> list[str]:
    """One note per parameter :func:`loose_parameters` found, for the calibration's messages."""
    return [f"{k}: set to {f:g} x its fitted value (the others refitted) the fit's data RMS "
            f"(passing and fine rows) goes from {b:.3g} to {r:.3g} %-points, less than "
            f"{NOISE_SHARE:g} x the residual SD {sd:.3g} above it: the cuts do not fix it; "
            "stored as prior"
            for k, (f, r, b, sd) in loose.items()]
