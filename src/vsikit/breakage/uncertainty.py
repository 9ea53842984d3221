"""Parameter uncertainty of a calibrated rock: a Gaussian in the fitted space.

A calibration (:class:`vsikit.calibration.Calibrator`) ends with the fitted vector ``z``
(log f_mat, log E0_min, alpha, appearance parameters) and its Laplace covariance, plus the
residual standard deviation of the cuts. :class:`ParameterUncertainty` keeps those as
plain, hashable tuples so a rock (:class:`~vsikit.breakage.RockParameters`) and a database
record can carry them, and draws parameter sets for prediction bands
(:mod:`vsikit.vsi.bands`).

Examples
--------
>>> u = ParameterUncertainty(("f_mat", "alpha"), (0.0, 0.9), ((0.01, 0.0), (0.0, 1e-4)), 0.8)
>>> d = u.draws(1000, seed=1)
>>> round(float(np.median(d["f_mat"])), 1), round(float(np.std(d["alpha"])), 3)
(1.0, 0.01)
>>> ParameterUncertainty.from_dict(u.as_dict()) == u
True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.errors import InputError

#: Parameters fitted (and drawn) in log space.
LOG_NAMES = frozenset({"f_mat", "e0_min", "t10_rate", "t10_rate_t_kwh",
                       "surface_rate_kg_kj", "e50_kj_kg", "strength_sd"})


@dataclass(frozen=True)
class ParameterUncertainty:
    """Centre ``z`` and covariance ``cov_z`` of the fitted parameters, and the scatter.

    Parameters
    ----------
    names:
        Fitted parameter names, in order.
    z:
        Fitted values in the fitted space (log for f_mat and E0_min).
    cov_z:
        Covariance of ``z`` (Laplace approximation of the posterior).
    residual_sd_pct:
        Standard deviation of the cuts' residuals (%-points of cumulative passing).
    """

    names: tuple[str, ...]
    z: tuple[float, ...]
    cov_z: tuple[tuple[float, ...], ...]
    residual_sd_pct: float

    def __post_init__(self) -> None:
        c = np.asarray(self.cov_z, dtype=float)
        p = len(self.names)
        if len(self.z) != p or c.shape != (p, p) or not np.all(np.isfinite(c)):
            raise InputError(f"uncertainty needs {p} values and a finite {p}x{p} covariance",
                             field="uncertainty")
        if not (np.isfinite(self.residual_sd_pct) and self.residual_sd_pct >= 0):
            raise InputError("residual SD must be a finite number >= 0", field="uncertainty")
        object.__setattr__(self, "names", tuple(str(n) for n in self.names))
        object.__setattr__(self, "z", tuple(float(v) for v in self.z))
        object.__setattr__(self, "cov_z", tuple(tuple(float(v) for v in row) for row in c))
        object.__setattr__(self, "residual_sd_pct", float(self.residual_sd_pct))

    @classmethod
    def from_arrays(cls, names: tuple[str, ...], z: NDArray[np.float64],
                    cov_z: NDArray[np.float64], residual_sd_pct: float) -> ParameterUncertainty:
        """From numpy arrays (symmetrised)."""
        c = np.asarray(cov_z, dtype=float)
        return cls(names, tuple(np.asarray(z, dtype=float)), tuple(map(tuple, 0.5 * (c + c.T))),
                   residual_sd_pct)

    def draws(self, n: int, seed: int = 0) -> dict[str, NDArray[np.float64]]:
        """``n`` parameter sets in natural units, one array per name (seeded)."""
        rng = np.random.default_rng(seed)
        zs = rng.multivariate_normal(np.array(self.z), np.array(self.cov_z), size=int(n),
                                     method="eigh")
        return {nm: np.exp(zs[:, k]) if nm in LOG_NAMES else zs[:, k]
                for k, nm in enumerate(self.names)}

    def natural_sd(self) -> dict[str, float]:
        """Standard deviation per parameter in natural units (delta method)."""
        sd = np.sqrt(np.clip(np.diag(np.array(self.cov_z)), 0.0, None))
        return {nm: float(np.exp(zk) * s) if nm in LOG_NAMES else float(s)
                for nm, zk, s in zip(self.names, self.z, sd, strict=True)}

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON and the database."""
        return {"names": list(self.names), "z": list(self.z),
                "cov_z": [list(r) for r in self.cov_z], "residual_sd_pct": self.residual_sd_pct}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ParameterUncertainty:
        """Inverse of :meth:`as_dict`; :class:`~vsikit.errors.InputError` if malformed."""
        try:
            return cls(tuple(d["names"]), tuple(d["z"]), tuple(tuple(r) for r in d["cov_z"]),
                       float(d["residual_sd_pct"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"malformed parameter uncertainty: {exc}",
                             field="uncertainty") from None
