"""90 % prediction bands of a calibrated rock: P20/P50/P80 and the passing curve.

Method (Monte Carlo over the Laplace posterior): ``n_draws`` parameter sets are drawn from
the Gaussian of the calibration (:class:`~vsikit.breakage.uncertainty.ParameterUncertainty`:
fitted values and their covariance), each is run through the VSI model at every tip speed,
and to each predicted passing curve independent Gaussian scatter of the cuts' residual
standard deviation is added at the sieves the product does not pass completely (then made
monotone and clipped to 0 - 100 %). The band at level ``L`` is the pointwise
``(1 - L) / 2`` and ``(1 + L) / 2`` quantile of those curves, and of their P20/P50/P80.
The band therefore holds what a new belt cut at that speed would show (parameter
uncertainty and sampling scatter), not only the model's mean curve.

Examples
--------
>>> from vsikit.breakage import RockParameters
>>> from vsikit.breakage.uncertainty import ParameterUncertainty
>>> from vsikit.psd import RosinRammler
>>> u = ParameterUncertainty(("f_mat", "e0_min", "alpha"), (0.0, 3.0, 0.9),
...                          ((0.04, 0, 0), (0, 0.01, 0), (0, 0, 1e-4)), 0.5)
>>> vsi = VSICrusher(0.255, 70.0, RockParameters(1.0, 20.09, 0.9, uncertainty=u))
>>> band = prediction_bands(vsi, RosinRammler(8.0, 1.3).to_psd(), [70.0], n_draws=100)[0]
>>> lo, hi = band["P50_band_mm"]
>>> bool(lo < vsi.product(RosinRammler(8.0, 1.3).to_psd()).p50_mm < hi)
True
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.uncertainty import ParameterUncertainty
from vsikit.errors import InputError
from vsikit.psd.distribution import PSD
from vsikit.psd.resample import pxx_mm
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.rock_batch import products_of_machines

#: Default band level and number of Monte Carlo draws.
BAND_LEVEL = 0.9
N_DRAWS = 200
BAND_METHOD = ("Monte Carlo over the posterior of the calibrated parameters (the Laplace "
               "covariance, corrected by importance sampling where the calibration could) "
               "plus Gaussian residual scatter of the belt cuts")


#: Progeny and surface-breakage fields a calibration may draw, with the range that keeps a
#: drawn value valid (a draw outside is clipped to it).
_MODEL_FIELDS = {"e50_kj_kg": (1e-9, 1e4), "strength_sd": (1e-6, 5.0),
                 "strength_size_exp": (-3.0 + 1e-9, 3.0),
                 "t10_max": (1e-6, 1.0 - 1e-6), "t10_rate_t_kwh": (1e-9, np.inf),
                 "fine_slope": (1e-9, np.inf), "surface_rate_kg_kj": (0.0, np.inf),
                 "surface_size_ratio": (1e-9, 1.0), "surface_slope": (1e-9, np.inf)}


def _rock_crusher(vsi: VSICrusher) -> Callable[[Mapping[str, float]], VSICrusher]:
    beta_names = ("beta1", "beta2", "beta3", "beta4")

    def make(values: Mapping[str, float]) -> VSICrusher:
        r = vsi.rock
        beta = [values.get(n, b) for n, b in zip(beta_names, r.beta, strict=True)]
        if "beta4" not in values and any(n in values for n in beta_names[:3]):
            beta[3] = 1.0 - beta[0] - beta[1] - beta[2]  # the calibration's tie
        model: dict[str, Any] = {k: float(np.clip(values[k], lo, hi))
                                 for k, (lo, hi) in _MODEL_FIELDS.items()
                                 if k in values}
        rock = replace(r, f_mat=values.get("f_mat", r.f_mat),
                       e0_min=values.get("e0_min", r.e0_min),
                       alpha=max(values.get("alpha", r.alpha), 0.0),
                       beta=(beta[0], beta[1], beta[2], beta[3]), **model)
        return replace(vsi, rock=rock)
    return make


#: Every draw's product fractions at once: ``(draws, grid, feed fractions, speeds)`` to
#: ``(draws, speeds, n)``, or ``None`` where it cannot (the machines are built instead).
DrawProducts = Callable[[Mapping[str, NDArray[np.float64]], Any, NDArray[np.float64],
                         NDArray[np.float64]], NDArray[np.float64] | None]


def prediction_bands(vsi: VSICrusher, feed: PSD, tip_speeds_m_s: Sequence[float],
                     uncertainty: ParameterUncertainty | None = None, *,
                     level: float = BAND_LEVEL, n_draws: int = N_DRAWS, seed: int = 0,
                     make_crusher: Callable[[Mapping[str, float]], VSICrusher] | None = None,
                     products: DrawProducts | None = None) -> list[dict[str, Any]]:
    """Bands of P20/P50/P80 (mm) and of the passing curve (%) at each tip speed (m/s).

    ``uncertainty`` defaults to ``vsi.rock.uncertainty``; ``make_crusher`` builds the model
    for one drawn parameter set (default: ``vsi`` with the rock's values replaced);
    ``products``, where given, computes every draw's product fractions at once instead
    (``(draws, speeds, n)`` from the draws, one array per name, the grid, the feed's
    fractions and the speeds), the numbers ``make_crusher``'s machines give.
    Returns one dict per speed with ``P20_band_mm`` ... as ``[low, high]`` and
    ``passing_band_pct`` as ``{"low": [...], "high": [...]}`` at the grid sieves.
    """
    unc = uncertainty if uncertainty is not None else vsi.rock.uncertainty
    if unc is None:
        raise InputError("the rock carries no parameter uncertainty (not a vsikit "
                         "calibration): no prediction band", field="uncertainty")
    if not 0.0 < level < 1.0:
        raise InputError(f"band level must lie in (0, 1), got {level}", field="confidence")
    make = make_crusher or _rock_crusher(vsi)
    draws = unc.draws(n_draws, seed)
    rng = np.random.default_rng(seed + 1)
    g = feed.grid
    v = np.asarray(tip_speeds_m_s, dtype=float)
    passing: list[NDArray[np.float64]] = []
    fracs = products(draws, g, feed.fractions, v) if products is not None else None
    if fracs is None:
        models = [make({nm: float(a[k]) for nm, a in draws.items()})
                  for k in range(int(n_draws))]
        fracs = products_of_machines(models, g, feed.fractions, v)  # all draws in one go
    for k in range(int(n_draws)):
        pct = 100.0 * g.passing(fracs[k])
        inside = (pct > 0.0) & (pct < 100.0 - 1e-9)
        noisy = np.where(inside, pct + rng.normal(0.0, unc.residual_sd_pct, pct.shape), pct)
        passing.append(np.clip(np.maximum.accumulate(noisy, axis=-1), 0.0, 100.0))
    pc = np.array(passing)  # (draws, speeds, sieves)
    q = ((1.0 - level) / 2.0, (1.0 + level) / 2.0)
    out = []
    for j, speed in enumerate(v):
        # every draw's curve as a PSD would hold it (clipped, renormalised), all at once
        frac = np.clip(g.fractions(pc[:, j] / 100.0), 0.0, None)
        curves = g.passing(frac / frac.sum(axis=1, keepdims=True))
        row: dict[str, Any] = {"tip_speed_m_s": float(speed), "level": level}
        for x in (20, 50, 80):
            vals = pxx_mm(g.sieves, curves, x)
            row[f"P{x}_band_mm"] = [float(np.quantile(vals, q[0])), float(np.quantile(vals, q[1]))]
        row["passing_band_pct"] = {"low": np.quantile(pc[:, j], q[0], axis=0).tolist(),
                                   "high": np.quantile(pc[:, j], q[1], axis=0).tolist()}
        out.append(row)
    return out
