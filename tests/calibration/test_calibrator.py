"""Calibrator: recovery of known parameters, determinism, identifiability messages."""

from __future__ import annotations

import numpy as np
import pytest

from vsikit.breakage import RockParameters
from vsikit.breakage.params import thesis_table3
from vsikit.calibration import BeltCut, Calibrator, synthetic_cuts
from vsikit.calibration.prior import table3_prior
from vsikit.errors import InputError
from vsikit.psd import RosinRammler
from vsikit.vsi import VSICrusher

SPEEDS = (69.0, 74.0, 79.0)
RADIUS = 0.255


def table3(site: str, top: float) -> RockParameters:
    """A Table 3 row with the cubic and no surface breakage: the model the default
    Calibrator fits (the rows themselves carry the t-family per impact and surface
    breakage since issue 19)."""
    row = next(r.params for r in thesis_table3() if r.site == site and r.top_size_mm == top)
    return row.with_values(progeny="cubic", surface_rate_kg_kj=0.0)


FEED = RosinRammler(7.0, 1.1).to_psd()


@pytest.mark.parametrize(("site", "top"), [("Ubbarp", 19.0), ("Kiruna", 10.0),
                                           ("Källered", 16.0)])
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("feed_noise", [0.0, 1.0])
def test_recovery_of_held_out_middle_speed(site: str, top: float, seed: int,
                                           feed_noise: float) -> None:
    """~1 %-point noise on the products (and on the feed) at three speeds; train low+high;
    predict the middle speed, compared with the true model product of the true feed."""
    rock = table3(site, top)
    cuts = synthetic_cuts(rock, FEED, SPEEDS, noise_pct=1.0, feed_noise_pct=feed_noise,
                          seed=seed)
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], cuts[2]])
    # training RMS near the noise level (not below it: no overfitting; not far above)
    assert 0.6 < cal.result_.rms_total_pct < 1.3
    pred = cal.predict(cuts[1].feed, SPEEDS[1], RADIUS)
    truth = VSICrusher(RADIUS, SPEEDS[1], rock).product(FEED)
    err = {x: abs(pred.pxx_mm(x) / truth.pxx_mm(x) - 1.0) for x in (20, 50, 80)}
    assert err[50] < 0.05 and err[80] < 0.05
    assert err[20] < 0.08


def test_noise_free_fit_reproduces_the_cuts() -> None:
    rock = table3("Kiruna", 10.0)
    cuts = synthetic_cuts(rock, FEED, SPEEDS, noise_pct=0.0, seed=0)
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], cuts[2]])
    assert cal.result_.rms_total_pct < 0.1
    # the objective: Eq. 3 over the cumulative passing plus the fine end's log-ratio rows
    cumulative = sum(float(np.nansum(r**2)) for r in cal.result_.residuals.values())
    assert cal.result_.objective == pytest.approx(
        cal.problem([cuts[0], cuts[2]]).objective(cal.result_.z))
    assert cal.result_.objective >= cumulative


def test_same_seed_same_parameters() -> None:
    cuts = synthetic_cuts(table3("Ubbarp", 19.0), FEED, SPEEDS, noise_pct=1.0, seed=4)
    a = Calibrator(appearance="cubic", selection="eq1", seed=3).fit([cuts[0], cuts[2]])
    b = Calibrator(appearance="cubic", selection="eq1", seed=3).fit([cuts[0], cuts[2]])
    assert a.params_ == b.params_
    assert a.stderr_ == pytest.approx(b.stderr_, nan_ok=True)


def test_stderr_and_result_fields() -> None:
    cuts = synthetic_cuts(table3("Ubbarp", 19.0), FEED, SPEEDS, noise_pct=1.0, seed=5)
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], cuts[2]])
    assert set(cal.result_.varied) == {"f_mat", "e0_min", "alpha", "beta2", "beta3"}
    assert np.isnan(cal.stderr_["beta1"])  # held, not estimated
    assert 0 < cal.stderr_["beta4"] < 10  # derived from beta2, beta3 (delta method)
    assert cal.stderr_["beta2"] > 0 and np.isfinite(cal.stderr_["beta2"])
    assert sum(cal.params_.beta) == pytest.approx(1.0)  # B(1) = 1 by default
    assert set(cal.result_.rms_pct) == {"69 m/s", "79 m/s"}


def test_one_cut_holds_alpha_and_says_so() -> None:
    rock = table3("Kiruna", 10.0)
    cuts = synthetic_cuts(rock, FEED, SPEEDS, noise_pct=0.5, seed=0)
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[1]])
    assert "alpha" not in cal.result_.varied
    assert cal.params_.alpha == pytest.approx(table3_prior().mean["alpha"])  # the start
    assert any("only one tip speed" in m and "alpha is held" in m for m in cal.result_.messages)


def test_product_equal_to_feed_is_reported() -> None:
    rock = table3("Kiruna", 10.0)
    cuts = synthetic_cuts(rock, FEED, SPEEDS, noise_pct=0.5, seed=0)
    dead = BeltCut(79.0, RADIUS, cuts[2].feed, cuts[2].feed, "79 m/s (no breakage)")
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], dead])
    msgs = " ".join(cal.result_.messages)
    assert "79 m/s (no breakage): the product equals its feed" in msgs
    assert "only one tip speed (69 m/s)" in msgs and "alpha" not in cal.result_.varied
    with pytest.raises(InputError, match="no cut shows breakage"):
        Calibrator(appearance="cubic", selection="eq1").fit([dead])


def test_saturated_classes_flag_f_mat() -> None:
    # a strong rock broken far above its threshold: every coarse class has S ~ 1
    rock = RockParameters(f_mat=5.0, e0_min=5.0, alpha=0.8)
    feed = RosinRammler(12.0, 2.5).to_psd()
    cuts = synthetic_cuts(rock, feed, (69.0, 79.0), noise_pct=0.5, seed=0)
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0, vary=["f_mat", "e0_min",
                     "alpha"]).fit(cuts)
    msgs = " ".join(cal.result_.messages)
    assert "f_mat" in msgs and ("poorly identified" in msgs or "bounded, not pinned" in msgs)


def test_t10_appearance_and_settings_errors() -> None:
    cuts = synthetic_cuts(table3("Kiruna", 10.0), FEED, SPEEDS, noise_pct=0.5, seed=0)
    cal = Calibrator(selection="eq1", appearance="t10", seed=0).fit([cuts[0], cuts[2]])
    assert cal.result_.rms_total_pct < 2.0
    assert "t10" in cal.result_.varied
    with pytest.raises(InputError, match="beta4 follows"):
        Calibrator(appearance="cubic", selection="eq1", vary=["beta4"]).fit(cuts)
    with pytest.raises(InputError, match="unknown optimizer"):
        Calibrator(appearance="cubic", selection="eq1", optimizer="magic")
    with pytest.raises(InputError, match="not fitted"):
        Calibrator(appearance="cubic", selection="eq1").predict(FEED, 70.0, RADIUS)


def test_de_optimizer_reaches_a_comparable_fit() -> None:
    cuts = synthetic_cuts(table3("Ubbarp", 19.0), FEED, SPEEDS, noise_pct=1.0, seed=2)
    ms = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], cuts[2]])
    de = Calibrator(appearance="cubic", selection="eq1", seed=0, optimizer="de").fit([cuts[0],
                    cuts[2]])
    assert ms.result_.objective < 1.15 * de.result_.objective


def test_held_out_against_noisy_measurement_median_over_draws() -> None:
    """Noise on feed and product (as a real belt cut): judged against the measured cut.

    One draw can miss by chance (1 %-point at the P20 sieves alone moves the measured P20
    by 4 - 8 %), so the tolerances apply to the median over several noise draws.
    """
    rock = table3("Källered", 16.0)
    errs = []
    for seed in range(6):
        cuts = synthetic_cuts(rock, FEED, SPEEDS, noise_pct=1.0, seed=seed)
        cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], cuts[2]])
        pred = cal.predict(cuts[1].feed, SPEEDS[1], RADIUS)
        errs.append([abs(pred.pxx_mm(x) / cuts[1].product.pxx_mm(x) - 1.0) for x in (20, 50, 80)])
    med = np.median(np.array(errs), axis=0)
    assert med[0] < 0.08 and med[1] < 0.05 and med[2] < 0.05


def test_stderr_matches_the_scatter_over_noise_draws() -> None:
    """The Jacobian standard errors are the spread a new set of belt cuts would give
    (noise like real sieving, which the fine end's log-ratio rows are weighted for).

    For parameters the cuts determine: with the default energy's DEM spread of impact
    energies, three cuts do not pin f_mat down (fits of one rock scatter over 0.1 - 6.5),
    so f_mat is held at its truth here (without a prior its fits fall into two basins, one
    near 0.15 - 0.3 with an interval that looks tight: the reason vsikit fits with a prior).
    """
    rock = RockParameters(f_mat=1.34, e0_min=18.3, alpha=0.88)
    feed = RosinRammler(6.0, 1.2).to_psd()
    names = ("e0_min", "alpha", "beta2")
    truth = np.array([18.3, 0.88, 1.5])
    start = {"f_mat": 1.34, "alpha": 0.88}
    vals, ses = [], []
    n = 24
    for seed in range(n):
        cuts = synthetic_cuts(rock, feed, (55.0, 65.0, 80.0), noise_pct=1.0,
                              feed_noise_pct=0.0, seed=seed, sieving=True)
        cal = Calibrator(appearance="cubic", selection="eq1", seed=0, vary=names, start=start,
                         prior=None).fit(cuts)
        values = {**cal.params_.as_dict(), "beta2": cal.params_.beta[1]}
        vals.append([values[k] for k in names])
        ses.append([cal.stderr_[k] for k in names])
    ratio = np.median(np.array(ses), axis=0) / np.std(np.array(vals), axis=0, ddof=1)
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), dict(zip(names, ratio, strict=True))
    # and the fits scatter around the true values (no bias with f_mat held at its truth)
    mean = np.mean(np.array(vals), axis=0)
    se_mean = np.std(np.array(vals), axis=0, ddof=1) / np.sqrt(n)
    assert np.all(np.abs(mean - truth) < 3 * se_mean + 1e-3), (mean, se_mean)
    # the errors scale with the residual noise: half the noise, about half the error
    half = synthetic_cuts(rock, feed, (55.0, 65.0, 80.0), noise_pct=0.5, feed_noise_pct=0.0,
                          seed=0, sieving=True)
    se_half = Calibrator(appearance="cubic", selection="eq1", seed=0, vary=names, start=start,
                         prior=None).fit(half).stderr_
    scale = np.array(ses[0]) / np.array([se_half[k] for k in names])
    assert np.all((scale > 1.5) & (scale < 2.7)), scale

