"""What the belt cuts determine: intervals, data-vs-prior shrinkage, principal directions.

A calibration ends with the MAP vector ``z`` (log f_mat, log E0_min, alpha, appearance
parameters as they are) and its Laplace covariance ``C``. Everything here is read from
those two in the space the fit works in:

* **90 % interval** of a parameter: ``z +/- 1.645 sd(z)`` mapped to natural units, so a
  log-fitted parameter gets an asymmetric interval that stays positive;
* **relative standard error**: ``sd(z)`` for a log-fitted parameter (the SD of its
  logarithm, which is the delta-method SE divided by the value), ``sd / |value|``
  otherwise; above 1 (100 %) the parameter is *poorly determined*;
* **shrinkage** = posterior SD / prior SD: near 0 the cuts fix the value, near 1 the
  prior does (:data:`PRIOR_SHRINKAGE`, :data:`DATA_SHRINKAGE`);
* **principal directions**: the eigenvectors of the posterior covariance in the prior's
  standardised coordinates ``(z - mu) / tau``; the square root of an eigenvalue is the
  shrinkage along that combination, so the first directions are what the cuts fix even
  when no single parameter is fixed;
* **derived quantities** (:func:`breakage_quantities`): numbers a process engineer
  reads, with an interval from posterior draws and their own shrinkage.

Examples
--------
>>> import numpy as np
>>> d = parameter_determination("f_mat", 0.0, 0.5, prior_sd_z=1.0)
>>> [round(v, 3) for v in d.interval], d.source
([0.439, 2.276], 'cuts and prior')
>>> dirs = principal_directions(("a", "b"), np.array([[1.0, 0.99], [0.99, 1.0]]),
...                             np.array([1.0, 1.0]))
>>> [round(x.shrinkage, 2) for x in dirs]
[0.1, 1.41]
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.selection import threshold_energy_j_kg
from vsikit.breakage.strength import median_strength_j_kg
from vsikit.calibration.batched import selections_of_draws
from vsikit.calibration.parameters import LOG_PARAMS

#: Level of every interval reported by a calibration.
LEVEL = 0.9
#: Standard normal quantile of ``(1 + LEVEL) / 2``.
Z_LEVEL = 1.6448536269514722
#: Posterior SD / prior SD above this: the value comes from the prior, not the cuts.
PRIOR_SHRINKAGE = 0.8
#: Posterior SD / prior SD below this: the value comes from the cuts.
DATA_SHRINKAGE = 0.5


#: A value more than this many prior SDs from the prior's centre was moved there by the
#: cuts, whatever its posterior SD: it is not the prior's value.
MOVED_PRIOR_SDS = 2.0


def source_of(shrinkage: float, shift: float = 0.0) -> str:
    """``"cuts"``, ``"cuts and prior"``, ``"prior"``, or ``"cuts (no prior)"`` if NaN.

    ``shrinkage`` is posterior SD / prior SD, ``shift`` the distance of the value from the
    prior's centre in prior SDs: a value the cuts moved far from the centre is never
    labelled ``"prior"``.

    >>> source_of(0.95), source_of(0.95, shift=5.0), source_of(0.3)
    ('prior', 'cuts and prior', 'cuts')
    """
    if not np.isfinite(shrinkage):
        return "cuts (no prior)"
    if shrinkage > PRIOR_SHRINKAGE:
        return "cuts and prior" if shift > MOVED_PRIOR_SDS else "prior"
    return "cuts" if shrinkage < DATA_SHRINKAGE else "cuts and prior"


def stored_label(shrinkage: float) -> str:
    """The source a database stores for a fitted value: ``"prior"`` when posterior/prior SD
    exceeds :data:`PRIOR_SHRINKAGE` (the cuts did not fix it), else ``"cuts"``.

    >>> stored_label(0.97), stored_label(0.6), stored_label(float("nan"))
    ('prior', 'cuts', 'cuts')
    """
    return "prior" if np.isfinite(shrinkage) and shrinkage > PRIOR_SHRINKAGE else "cuts"


def parameter_sources(names: Sequence[str], det: Mapping[str, ParameterDetermination],
                      beta_sum_one: bool, loose: Collection[str] = ()) -> dict[str, str]:
    """Per parameter ``cuts``, ``prior`` (:func:`stored_label`, or in ``loose``: a factor-2
    change leaves the fit within the noise, :mod:`vsikit.calibration.doubling`) or ``held``
    (not fitted); a tied beta4 (``1 - beta1 - beta2 - beta3``) is ``cuts`` when one of
    them is."""
    out = {n: ("prior" if n in loose else stored_label(det[n].shrinkage)) if n in det
           else "held" for n in names}
    if beta_sum_one and "beta4" in out and "beta4" not in det:
        tied = [out[b] for b in ("beta1", "beta2", "beta3") if b in det]
        out["beta4"] = "cuts" if "cuts" in tied else ("prior" if tied else "held")
    return out


def _ratio(sd: float, prior_sd: float) -> float:
    if not np.isfinite(prior_sd):
        return 0.0 if np.isinf(prior_sd) else float("nan")
    return float(sd / prior_sd) if prior_sd > 0 else float("nan")


@dataclass(frozen=True)
class ParameterDetermination:
    """One fitted parameter: value, 90 % interval and how much of it the cuts give.

    Parameters
    ----------
    name:
        Parameter name.
    value:
        MAP value in natural units.
    interval:
        90 % interval in natural units (``exp`` of the fitted-space interval for
        log-fitted parameters).
    sd_z:
        Posterior SD in the fitted space (of the logarithm for f_mat, E0_min, t10_rate).
    prior_sd_z:
        Prior SD in the fitted space (``tau / strength``; NaN without a prior).
    prior_shift:
        Distance of the value from the prior's centre, in prior SDs (0 without a prior).
    """

    name: str
    value: float
    interval: tuple[float, float]
    sd_z: float
    prior_sd_z: float = float("nan")
    prior_shift: float = 0.0

    @property
    def relative_stderr(self) -> float:
        """SD of the logarithm (log-fitted) or ``sd / |value|`` (dimensionless)."""
        if self.name in LOG_PARAMS:
            return self.sd_z
        return self.sd_z / abs(self.value) if self.value != 0 else float("inf")

    @property
    def shrinkage(self) -> float:
        """Posterior SD / prior SD (NaN without a prior)."""
        return _ratio(self.sd_z, self.prior_sd_z)

    @property
    def source(self) -> str:
        """Where the value comes from: see :func:`source_of`."""
        return source_of(self.shrinkage, self.prior_shift)

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"value": self.value, "interval_90": list(self.interval),
                "relative_stderr": self.relative_stderr, "shrinkage": self.shrinkage,
                "source": self.source}


def parameter_determination(name: str, z: float, sd_z: float,
                            prior_sd_z: float = float("nan"),
                            prior_mean_z: float = float("nan")) -> ParameterDetermination:
    """The determination of one parameter from its fitted-space value and SD (and the
    prior's centre and SD in the same space, if there is a prior)."""
    lo, hi = z - Z_LEVEL * sd_z, z + Z_LEVEL * sd_z
    if name in LOG_PARAMS:
        value, interval = float(np.exp(z)), (float(np.exp(lo)), float(np.exp(hi)))
    else:
        value, interval = float(z), (float(lo), float(hi))
    shift = (abs(z - prior_mean_z) / prior_sd_z
             if np.isfinite(prior_mean_z) and np.isfinite(prior_sd_z) and prior_sd_z > 0
             else 0.0)
    return ParameterDetermination(name, value, interval, float(sd_z), float(prior_sd_z),
                                  float(shift))


@dataclass(frozen=True)
class Direction:
    """A combination ``sum c_k z_k`` of fitted-space parameters and how well it is fixed.

    ``coefficients`` are scaled so that the largest magnitude is 1; ``sd`` is the
    posterior SD of the combination (its units follow the coefficients); ``shrinkage`` is
    posterior SD / prior SD along it.
    """

    coefficients: Mapping[str, float]
    sd: float
    shrinkage: float

    def describe(self, min_share: float = 0.05) -> str:
        """E.g. ``log f_mat - 12.3 alpha``, terms below ``min_share`` of the largest left out."""
        terms = []
        for nm, c in self.coefficients.items():
            if abs(c) < min_share:
                continue
            label = f"log {nm}" if nm in LOG_PARAMS else nm
            mag = "" if abs(abs(c) - 1.0) < 5e-4 else f"{abs(c):.3g} "
            terms.append(("- " if c < 0 else "+ ") + mag + label)
        text = " ".join(terms)
        return text[2:] if text.startswith("+ ") else "-" + text[2:]

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"combination": self.describe(), "coefficients": dict(self.coefficients),
                "sd": self.sd, "shrinkage": self.shrinkage, "source": source_of(self.shrinkage)}


def principal_directions(names: Sequence[str], cov_z: NDArray[np.float64],
                         prior_sd_z: NDArray[np.float64]) -> list[Direction]:
    """Eigen-directions of the posterior in prior-standardised coordinates, best fixed first.

    Needs a prior with finite, positive SDs for every name; returns ``[]`` otherwise.
    """
    tau = np.asarray(prior_sd_z, dtype=float)
    cov = np.asarray(cov_z, dtype=float)
    if tau.size == 0 or not np.all(np.isfinite(tau) & (tau > 0)) or \
            not np.all(np.isfinite(cov)):
        return []
    lam, vec = np.linalg.eigh(cov / np.outer(tau, tau))
    out = []
    for k in np.argsort(lam):
        c = vec[:, k] / tau  # coefficients of z: v . (z - mu) / tau
        scale = c[np.argmax(np.abs(c))]
        c = c / scale
        sd = float(np.sqrt(max(float(c @ cov @ c), 0.0)))
        out.append(Direction(dict(zip(names, (float(v) for v in c), strict=True)), sd,
                             float(np.sqrt(max(float(lam[k]), 0.0)))))
    return out


@dataclass(frozen=True)
class DerivedQuantity:
    """A number computed from the fitted parameters, with its 90 % interval.

    Parameters
    ----------
    name:
        What it is, with its unit (e.g. ``"broken share of the feed at 69 m/s (%)"``).
    value:
        At the MAP parameters.
    interval:
        90 % interval (quantiles over posterior parameter draws).
    shrinkage:
        Posterior SD / prior SD of the quantity in its own transform (log for energies,
        logit for shares; NaN without a prior).
    """

    name: str
    value: float
    interval: tuple[float, float]
    shrinkage: float

    @property
    def source(self) -> str:
        """Where the value comes from: see :func:`source_of`."""
        return source_of(self.shrinkage)

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"name": self.name, "value": self.value, "interval_90": list(self.interval),
                "shrinkage": self.shrinkage, "source": self.source}


#: Transform of a derived quantity: forward and inverse.
Transform = tuple[Callable[[float], float], Callable[[float], float]]
#: (Both take arrays as well, element by element.)
LOG: Transform = (lambda v: np.log(np.maximum(v, 1e-300)), lambda t: np.exp(t))
LOGIT_PCT: Transform = (
    lambda v: np.log(np.clip(v, 1e-7, 100 - 1e-7) / (100 - np.clip(v, 1e-7, 100 - 1e-7))),
    lambda t: 100.0 / (1.0 + np.exp(-t)))


def _forward_all(fwd: Callable[[float], float], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``fwd`` of every value: in one array expression where ``fwd`` takes arrays."""
    try:
        raw: Any = fwd(v)  # type: ignore[arg-type]
        out = np.asarray(raw, dtype=np.float64)
        if out.shape == v.shape:
            return out
    except TypeError:
        pass
    return np.array([fwd(float(x)) for x in v])


#: Parameter draws behind a derived quantity's interval and shrinkage.
N_DERIVED_DRAWS = 1000


def derived_quantity(name: str, fn: Callable[[NDArray[np.float64]], float],
                     transform: Transform, z: NDArray[np.float64], cov_z: NDArray[np.float64],
                     prior_sd_z: NDArray[np.float64],
                     z_bounds: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                     n_draws: int = N_DERIVED_DRAWS, seed: int = 0,
                     fn_batch: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None
                     = None) -> DerivedQuantity:
    """``fn(z)`` with a 90 % interval from ``n_draws`` posterior draws of ``z``.

    The interval is the 5 % - 95 % quantile range of ``fn`` over draws from
    ``N(z, cov_z)`` (kept inside ``z_bounds``): the model's selection is piecewise in the
    parameters (a spectrum of equally likely energies), so a gradient can miss a jump.
    The shrinkage is the SD of ``transform(fn)`` over those draws divided by its SD over
    draws with the prior's widths, ``N(z, diag(prior_sd_z^2))``. ``fn_batch``, where given,
    is ``fn`` of every row of a ``(draws, d)`` array at once (the same numbers, faster).
    """
    fwd = transform[0]
    z = np.asarray(z, dtype=float)
    rng = np.random.default_rng(seed)

    def spread(cov: NDArray[np.float64]) -> NDArray[np.float64]:
        zs = rng.multivariate_normal(z, cov, size=int(n_draws), method="eigh")
        if z_bounds is not None:
            zs = np.clip(zs, *z_bounds)
        if fn_batch is not None:
            return np.asarray(fn_batch(zs), dtype=float)
        return np.array([fn(zz) for zz in zs])

    post = spread(np.asarray(cov_z, dtype=float))
    lo, hi = (float(v) for v in np.quantile(post, [(1 - LEVEL) / 2, (1 + LEVEL) / 2]))
    tau = np.asarray(prior_sd_z, dtype=float)
    ratio = float("nan")
    if tau.size and np.all(np.isfinite(tau)):
        sd_prior = float(np.std(_forward_all(fwd, spread(np.diag(tau**2)))))
        ratio = _ratio(float(np.std(_forward_all(fwd, post))), sd_prior)
    elif tau.size and np.any(np.isinf(tau)):
        ratio = 0.0
    return DerivedQuantity(name, float(fn(z)), (lo, hi), ratio)


#: Classes holding less than this share of the first cut's feed are not chosen for E50.
MIN_CLASS_SHARE = 0.01


def breakage_quantities(prob: Any, z: NDArray[np.float64], cov_z: NDArray[np.float64],
                        prior_sd_z: NDArray[np.float64],
                        reference_z: NDArray[np.float64] | None = None
                        ) -> list[DerivedQuantity]:
    """What the cuts see directly, with 90 % intervals.

    * the share of each training cut's feed selected for breakage at its tip speed (%,
      first impact);
    * the one-impact energy (J/kg) that breaks half of the size class the cuts see about
      half broken (``W_min + ln 2 / (f_mat x)`` under thesis Eq. 1, ``E50(x)`` under the
      log-normal strength; the class of the first
      cut's feed, holding at least :data:`MIN_CLASS_SHARE` of it, whose selection at the
      lowest training speed is nearest 0.5 for the parameters ``reference_z``, default
      ``z``).

    ``prob`` is the :class:`~vsikit.calibration.problem.CalibrationProblem` of the fit.
    """
    grid = prob.grid
    cuts = sorted(prob.cuts, key=lambda c: c.tip_speed_m_s)
    ref = np.asarray(z if reference_z is None else reference_z, dtype=float)

    def selected(zz: NDArray[np.float64], cut: Any) -> NDArray[np.float64]:
        vsi = prob.crusher(prob.space.values(zz), cut.rotor_radius_m)
        return np.asarray(vsi.selections(grid, [cut.tip_speed_m_s])[0][0])

    s_ref = selected(ref, cuts[0])
    s_ref = np.where(prob.cuts[0].feed.fractions >= MIN_CLASS_SHARE, s_ref, np.inf)
    half = int(np.argmin(np.abs(s_ref - 0.5)))
    x_m = float(grid.representative_m[half])

    lognormal = prob.space.selection == "lognormal"

    def e50(zz: NDArray[np.float64]) -> float:
        v = prob.space.values(zz)
        if lognormal:
            return float(median_strength_j_kg(x_m, v["e50_kj_kg"], v["strength_size_exp"]))
        conv = prob.crusher(v, cuts[0].rotor_radius_m).rock.energy_convention
        su, eu = conv.size_unit_m, conv.energy_unit_j_kg
        w_min = threshold_energy_j_kg(x_m, v["e0_min"], v["alpha"], size_unit_m=su,
                                      energy_unit_j_kg=eu)
        return float(w_min + np.log(2.0) * su * eu / (v["f_mat"] * x_m))

    def broken(cut: Any) -> Callable[[NDArray[np.float64]], float]:
        return lambda zz: float(100.0 * np.sum(cut.feed.fractions * selected(zz, cut)))

    def broken_batch(cut: Any) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
        return lambda zs: 100.0 * np.sum(cut.feed.fractions * selections_of_draws(prob, zs, cut),
                                         axis=1)

    def e50_batch(zs: NDArray[np.float64]) -> NDArray[np.float64]:
        values = prob.space.values_many(zs)
        if lognormal:
            return median_strength_j_kg(x_m, values["e50_kj_kg"], values["strength_size_exp"])
        conv = prob.crusher(prob.space.values(zs[0]), cuts[0].rotor_radius_m
                            ).rock.energy_convention
        su, eu = conv.size_unit_m, conv.energy_unit_j_kg
        f, e0, a = (values[k] for k in ("f_mat", "e0_min", "alpha"))
        w_min = threshold_energy_j_kg(x_m, e0, a, size_unit_m=su, energy_unit_j_kg=eu)
        return np.asarray(w_min + np.log(2.0) * su * eu / (f * x_m))

    out = []
    seen: set[float] = set()
    for cut in cuts:
        v = round(float(cut.tip_speed_m_s), 1)
        if v not in seen:
            seen.add(v)
            out.append(derived_quantity(f"feed selected for breakage at {v:g} m/s (%)",
                                        broken(cut), LOGIT_PCT, z, cov_z, prior_sd_z,
                                        prob.space.z_bounds, fn_batch=broken_batch(cut)))
    name = (f"energy breaking half of the {grid.lower_mm[half]:g} - {grid.upper_mm[half]:g}"
            " mm class in one impact (J/kg)")
    out.append(derived_quantity(name, e50, LOG, z, cov_z, prior_sd_z, prob.space.z_bounds,
                                fn_batch=e50_batch))
    return out
