"""The Calibrator: fit rock breakage parameters to belt cuts (thesis Eq. 3, §5.4).

Scikit-learn style: settings in the constructor, ``fit(cuts)`` returns the calibrator
with ``params_`` (:class:`~vsikit.breakage.RockParameters`), ``stderr_`` (standard
errors from the Jacobian) and ``result_`` (:class:`CalibrationResult`).

The search is bounded least squares (a batched Gauss-Newton fit, :mod:`.local_fit`) in
the space of :mod:`vsikit.calibration.parameters`, from the best points of a Latin
hypercube (``seed``) and the default start; ``optimizer="de"`` runs differential
evolution first. Both are deterministic for a given seed.

By default the fit is a MAP estimate with the Gaussian prior of the site's rock type
(:mod:`vsikit.calibration.prior`): the residuals get one prior row per varied parameter,
weighted with the cuts' residual standard deviation (a first pass with 1 %-point, then
a refinement with the estimate). Standard errors and the covariance are the Laplace
approximation of the posterior, ``(J'J / s^2 + P)^-1`` with ``P`` the prior precision.
Before fitting, the sensitivity of the passing curves to each parameter (the largest
change of % passing for a one-prior-SD step) says which parameters the cuts determine;
after it, ``result_.determination`` gives each parameter's 90 % interval, shrinkage and
source (cuts or prior), ``result_.derived`` what the cuts fix (:mod:`.identify`).

Examples
--------
>>> from vsikit.psd import RosinRammler
>>> from vsikit.calibration.synthetic import synthetic_cuts
>>> true = RockParameters(f_mat=0.4, e0_min=17.0, alpha=0.88)
>>> feed = RosinRammler(6.0, 1.2).to_psd()
>>> cuts = synthetic_cuts(true, feed, [60.0, 80.0], noise_pct=0.0, seed=1)
>>> cal = Calibrator(seed=0, vary=["f_mat", "e0_min", "alpha"], selection="eq1",
...                  appearance="cubic").fit(cuts)
>>> cal.result_.rms_total_pct < 0.05
True
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.appearance import Appearance, CubicAppearance
from vsikit.breakage.params import RockParameters
from vsikit.breakage.uncertainty import ParameterUncertainty
from vsikit.calibration import identify
from vsikit.calibration.band_covariance import band_covariance
from vsikit.calibration.batched import draw_products
from vsikit.calibration.diagnose import (
    diagnose,
    jacobian,
    laplace_covariance,
    sensitivity_pct,
)
from vsikit.calibration.doubling import loose_messages, loose_parameters
from vsikit.calibration.local_fit import JACOBIAN_STEPS, LocalFit, local_fit
from vsikit.calibration.multistart import de_search, multistart
from vsikit.calibration.parameters import (
    APPEARANCE_NAMES,
    DEFAULT_VARY_CUBIC,
    DEFAULT_VARY_T10,
    DEFAULT_VARY_T10E,
    DEFAULT_VARY_VSI,
    LOG_PARAMS,
    SELECTION_MODEL_NAMES,
    STRENGTH_NAMES,
    VSI_NAMES,
    ParameterSpace,
    check_appearance,
    check_selection,
    default_vary,
)
from vsikit.calibration.precheck import precheck
from vsikit.calibration.prior import Prior, prior_sd_z, table3_prior
from vsikit.calibration.problem import (
    MIN_RESIDUAL_SD_PCT,
    CalibrationProblem,
    Posterior,
    fine_weight,
    rock_and_appearance,
)
from vsikit.calibration.result import CalibrationResult
from vsikit.calibration.site import BeltCut, unique_labels
from vsikit.errors import InputError
from vsikit.materials.models import (
    APPEARANCE_MODELS,
    PROGENY_MODELS,
    SURFACE_NAMES,
    check_sources,
    modelled_rock,
)
from vsikit.model_defaults import DEFAULT_APPEARANCE, DEFAULT_SELECTION
from vsikit.psd.distribution import PSD
from vsikit.vsi.bands import BAND_LEVEL, N_DRAWS, prediction_bands
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.energy import AnalyticEnergy, EnergySource

#: Passes of the final refinement through the Jacobian steps (coarse to fine, again while
#: a pass gains: :func:`~vsikit.calibration.local_fit.local_fits`).
REFINE_CYCLES = 3
#: The stored progeny model of a calibration's appearance over the stream.
STORED_APPEARANCE = {"t10": "t10-fixed", "t10e": "t10e"}


class Calibrator:
    """Fit a rock's selection and progeny to belt cuts.

    By default (every front end's) the log-normal strength per size (``e50_kj_kg``,
    ``strength_sd``, ``strength_size_exp``) with the rock's t-family per impact and surface
    breakage (``appearance="vsi"``); ``selection="eq1", appearance="cubic"`` is the
    thesis's model (Eq. 1 and Eq. 2).

    Parameters
    ----------
    vary:
        Parameters to fit; default the selection model's three with the appearance's
        (:func:`~vsikit.calibration.parameters.default_vary`): e50_kj_kg, strength_sd,
        strength_size_exp, t10_max, t10_rate_t_kwh, fine_slope, surface_rate_kg_kj (the
        default), or f_mat, e0_min, alpha, beta2, beta3 (Eq. 1 with the cubic). The rest
        are held at ``start``.
    bounds:
        Natural-unit bounds per parameter (defaults in ``DEFAULT_BOUNDS``).
    start:
        Start and held values (RockParameters or a dict); default Table 3 medians.
    energy_source:
        Impact-energy source (default: the analytic rock-bed exit energy).
    appearance:
        ``"vsi"`` (default, :data:`vsikit.model_defaults.DEFAULT_APPEARANCE`): the rock's
        own JK t-family per impact energy and surface breakage
        (:class:`~vsikit.breakage.RockParameters` ``progeny="t10"``, ``surface_*``);
        ``"cubic"`` (thesis Eq. 2), ``"t10"`` or ``"t10e"`` (energy-dependent t10,
        :class:`~vsikit.breakage.EnergyT10Appearance`) over the stream.
    optimizer:
        ``"multistart"`` (Latin hypercube + least squares) or ``"de"`` (differential
        evolution, then a least-squares polish).
    n_starts, n_candidates:
        Local fits run from the best ``n_starts`` of ``n_candidates`` hypercube points.
    seed:
        Random seed; the same seed gives the same fit.
    impacts:
        Number of impacts ``k`` of the model.
    no_breakage_tol_pct:
        A cut whose product passing differs from its feed's by less than this
        (%-points) at every sieve is taken to show no breakage.
    beta_sum_one:
        Tie beta4 to ``1 - beta1 - beta2 - beta3`` (progeny curve reaching 1 at the
        parent size); default True.
    prior:
        ``"table3"`` (default): the Table 3 band of ``rock_type``
        (:func:`~vsikit.calibration.prior.table3_prior`); a
        :class:`~vsikit.calibration.prior.Prior` (e.g. from the database); ``None`` for a
        plain least-squares fit.
    rock_type:
        Geological type for the default prior.
    selection:
        ``"lognormal"`` (default, :data:`vsikit.model_defaults.DEFAULT_SELECTION`) or
        ``"eq1"`` (thesis Eq. 1, ``f_mat``, ``e0_min``, ``alpha``). The log-normal
        strength per size (``e50_kj_kg``, ``strength_sd``, ``strength_size_exp``,
        :mod:`vsikit.breakage.strength`) replaces Eq. 1's three in the default ``vary``; its
        prior takes ``E50_ref`` and the size exponent
        from the rock type's Eq. 1 rows (:func:`~vsikit.breakage.strength.eq1_strength`).
    """

    def __init__(self, *, vary: Sequence[str] | None = None,
                 bounds: Mapping[str, tuple[float, float]] | None = None,
                 start: RockParameters | Mapping[str, float] | None = None,
                 energy_source: EnergySource | None = None,
                 appearance: str = DEFAULT_APPEARANCE, optimizer: str = "multistart",
                 n_starts: int = 8, n_candidates: int = 128,
                 seed: int = 0, impacts: int = 1, no_breakage_tol_pct: float = 1.0,
                 beta_sum_one: bool = True, prior: Prior | str | None = "table3",
                 rock_type: str | None = None, selection: str = DEFAULT_SELECTION) -> None:
        check_appearance(appearance)
        if optimizer not in ("multistart", "de"):
            raise InputError(f"unknown optimizer {optimizer!r}; use 'multistart' or 'de'",
                             field="optimizer")
        if n_starts < 1 or n_candidates < n_starts:
            raise InputError("need 1 <= n_starts <= n_candidates", field="n_starts")
        self.selection = check_selection(selection)
        self.vary = tuple(vary) if vary is not None else default_vary({
            "cubic": DEFAULT_VARY_CUBIC, "t10": DEFAULT_VARY_T10,
            "t10e": DEFAULT_VARY_T10E, "vsi": DEFAULT_VARY_VSI}[appearance], self.selection)
        self.bounds = dict(bounds or {})
        self.start = start
        self.energy_source = energy_source if energy_source is not None else AnalyticEnergy()
        self.appearance = appearance
        self.optimizer = optimizer
        self.n_starts = int(n_starts)
        self.n_candidates = int(n_candidates)
        self.seed = int(seed)
        self.impacts = int(impacts)
        self.no_breakage_tol_pct = float(no_breakage_tol_pct)
        self.beta_sum_one = bool(beta_sum_one)
        if isinstance(prior, str):
            if prior != "table3":
                raise InputError(f"unknown prior {prior!r}; use 'table3', a Prior or None",
                                 field="prior")
            prior = table3_prior(rock_type)
        self.prior: Prior | None = prior
        self.rock_type = rock_type

    # ------------------------------------------------------------------ set-up
    def _start_values(self) -> dict[str, float]:
        if self.start is None:
            if self.prior is None:
                return {}
            return {k: float(np.exp(v)) if k in LOG_PARAMS else float(v)
                    for k, v in self.prior.mean.items()}
        if isinstance(self.start, RockParameters):
            s = self.start
            out = {"f_mat": s.f_mat, "e0_min": s.e0_min, "alpha": s.alpha}
            out.update({f"beta{i + 1}": b for i, b in enumerate(s.beta)})
            if s.selection == "lognormal":
                out.update({k: getattr(s, k) for k in STRENGTH_NAMES})
            if self.appearance == "vsi" and s.progeny == "t10":
                out.update({k: getattr(s, k) for k in VSI_NAMES})
            return out
        return {k: float(v) for k, v in self.start.items()}

    def problem(self, cuts: Sequence[BeltCut],
                vary: Sequence[str] | None = None) -> CalibrationProblem:
        """The objective of these cuts under this calibrator's settings (for benchmarks)."""
        space = ParameterSpace.build(self.vary if vary is None else vary, self.appearance,
                                     self.bounds, self._start_values(), self.beta_sum_one,
                                     self.selection)
        return CalibrationProblem(list(cuts), space, self.appearance, self.energy_source,
                                  self.impacts)

    def _precheck(self, cuts: Sequence[BeltCut]) -> tuple[list[str], list[str]]:
        """Messages and parameters to hold because the data cannot identify them."""
        def held(name: str) -> float:
            return ParameterSpace.build([name], self.appearance, self.bounds,
                                        self._start_values(),
                                        selection=self.selection).fixed[name]

        return precheck(cuts, self.vary, self.no_breakage_tol_pct, self.selection, held,
                        "the prior's centre" if self.prior is not None else
                        "the start value; default: the Table 3 median")

    # ------------------------------------------------------------------ search
    def _local(self, prob: Any, z0: NDArray[np.float64], max_iterations: int = 50,
               tol: float = 1e-8, steps: tuple[float, ...] = JACOBIAN_STEPS,
               cycles: int = 1) -> LocalFit:
        return local_fit(prob.residuals_many, z0, prob.space.z_bounds,
                         max_iterations=max_iterations, tol=tol, steps=steps, cycles=cycles,
                         lean=not getattr(getattr(prob, "prob", prob), "batchable", True))

    def _search(self, prob: Any) -> tuple[NDArray[np.float64], int, bool]:
        if self.optimizer == "de":
            return de_search(prob, self._local, self.seed)
        return multistart(prob, n_starts=self.n_starts, n_candidates=self.n_candidates,
                          seed=self.seed)

    _jacobian = staticmethod(jacobian)

    # ------------------------------------------------------------------ fit
    def fit(self, cuts: Sequence[BeltCut]) -> Calibrator:
        """Calibrate on ``cuts`` (two or more speeds for a full fit); returns ``self``."""
        t0 = time.perf_counter()
        cuts = list(cuts)
        if not cuts:
            raise InputError("no belt cuts to calibrate on", field="cuts")
        messages, hold = self._precheck(cuts)
        prob = self.problem(cuts, [n for n in self.vary if n not in hold])
        if not prob.space.names:
            raise InputError("nothing to fit: every parameter is held", field="vary")
        names = prob.space.names
        sensitivity = sensitivity_pct(prob, self.prior, messages)
        post = Posterior(prob, self.prior, 1.0)
        z, n_starts, success = self._search(post)
        prob.fine_weight, note = fine_weight(prob, z)
        messages += note
        res = prob.residuals(z)
        n, p = res.size, z.size
        dof = n - p
        if self.prior is not None or note:  # refine: the prior weighted by the scatter
            post.sigma_pct = max(float(np.sqrt(res @ res / max(dof, 1))), MIN_RESIDUAL_SD_PCT)
            refined = self._local(post, z, 50, 1e-9, JACOBIAN_STEPS, REFINE_CYCLES)
            z, success = np.asarray(refined.x), success and bool(refined.success)
            res = prob.residuals(z)
        values = prob.space.values(z)
        jac = self._jacobian(prob, z)
        precision = self.prior.precision(names) if self.prior is not None else None
        cov_z, se_z, s2 = laplace_covariance(jac, res, dof, precision, names, messages)
        stderr = prob.space.natural_stderr(z, se_z)
        if prob.space.beta_sum_one:  # beta4 = 1 - beta1 - beta2 - beta3: delta method
            g = np.array([-1.0 if nm in ("beta1", "beta2", "beta3") else 0.0 for nm in names])
            if g.any():
                ok = bool(np.all(np.isfinite(se_z[g != 0])))
                stderr["beta4"] = float(np.sqrt(max(float(g @ cov_z @ g), 0.0))) if ok \
                    else float("inf")
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov_z / np.outer(se_z, se_z)
        prior_sd = prior_sd_z(self.prior, names)
        prior_mean = [self.prior.mean.get(nm, np.nan) if self.prior is not None else np.nan
                      for nm in names]
        det = {nm: identify.parameter_determination(nm, float(z[k]), float(se_z[k]),
                                           float(prior_sd[k]), float(prior_mean[k]))
               for k, nm in enumerate(names)}
        diag = diagnose(prob, z, det, corr, dof)
        messages += diag[0]
        finite = bool(np.all(np.isfinite(cov_z)))
        cov64 = np.asarray(cov_z, dtype=np.float64)
        directions = identify.principal_directions(names, cov64, prior_sd) if finite else []
        derived = identify.breakage_quantities(prob, z, cov64, prior_sd) if finite else []
        labels = unique_labels(cuts)
        resm = prob.residual_matrix(z)
        resd = {lab: np.where(prob.masks[i], resm[i], np.nan) for i, lab in enumerate(labels)}
        rms = dict(zip(labels, (float(v) for v in prob.rms_per_cut(z)), strict=True))
        rock, app = rock_and_appearance(values, self.appearance, name="calibrated",
                                        selection=self.selection)
        self.appearance_: Appearance | None = app if app is not None else (
            CubicAppearance(rock.beta) if self.appearance == "cubic" else None)
        all_names = SELECTION_MODEL_NAMES[self.selection] + (
            "beta1", "beta2", "beta3", "beta4") + (
            APPEARANCE_NAMES[self.appearance] if self.appearance != "cubic" else ())
        loose = loose_parameters(post, z, [n for n in names if identify.stored_label(
            det[n].shrinkage) == "cuts"], values, float(np.sqrt(s2)) if s2 >= 0 else np.nan)
        messages += loose_messages(loose)
        sources = identify.parameter_sources(all_names, det, prob.space.beta_sum_one, loose)
        if self.selection == "lognormal":  # Eq. 1's values are unused: never a prior's
            sources.update(dict.fromkeys(("f_mat", "e0_min", "alpha"), "held"))
        stored = STORED_APPEARANCE.get(self.appearance, rock.progeny)
        self.params_ = modelled_rock(rock, stored, tuple(
            (k, values[k]) for k in APPEARANCE_NAMES[self.appearance]) if stored in
            APPEARANCE_MODELS else tuple((k, getattr(rock, k)) for k in PROGENY_MODELS[stored]),
            tuple((k, getattr(rock, k)) for k in SURFACE_NAMES), check_sources(sources),
            tuple((k, getattr(rock, k)) for k in STRENGTH_NAMES)
            if self.selection == "lognormal" else ())
        self.stderr_ = {nm: stderr.get(nm, float("nan")) for nm in all_names}
        held = {nm: values[nm] for nm in all_names if nm not in names}
        self.result_ = CalibrationResult(
            objective=float(res @ res), residuals=resd, rms_pct=rms,
            rms_total_pct=float(np.sqrt(np.mean(resm[prob.masks] ** 2))) if n
            else float("nan"),
            messages=tuple(messages), varied=names, held=held,
            values={nm: values[nm] for nm in all_names}, correlation=corr,
            train_tip_speeds_m_s=tuple(sorted({c.tip_speed_m_s for c in cuts})),
            n_residuals=n, n_starts=n_starts, n_evaluations=prob.n_evaluations,
            elapsed_s=time.perf_counter() - t0, success=success, optimizer=self.optimizer,
            sieves_mm=prob.grid.sieves.copy(), z=np.asarray(z, dtype=float).copy(),
            cov_z=np.asarray(cov_z), residual_sd_pct=float(np.sqrt(s2)) if np.isfinite(s2)
            else float("nan"), at_bound=diag[1], poorly_determined=diag[2],
            sensitivity_pct=sensitivity,
            prior=self.prior.describe(self.selection) if self.prior else "none",
            determination=det, directions=tuple(directions), derived=tuple(derived),
            sources=dict(self.params_.param_sources))
        self.space_, self._problem = prob.space, prob
        self._band_models: dict[tuple[Any, ...], VSICrusher] = {}  # drawn machines, reused
        self.uncertainty_: ParameterUncertainty | None = None
        if np.all(np.isfinite(cov_z)) and np.isfinite(s2):
            # the bands draw from the Laplace covariance corrected by importance sampling
            band_post = Posterior(prob, self.prior, float(np.sqrt(s2)))
            cov_band, _ess, band_notes = band_covariance(band_post, z, np.asarray(cov_z, float),
                                                         s2, prob.space.z_bounds, self.seed)
            self.result_ = replace(self.result_, messages=(*self.result_.messages,
                                                           *band_notes))
            self.uncertainty_ = ParameterUncertainty.from_arrays(names, z, cov_band,
                                                                 float(np.sqrt(s2)))
            self.params_ = replace(self.params_, uncertainty=self.uncertainty_)
        return self

    # ------------------------------------------------------------------ use
    def _check_fitted(self) -> None:
        if not hasattr(self, "params_"):
            raise InputError("the calibrator is not fitted yet: call fit(cuts) first",
                             field="params_")

    def crusher(self, rotor_radius_m: float, tip_speed_m_s: float) -> VSICrusher:
        """The calibrated model as a :class:`~vsikit.vsi.VSICrusher`."""
        self._check_fitted()
        return VSICrusher(rotor_radius_m, tip_speed_m_s, self.params_,
                          energy_source=self.energy_source, appearance=self.appearance_,
                          impacts=self.impacts)

    def prediction_bands(self, feed: PSD, tip_speeds_m_s: Sequence[float], rotor_radius_m: float,
                         *, level: float = BAND_LEVEL, n_draws: int = N_DRAWS,
                         seed: int | None = None) -> list[dict[str, Any]]:
        """90 % (``level``) bands of P20/P50/P80 and the passing curve at each tip speed.

        See :mod:`vsikit.vsi.bands` for the method; ``seed`` defaults to the fit's seed.
        """
        self._check_fitted()
        if self.uncertainty_ is None:
            raise InputError("this fit has no finite covariance (no degrees of freedom "
                             "left): no prediction band", field="uncertainty")
        fitted, space = dict(self.result_.values), self.space_
        bounds = dict(zip(space.names, space.bounds, strict=True))

        def make(drawn: Mapping[str, float]) -> VSICrusher:
            key = (rotor_radius_m, *sorted(drawn.items()))  # the same seed: the same draws
            if key in self._band_models:
                return self._band_models[key]
            values = dict(fitted)
            values.update({k: float(np.clip(v, *bounds[k])) if k in bounds else v
                           for k, v in drawn.items()})  # draws stay inside the bounds
            if space.beta_sum_one:
                values["beta4"] = 1.0 - values["beta1"] - values["beta2"] - values["beta3"]
            model = self._band_models[key] = self._problem.crusher(values, rotor_radius_m)
            return model

        def products(drawn: Mapping[str, NDArray[np.float64]], grid: Any,
                     feed_fractions: NDArray[np.float64], speeds: NDArray[np.float64]
                     ) -> NDArray[np.float64] | None:
            clipped = {k: np.clip(v, *bounds[k]) if k in bounds else v
                       for k, v in drawn.items()}  # as make() clips each draw
            return draw_products(self._problem, clipped, rotor_radius_m, feed_fractions, speeds)

        return prediction_bands(self.crusher(rotor_radius_m, float(tip_speeds_m_s[0])), feed,
                                tip_speeds_m_s, self.uncertainty_, level=level,
                                n_draws=n_draws, seed=self.seed if seed is None else seed,
                                make_crusher=make, products=products)

    def predict(self, feed: PSD, tip_speed_m_s: float, rotor_radius_m: float) -> PSD:
        """Predicted product PSD of ``feed`` at a tip speed (m/s) and rotor radius (m)."""
        return self.crusher(rotor_radius_m, tip_speed_m_s).product(feed).renamed(
            f"predicted {tip_speed_m_s:g} m/s")
