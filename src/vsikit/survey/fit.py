"""Fit every unit of a plant to a reconciled survey and write the fitted plant file.

Screens and crushers are fitted by :mod:`vsikit.survey.fit_units`; a VSI as
``vsikit calibrate`` does, with :class:`vsikit.calibration.Calibrator` on one belt cut
made of the VSI's reconciled feed and product at the surveyed tip speed. One speed
hardly separates f_mat from E0_min (with both varied the synthetic hard-rock survey
gives f_mat 0.52 +- 0.56 against a true 0.8), so by default E0_min alone is fitted, f_mat, alpha
and the appearance staying at the plant file's values; ``fit_f_mat`` fits both. The
calibrator's estimate then starts the survey-weighted fit of
:mod:`vsikit.survey.fit_units`, whose sandwich standard errors carry the reconciliation's
correlated errors (the calibrator's own assume independent residuals). Splitters
take their reconciled fractions and each feed its reconciled rate and PSD. The fitted
plant is then solved and compared with the reconciled streams: the largest flow
deviation (% of the plant feed) and % passing deviation (%-points) are reported
against the stated tolerances.

Examples
--------
>>> from vsikit.survey import example_survey, reconcile
>>> fit = fit_survey(reconcile(example_survey(seed=1)))
>>> sorted(fit.units), fit.check["within_tolerance"]
(['screen', 'vsi'], True)
>>> round(fit.units["vsi"].values["e0_min"], 1)  # the example plant has 15.45
15.7
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from vsikit.calibration import DEFAULT_BOUNDS, BeltCut, Calibrator
from vsikit.errors import InputError
from vsikit.plant.flowsheet import Flowsheet
from vsikit.plant.solver import solve
from vsikit.plant.units import FeedSource, Screen, VSIUnit, WhitenCrusher
from vsikit.psd.distribution import PSD
from vsikit.survey.fit_units import (
    UnitFit,
    check_grid,
    fit_crusher,
    fit_model,
    fit_screen,
    unit_streams,
)
from vsikit.survey.network import survey_classes
from vsikit.survey.plantfile import write_plant_file
from vsikit.survey.result import Reconciliation

#: Stated tolerances of the fitted plant against the reconciled survey: flows within 2 %
#: of the plant feed, cumulative % passing within 4 %-points at every sieve of every
#: determined stream. With the default error model the reconciled % passing has SDs up
#: to about 1.5 - 1.7 %-points on the example surveys, so 4 %-points is about 2.5 SD at
#: the worst of a few hundred values: a larger deviation is a model that misfits.
TOLERANCE_TPH_PCT = 2.0
TOLERANCE_PASSING_PCT = 4.0
#: A fitted plant outside the stated tolerances is still consistent with the survey when
#: every deviation is within this many standard deviations of its reconciled value: over
#: the ~135 determined values of the example surveys, a model that is right (the survey's
#: own generator, seeds 0 - 9) deviates by at most 3.6 SD, and 4 SD passes by chance with
#: a probability of about 1 % over that many independent values.
CONSISTENT_SD = 4.0
#: Floors of the reconciled SDs in that test (% of the feed, %-points), so that a value
#: the reconciliation fixed exactly does not make any deviation infinitely many SDs.
SD_FLOOR_TPH_PCT, SD_FLOOR_PASSING_PCT = 0.1, 0.1


@dataclass(frozen=True, eq=False)
class SurveyFit:
    """Fitted units, the fitted flowsheet and how well it reproduces the survey."""

    reconciliation: Reconciliation
    units: dict[str, UnitFit]
    flowsheet: Flowsheet
    check: dict[str, Any]
    messages: tuple[str, ...]

    def parameter_frame(self) -> pd.DataFrame:
        """One row per fitted parameter: value, SE and 90 % interval."""
        rows = []
        for f in self.units.values():
            items = [(k, v, f.stderr[k]) for k, v in f.values.items()]
            items += [(k, v, s) for k, (v, s) in f.derived.items()]
            for k, v, s in items:
                rows.append({"unit": f.unit, "type": f.type_name, "parameter": k, "value": v,
                             "SE": s, "90 % low": v - 1.645 * s, "90 % high": v + 1.645 * s})
        return pd.DataFrame(rows)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON."""
        return {"survey": self.reconciliation.survey.name,
                "units": {k: f.to_dict() for k, f in self.units.items()},
                "check": self.check, "messages": list(self.messages)}

    def write(self, path: str | Path) -> Path:
        """Write the fitted plant file."""
        sv = self.reconciliation.survey
        note = (f"Plant fitted by vsikit survey fit to '{sv.name}'"
                + (" (SYNTHETIC survey data)" if sv.synthetic else "") +
                f".\nFitted units: {', '.join(self.units) or 'none'}; feeds and splitters "
                "set to their reconciled values.")
        return write_plant_file(self.flowsheet, path, note)


def fit_vsi(rec: Reconciliation, name: str, seed: int = 0, fit_f_mat: bool = False
            ) -> UnitFit:
    """Fit a VSI's E0_min (and with ``fit_f_mat`` its f_mat) to its reconciled feed and
    product, one belt cut for :class:`~vsikit.calibration.Calibrator`; a VSI that selects
    by a log-normal strength gets its ``e50_kj_kg`` fitted instead (and ``strength_sd``
    with ``fit_f_mat``)."""
    check_grid(rec)
    unit = rec.survey.flowsheet.units[name]
    assert isinstance(unit, VSIUnit)
    grid = rec.survey.flowsheet.grid
    ins, outs = unit_streams(rec, name)
    feed_m = np.sum([_plant_classes(rec, s) for s in ins], axis=0)
    prod_m = _plant_classes(rec, outs["product"])
    cut = BeltCut(unit.tip_speed_m_s, unit.rotor_radius_m,
                  PSD.from_mass(grid, np.maximum(feed_m, 0.0)),
                  PSD.from_mass(grid, np.maximum(prod_m, 0.0)),
                  label="survey", feed_rate_tph=float(feed_m.sum()))
    crusher = unit.crusher
    lognormal = crusher.rock.selection == "lognormal"
    level, spread = ("e50_kj_kg", "strength_sd") if lognormal else ("e0_min", "f_mat")
    names: tuple[str, ...] = (spread, level) if fit_f_mat else (level,)
    cal = Calibrator(vary=names, start=crusher.rock, energy_source=crusher.energy_source,
                     impacts=unit.impacts, seed=seed, selection=crusher.rock.selection,
                     appearance="vsi" if crusher.rock.progeny == "t10" else "cubic",
                     ).fit([cut])
    notes = list(cal.result_.messages)
    if not fit_f_mat:
        notes.insert(0, f"one survey is one tip speed: {spread} is held at the plant file's "
                     f"{getattr(crusher.rock, spread):g} and {level} is fitted (fit_f_mat "
                     "fits both)")
    # the calibrator's multi-start finds the minimum; the survey-weighted refit gives
    # standard errors that carry the reconciliation's (correlated) errors
    x0 = [float(getattr(cal.params_, k)) for k in names]
    lo = [DEFAULT_BOUNDS[k][0] for k in names]
    hi = [DEFAULT_BOUNDS[k][1] for k in names]

    def build(x: np.ndarray) -> VSIUnit:
        changes: dict[str, Any] = dict(zip(names, map(float, x), strict=True))
        return dataclasses.replace(unit, **changes)

    x, se, rms = fit_model(rec, unit, x0, (lo, hi), ("product",), build)
    values = dict(zip(names, map(float, x), strict=True))
    stderr = dict(zip(names, map(float, se), strict=True))
    settings = {f"{name}.{k}": v for k, v in values.items()}
    return UnitFit(name, unit.type_name, values, stderr, settings,
                   rms_sd=rms,
                   messages=tuple(f"{name}: {m}" for m in notes))


def _plant_classes(rec: Reconciliation, stream: str) -> np.ndarray:
    m = rec.class_tph[rec.network.streams.index(stream)]
    return np.concatenate([[m[0] + m[1]], m[2:]])


def fit_survey(rec: Reconciliation, units: Sequence[str] | None = None, *, seed: int = 0,
               fit_f_mat: bool = False, tolerance_tph_pct: float = TOLERANCE_TPH_PCT,
               tolerance_passing_pct: float = TOLERANCE_PASSING_PCT) -> SurveyFit:
    """Fit the screens, jaw and cone crushers and VSIs of the surveyed plant.

    Parameters
    ----------
    rec:
        A reconciled survey (sieved on the plant grid's sieves).
    units:
        Units to fit (default: every screen, crusher and VSI whose streams the survey
        determines).
    seed:
        Seed of the VSI calibration's multi-start search.
    fit_f_mat:
        Fit the VSIs' f_mat as well as E0_min.
    tolerance_tph_pct, tolerance_passing_pct:
        Stated tolerances of the fitted plant against the reconciled streams.
    """
    check_grid(rec)
    fs = rec.survey.flowsheet
    fittable = [n for n, u in fs.units.items() if isinstance(u, Screen | WhitenCrusher | VSIUnit)]
    chosen = list(units) if units is not None else fittable
    messages: list[str] = []
    fits: dict[str, UnitFit] = {}
    for name in chosen:
        if name not in fittable:
            raise InputError(f"cannot fit unit {name!r}: fittable units are "
                             + ", ".join(fittable), field="--unit")
        ins, outs = unit_streams(rec, name)
        missing = [s for s in (*ins, *outs.values()) if not all(rec.observability[s])]
        if missing:
            messages.append(f"{name} not fitted: the survey does not determine "
                            + ", ".join(missing) + " (sample them)")
            continue
        unit = fs.units[name]
        if isinstance(unit, Screen):
            fits[name] = fit_screen(rec, name)
        elif isinstance(unit, WhitenCrusher):
            fits[name] = fit_crusher(rec, name)
        else:
            fits[name] = fit_vsi(rec, name, seed, fit_f_mat)
        messages.extend(fits[name].messages)
    fitted = _fitted_flowsheet(rec, fits, messages)
    check = compare(rec, fitted, tolerance_tph_pct, tolerance_passing_pct)
    return SurveyFit(rec, fits, fitted, check, tuple(messages))


def _fitted_flowsheet(rec: Reconciliation, fits: dict[str, UnitFit], messages: list[str]
                      ) -> Flowsheet:
    fs = rec.survey.flowsheet
    settings: dict[str, Any] = {}
    for f in fits.values():
        settings.update(f.settings)
    for name, (fractions, _) in rec.split_fractions().items():
        settings[f"{name}.fractions"] = [min(max(v, 0.0), 1.0) for v in fractions]
    fitted = fs.with_settings(settings)
    feeds = []
    for name in fs.feed_units:
        unit = fitted.units[name]
        stream = fs.outlets(name)[0].stream_name
        flow_obs, psd_obs = rec.observability[stream]
        if not isinstance(unit, FeedSource) or not flow_obs:
            messages.append(f"feed {name}: rate not determined by the survey; kept from the "
                            "plant file")
            continue
        if not psd_obs:
            messages.append(f"feed {name}: PSD not determined by the survey; the plant file's "
                            "curve is kept, with the reconciled rate")
            feeds.append(dataclasses.replace(unit, rate_tph=rec.tph(stream)))
            continue
        passing = np.clip(np.maximum.accumulate(rec.passing_pct(stream)), 0.0, 100.0)
        passing[-1] = 100.0
        feeds.append(FeedSource(name=name, rate_tph=rec.tph(stream),
                                sieves_mm=tuple(rec.survey.sieves_mm),
                                passing_pct=tuple(float(v) for v in passing),
                                moisture_pct=unit.moisture_pct))
    return fitted.with_units(*feeds) if feeds else fitted


def compare(rec: Reconciliation, fs: Flowsheet, tolerance_tph_pct: float,
            tolerance_passing_pct: float) -> dict[str, Any]:
    """Solve ``fs`` and compare every determined stream with the reconciled survey.

    ``within_tolerance``: every deviation within the stated tolerances.
    ``within_errors``: every deviation within :data:`CONSISTENT_SD` reconciled SDs
    (``max_tph_dev_sd``, ``max_passing_dev_sd``). ``consistent``: converged and either of
    the two; a fitted plant that is neither misfits the survey.
    """
    res = solve(fs)
    sieves = rec.survey.sieves_mm
    worst_q, worst_p, z_q, z_p = 0.0, 0.0, 0.0, 0.0
    per_stream = {}
    for name, sr in res.streams.items():
        flow_obs, psd_obs = rec.observability[name]
        dq = 100.0 * abs(sr.tph - rec.tph(name)) / rec.feed_tph if flow_obs else float("nan")
        dp = float("nan")
        if flow_obs:
            sd_q = max(100.0 * rec.tph_sd(name) / rec.feed_tph, SD_FLOOR_TPH_PCT)
            worst_q, z_q = max(worst_q, dq), max(z_q, dq / sd_q)
        if psd_obs and sr.tph > 0:
            m = survey_classes(sr.stream, sieves)
            sim = 100.0 * np.cumsum(m[::-1])[:-1] / m.sum()
            dev = np.abs(sim - rec.passing_pct(name))
            dp = float(np.max(dev))
            sd_p = np.maximum(rec.passing_sd_pct(name), SD_FLOOR_PASSING_PCT)
            worst_p, z_p = max(worst_p, dp), max(z_p, float(np.max(dev / sd_p)))
        per_stream[name] = {"tph_dev_pct_of_feed": dq, "passing_dev_pct": dp}
    within = bool(res.converged and worst_q <= tolerance_tph_pct
                  and worst_p <= tolerance_passing_pct)
    errors = bool(res.converged and max(z_q, z_p) <= CONSISTENT_SD)
    return {"converged": res.converged, "max_tph_dev_pct_of_feed": worst_q,
            "max_passing_dev_pct": worst_p, "tolerance_tph_pct": tolerance_tph_pct,
            "tolerance_passing_pct": tolerance_passing_pct, "within_tolerance": within,
            "max_tph_dev_sd": z_q, "max_passing_dev_sd": z_p, "consistent_sd": CONSISTENT_SD,
            "within_errors": errors, "consistent": within or errors, "streams": per_stream}
