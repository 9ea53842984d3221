"""The bundled synthetic sites: relations that hold however the sites are regenerated.

Each site's notes name the Table 3 row that made its cuts (Eq. 1 with vsikit's t-family
progeny and surface breakage, as the material database predicts the row). Fitted with
the calibrator's default model (the log-normal strength with the VSI progeny, what
``vsikit calibrate`` fits) and with Eq. 1 and the same progeny, the held-out speed is
predicted within the limits below; fitted with Eq. 1 and the thesis's cubic, the fines
are missed by several %-points (why the cubic is no longer the default). Fitted with
Eq. 1 and the VSI progeny, with the prior ``vsikit calibrate``
uses (the database's rocks without the site's Table 3 source row), every parameter the
cuts determine (labelled ``cuts`` as the database stores it: posterior SD / prior SD at
most 0.8 and a factor-2 change moves the fit beyond the noise) has the truth inside its
interval, every value taken from the prior is said to be (f_mat always is), the
quantities the cuts fix directly (feed share selected for breakage, energy breaking half
of the class seen half broken) hold the truth's values inside their intervals, and the
held-out speed is predicted within the issue's limits of the noise-free truth (5 % on
P50/P80, 8 % on P20), which lies inside the 90 % band (widened like the intervals). One
site is one draw: with a dozen 90 % intervals one or two miss by chance (the recovery test
measures the coverage over 20 draws), so here the reported 90 % intervals and bands are
widened to 99 % (x 2.576 / 1.645 in the fitted space).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.breakage.params import thesis_table3
from vsikit.calibration import Calibrator, load_site, validate
from vsikit.calibration.identify import LOG, LOGIT_PCT, Z_LEVEL, Transform, breakage_quantities
from vsikit.calibration.parameters import LOG_PARAMS, VSI_NAMES
from vsikit.calibration.prior import site_prior
from vsikit.vsi import VSICrusher
from vsikit.vsi.energy import energy_source

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sites"
SITES = ("diabase_one_feed", "porphyry_unique_feeds")
IDENTITY: Transform = (float, float)


def _inside_99(value: float, interval: tuple[float, float], truth: float,
               transform: Transform) -> bool:
    """``truth`` inside the 90 % ``interval`` (symmetric in ``transform``) widened to 99 %."""
    fwd, inv = transform
    t, lo, hi = fwd(value), fwd(interval[0]), fwd(interval[1])
    k = 2.5758 / Z_LEVEL
    return inv(t - k * (t - lo)) <= truth <= inv(t + k * (hi - t))


def _truth(notes: str) -> RockParameters:
    m = re.search(r"true f_mat ([\d.]+), E0_min ([\d.]+), alpha ([\d.]+)", notes)
    assert m, notes
    label = re.search(r"generated from Table 3 (.+?);", notes)
    assert label, notes
    row = next(r.params for r in thesis_table3() if r.label == label.group(1))
    assert (row.f_mat, row.e0_min, row.alpha) == tuple(float(g) for g in m.groups())
    return row


def _fit(site_name: str, tmp_path_factory, **model: str):
    site = load_site(EXAMPLES / site_name / "site.toml")
    db = str(tmp_path_factory.mktemp("db") / "rocks.sqlite")
    cal = Calibrator(seed=site.seed or 0, prior=site_prior(site, db), **model)
    return site, validate(site.cuts, site.train_tip_speeds_m_s, cal)


@pytest.fixture(scope="module", params=SITES)
def fitted(request, tmp_path_factory):
    """Eq. 1 with the VSI progeny: the truth's own model, so its values can be compared."""
    return _fit(request.param, tmp_path_factory, selection="eq1", appearance="vsi")


@pytest.fixture(scope="module", params=SITES)
def fitted_default(request, tmp_path_factory):
    """The calibrator's default model, as ``vsikit calibrate`` fits the site."""
    return _fit(request.param, tmp_path_factory)


def test_what_the_cuts_determine_holds_the_truth(fitted) -> None:
    site, val = fitted
    res, true = val.calibrator.result_, _truth(site.notes)
    det = res.determination
    assert set(det) >= {"f_mat", "e0_min", "alpha"}
    from_cuts = [k for k in ("f_mat", "e0_min", "alpha") if res.sources[k] == "cuts"]
    # With the DEM spread each quantile selects almost like a step: two-speed cuts fix the
    # energy that breaks a class (the derived quantities below, all from the cuts), not
    # f_mat, and E0_min trades with alpha along it; f_mat is stored as the prior's.
    assert res.sources["f_mat"] == "prior", res.sources
    for k in from_cuts:
        d = det[k]
        tf = LOG if k in LOG_PARAMS else IDENTITY
        assert _inside_99(d.value, d.interval, getattr(true, k), tf), (k, d)
    for k, d in det.items():
        assert d.interval[0] < d.value < d.interval[1]
        if d.source == "prior":
            assert any(m.startswith(f"{k} = ") and "comes from the prior" in m
                       for m in res.messages), k
    # the derived quantities at the true parameters fall inside the reported intervals
    prob = val.calibrator.problem([c for c in site.cuts
                                   if c.tip_speed_m_s in val.train_speeds_m_s])
    z_true = prob.space.to_z({**res.values, "f_mat": true.f_mat, "e0_min": true.e0_min,
                              "alpha": true.alpha,
                              **{k: getattr(true, k) for k in VSI_NAMES if k in res.values}})
    p = len(z_true)
    at_truth = breakage_quantities(prob, z_true, np.zeros((p, p)), np.full(p, np.nan),
                                   reference_z=res.z)
    assert len(res.derived) == len(at_truth) >= 3
    for fit_q, true_q in zip(res.derived, at_truth, strict=True):
        tf = LOG if "J/kg" in fit_q.name else LOGIT_PCT
        assert _inside_99(fit_q.value, fit_q.interval, true_q.value, tf), (fit_q, true_q.value)
        assert fit_q.source == "cuts", fit_q


def test_held_out_speed_within_the_issue_limits_of_the_noise_free_truth(fitted) -> None:
    _held_out_within_limits(*fitted)


def test_the_default_model_predicts_the_held_out_speed_as_well(fitted_default) -> None:
    _held_out_within_limits(*fitted_default)


def _held_out_within_limits(site, val) -> None:
    true = _truth(site.notes)
    (held,) = val.held_out
    cut = next(c for c in site.cuts if c.label == held.label)
    truth = VSICrusher(cut.rotor_radius_m, cut.tip_speed_m_s, true,
                       energy_source=energy_source()).product(cut.feed)
    for x, tol in ((20, 0.08), (50, 0.05), (80, 0.05)):
        assert held.predicted_mm[f"P{x}"] == pytest.approx(truth.pxx_mm(x), rel=tol), x
        band = held.band_mm[f"P{x}"]  # the 90 % band, widened to 99 % as the intervals are
        assert _inside_99(held.predicted_mm[f"P{x}"], band, truth.pxx_mm(x), LOG), (x, band)


@pytest.mark.parametrize("site_name", SITES)
def test_the_default_model_gets_the_fines_the_cubic_misses(site_name, tmp_path_factory
                                                           ) -> None:
    """The sites' products carry 4 - 7 % below 0.063 mm; the default model predicts the
    held-out cut's within 1.1 %-points of the noise-free truth, thesis Eq. 2's cubic
    (with Eq. 1) misses it by more than 2.5 %-points (measured -3.6 and -4.3)."""
    site, val = _fit(site_name, tmp_path_factory)
    _, cubic = _fit(site_name, tmp_path_factory, selection="eq1", appearance="cubic")
    (held,) = val.held_out
    cut = next(c for c in site.cuts if c.label == held.label)
    truth = VSICrusher(cut.rotor_radius_m, cut.tip_speed_m_s, _truth(site.notes),
                       energy_source=energy_source()).product(cut.feed)
    assert 3.5 < truth.filler_pct < 8.0
    assert abs(val.predictions[held.label].filler_pct - truth.filler_pct) < 1.1
    assert cubic.predictions[held.label].filler_pct < truth.filler_pct - 2.5
