"""The calibration objective (thesis Eq. 3) as a residual vector over belt cuts.

Residuals are simulated minus measured cumulative % passing at the grid sieves of
every training cut (percentage points), down to the finest sieve (0.063 mm: its passing
is the pan's share, the filler). Sieves above a cut's top size, where feed and product
both pass 100 %, carry no information and are left out. The sum of squares of these
residuals is thesis Eq. 3 (generalised to any number of cuts).

At the fine end a few %-points pass, so a miss of half the filler weighs no more in
Eq. 3 than a 2 %-point miss at 8 mm. Each sieve below :data:`FINE_LIMIT_MM` therefore
adds a **log-ratio row**

    FINE_LOG_SCALE_PCT * ln((sim + FINE_FLOOR_PCT) / (meas + FINE_FLOOR_PCT))

(%-point equivalents). Sieving noise is about 1 %-point at the coarse sieves but relative
at the fine end (about 10 % of a few % passing: the washed fines of a sample), so one unit
of log ratio counts as 10 %-points: a 10 % relative miss of the filler weighs as much as a
1 %-point miss at a coarse sieve. The floor keeps a sieve passing nearly nothing from
dominating. Where a site's fine end scatters more than that (fines weighed roughly, or
noise of absolute %-points on a few % passing), :func:`fine_weight` down-weights the fine
rows to the passing rows' scatter when they scatter clearly more (:func:`fine_weight`): two
variance components, estimated from the fit's residuals (feasible weighted least
squares), never weighted up.

>>> round(float(fine_rows(np.array([5.5]), np.array([5.0]))[0]), 2)
0.91
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.appearance import (
    Appearance,
    CubicAppearance,
    EnergyT10Appearance,
    T10Appearance,
)
from vsikit.breakage.params import RockParameters
from vsikit.calibration.f_quantile import f_quantile
from vsikit.calibration.parameters import STRENGTH_NAMES, VSI_NAMES, ParameterSpace
from vsikit.calibration.prior import Prior
from vsikit.calibration.site import BeltCut
from vsikit.errors import InputError
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.energy import AnalyticEnergy, EnergySource
from vsikit.vsi.modes import ChamberSettings, ChamberVSI

#: A sieve passing at least this % in both feed and product is above the top size.
FULL_PASSING_PCT = 99.95
#: Sieves below this size (mm) get a log-ratio residual row as well.
FINE_LIMIT_MM = 0.5
#: %-point equivalent of one unit of log-ratio at the fine sieves.
FINE_LOG_SCALE_PCT = 10.0
#: Floor (%-points) added to both passings in the log ratio.
FINE_FLOOR_PCT = 0.25


def fine_rows(sim_pct: NDArray[np.float64], meas_pct: NDArray[np.float64]
              ) -> NDArray[np.float64]:
    """The fine end's log-ratio residuals (%-point equivalents) of passing values."""
    return FINE_LOG_SCALE_PCT * np.log((np.maximum(sim_pct, 0.0) + FINE_FLOOR_PCT)
                                       / (np.maximum(meas_pct, 0.0) + FINE_FLOOR_PCT))


def rock_and_appearance(values: dict[str, float], appearance: str, name: str = "",
                        selection: str = "eq1") -> tuple[RockParameters, Appearance | None]:
    """Rock parameters and (for t10) the appearance object from a value dict (under the
    ``"lognormal"`` selection the rock selects by its log-normal strength)."""
    beta = (values["beta1"], values["beta2"], values["beta3"], values["beta4"])
    own: dict[str, Any] = {"progeny": "t10", **{k: values[k] for k in VSI_NAMES}} \
        if appearance == "vsi" else {}
    if selection == "lognormal":
        own.update(selection="lognormal", **{k: values[k] for k in STRENGTH_NAMES})
    rock = RockParameters(values.get("f_mat", 0.0), values.get("e0_min", 0.0),
                          values.get("alpha", 0.0), beta, name=name, **own)
    if appearance in ("cubic", "vsi"):
        return rock, None
    if appearance == "t10e":
        return rock, EnergyT10Appearance(values["t10_max"], values["t10_rate"],
                                         values["t10_shape"])
    return rock, T10Appearance(values["t10"], values["t10_shape"])


@dataclass
class CalibrationProblem:
    """Residuals of a parameter vector against a set of belt cuts.

    Parameters
    ----------
    cuts:
        Training cuts (every cut on the same size grid).
    space:
        Varied parameters and their transform.
    appearance:
        ``"cubic"`` (thesis Eq. 2), ``"t10"`` or ``"t10e"`` (energy-dependent t10) over
        the stream, or ``"vsi"``: the rock's own t-family per impact and surface breakage.
    energy_source:
        Impact-energy source of the model.
    impacts:
        Number of impacts ``k``.
    """

    cuts: Sequence[BeltCut]
    space: ParameterSpace
    appearance: str = "cubic"
    energy_source: EnergySource = field(default_factory=AnalyticEnergy)
    impacts: int = 1
    n_evaluations: int = 0
    fine_weight: float = 1.0

    def __post_init__(self) -> None:
        if not self.cuts:
            raise InputError("no belt cuts to calibrate on", field="cuts")
        grid = self.cuts[0].product.grid
        if any(c.product.grid != grid for c in self.cuts):
            raise InputError("every cut must lie on the same size grid", field="cuts")
        self.grid = grid
        keys = sorted({(c.rotor_radius_m, c.cascade_pct, c.mode) for c in self.cuts})
        # one vectorised model call per rotor radius (and cascade share and chamber mode)
        self._groups = []
        for r, cascade, mode in keys:
            idx = [i for i, c in enumerate(self.cuts)
                   if (c.rotor_radius_m, c.cascade_pct, c.mode) == (r, cascade, mode)]
            feeds = np.array([self.cuts[i].feed.fractions for i in idx])
            speeds = np.array([self.cuts[i].tip_speed_m_s for i in idx])
            self._groups.append((r, ChamberSettings(cascade, mode), idx, feeds, speeds))
        self.measured_pct = np.array([c.product.passing_pct for c in self.cuts])
        feed_pct = np.array([c.feed.passing_pct for c in self.cuts])
        self.masks = (self.measured_pct < FULL_PASSING_PCT) | (feed_pct < FULL_PASSING_PCT)
        self.fine_masks = self.masks & (grid.sieves < FINE_LIMIT_MM)[None, :]
        self.n_residuals = int(self.masks.sum() + self.fine_masks.sum())
        self._batched: Any = None  # the batched model, built on first use (False: none)

    def crusher(self, values: dict[str, float], rotor_radius_m: float,
                tip_speed_m_s: float = 70.0) -> VSICrusher:
        """The model crusher for a set of parameter values."""
        rock, app = rock_and_appearance(values, self.appearance,
                                        selection=self.space.selection)
        if app is None and self.appearance == "cubic":
            app = CubicAppearance(rock.beta)
        return VSICrusher(rotor_radius_m, tip_speed_m_s, rock, energy_source=self.energy_source,
                          appearance=app, impacts=self.impacts)

    def simulated_pct(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Simulated cumulative % passing per cut, shape ``(n_cuts, n_sieves)``."""
        values = self.space.values(np.asarray(z, dtype=float))
        out = np.empty_like(self.measured_pct)
        for r, chamber, idx, feeds, speeds in self._groups:
            vsi = ChamberVSI(self.crusher(values, r), chamber)
            frac = vsi.product_fractions(self.grid, feeds, speeds)
            out[idx] = 100.0 * self.grid.passing(frac)
        self.n_evaluations += 1
        return out

    @property
    def batchable(self) -> bool:
        """Whether many vectors cost one model call (:mod:`.batched`), not one each."""
        if self._batched is None:
            from vsikit.calibration.batched import BatchedModel

            self._batched = BatchedModel.build(self) or False
        return self._batched is not False

    def simulated_pct_many(self, zs: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`simulated_pct` of every row of ``zs`` ``(k, d)``: ``(k, n_cuts, n_sieves)``,
        in one array expression where the model allows it (:mod:`.batched`)."""
        zs = np.atleast_2d(np.asarray(zs, dtype=float))
        if not self.batchable:
            return np.array([self.simulated_pct(z) for z in zs])
        self.n_evaluations += zs.shape[0]
        return self._batched.simulated_pct(zs)

    def residuals_many(self, zs: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`residuals` of every row of ``zs`` ``(k, d)``: ``(k, n_residuals)``."""
        sim = self.simulated_pct_many(zs)
        meas = self.measured_pct[None]
        return np.concatenate([(sim - meas)[:, self.masks],
                               self.fine_weight * fine_rows(sim[:, self.fine_masks],
                                                            meas[:, self.fine_masks])], axis=1)

    def residual_matrix(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Simulated minus measured passing (%-points) per cut and sieve; 0 off the masks."""
        return np.where(self.masks, self.simulated_pct(z) - self.measured_pct, 0.0)

    def residuals(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The residual vector (%-points): every informative sieve of every cut, then the
        fine sieves' log-ratio rows (:func:`fine_rows`)."""
        sim = self.simulated_pct(z)
        return np.concatenate([(sim - self.measured_pct)[self.masks],
                               self.fine_weight * fine_rows(sim[self.fine_masks],
                                                            self.measured_pct[self.fine_masks])])

    def objective(self, z: NDArray[np.float64]) -> float:
        """Thesis Eq. 3: the sum of squared residuals (%-points squared)."""
        r = self.residuals(z)
        return float(r @ r)

    def rms_per_cut(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """RMS residual (%-points) of each cut over its informative sieves."""
        res = self.residual_matrix(z)
        n = np.maximum(self.masks.sum(axis=1), 1)
        return np.sqrt((res**2).sum(axis=1) / n)


#: Under sieving noise (``vsikit.calibration.synthetic.sieving_sd_pct``) a fine row's SD is
#: ``10 (0.1 p + 0.05) / (p + 0.25)``: up to 1.5 x a coarse sieve's 1 %-point near
#: 0.25 % passing, and the passing rows at the fine sieves scatter less than 1 %-point.
FINE_NOMINAL_RATIO = 1.5
#: The fine rows are weighted down only when their mean square exceeds the passing rows'
#: by more than ``FINE_NOMINAL_RATIO**2`` times this quantile of the F distribution (so
#: sieving noise alone seldom reweights them).
FINE_SCATTER_LEVEL = 0.999


def fine_weight(prob: CalibrationProblem, z: NDArray[np.float64]) -> tuple[float, list[str]]:
    """The weight of the fine rows that gives them the passing rows' RMS at ``z`` when they
    scatter significantly more (F test at :data:`FINE_SCATTER_LEVEL`), else 1; and a note
    when it is below 1. The problem's own ``fine_weight`` is not changed."""
    sim = prob.simulated_pct(z)
    passing = (sim - prob.measured_pct)[prob.masks]
    fine = fine_rows(sim[prob.fine_masks], prob.measured_pct[prob.fine_masks])
    if passing.size == 0 or fine.size == 0:
        return 1.0, []
    s_p = max(float(np.sqrt(np.mean(passing**2))), MIN_RESIDUAL_SD_PCT)
    s_f = float(np.sqrt(np.mean(fine**2)))
    limit = FINE_NOMINAL_RATIO**2 * f_quantile(FINE_SCATTER_LEVEL, fine.size, passing.size)
    if (s_f / s_p) ** 2 <= limit:
        return 1.0, []  # within what sieving noise gives both: the nominal weight holds
    w = s_p / s_f
    return w, [f"the fine end scatters more than sieving noise: its log-ratio rows have an RMS "
               f"of {s_f:.3g} against {s_p:.3g} %-points on the passing rows, so they are "
               f"weighted {w:.3g} (each weighed as noisily as it scatters)"]


#: Floor of the residual standard deviation used to weight the prior (%-points).
MIN_RESIDUAL_SD_PCT = 0.05


class Posterior:
    """A problem's data residuals plus the prior's rows (one per varied parameter, weighted
    with the residual SD ``sigma_pct``, %-points), with the interface the search uses."""

    def __init__(self, prob: CalibrationProblem, prior: Prior | None, sigma_pct: float) -> None:
        self.prob, self.prior, self.sigma_pct = prob, prior, sigma_pct
        self.space = prob.space

    def residuals(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        r = self.prob.residuals(z)
        if self.prior is None:
            return r
        return np.concatenate([r, self.prior.rows(self.space.names, z, self.sigma_pct)])

    def residuals_many(self, zs: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`residuals` of every row of ``zs`` ``(k, d)``: ``(k, n_rows)``."""
        zs = np.atleast_2d(np.asarray(zs, dtype=float))
        r = self.prob.residuals_many(zs)
        if self.prior is None:
            return r
        return np.concatenate([r, self.prior.rows(self.space.names, zs, self.sigma_pct)],
                              axis=1)

    def objective(self, z: NDArray[np.float64]) -> float:
        r = self.residuals(z)
        return float(r @ r)
