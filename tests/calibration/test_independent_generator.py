"""Calibration on data of a model family that is not vsikit's.

The generator below shares no code with vsikit: a Weibull strength distribution with a
size effect (P = 1 - exp(-(E / E50(x))^m), E50 ~ x^-0.6), log-normally spread impact
energies around 0.5 (1.1 v_tip)^2, Broadbent-Callcott progeny and a fine log-spaced size
grid of its own, evaluated with numpy only. Belt cuts at 69, 74 and 79 m/s; vsikit trains
on 69 and 79 m/s (default cubic appearance, the prior of every Table 3 rock) and must
predict 74 m/s within 5 % on P50/P80 and 8 % on P20, and extrapolate to 65 and 85 m/s
within 8 % on P50/P80 and 12 % on P20 - with the thesis's cubic appearance and with the
energy-dependent t10e one.
"""

from __future__ import annotations

import numpy as np
import pytest

from vsikit.calibration import BeltCut, Calibrator
from vsikit.psd import PSD

SIEVES_MM = np.array([0.063, 0.125, 0.25, 0.5, 1, 2, 4, 5.6, 8, 11.2, 16, 22.4])
FINE_MM = np.geomspace(0.01, 22.4, 400)  # the generator's own size grid (upper bounds)
RADIUS_M = 0.255


def _feed_passing(size_mm: np.ndarray) -> np.ndarray:
    """A 0/16 feed: Rosin-Rammler with x63 = 9 mm, n = 1.1, truncated at 22.4 mm."""
    p = 1.0 - np.exp(-(size_mm / 9.0) ** 1.1)
    return np.clip(p / p[-1], 0.0, 1.0)


def _generator_product(tip_speed_m_s: float) -> np.ndarray:
    """Product passing (fraction) at SIEVES_MM from the independent breakage model."""
    upper = FINE_MM
    lower = np.concatenate([[0.0], upper[:-1]])
    mid = np.sqrt(np.maximum(lower, upper[0] / 2) * upper)
    feed_cum = 1.0 - np.exp(-(upper / 9.0) ** 1.1)
    feed_cum = feed_cum / feed_cum[-1]
    mass = np.diff(np.concatenate([[0.0], feed_cum]))
    # impact energies: 9 log-normal quantiles around 0.5 (1.1 v)^2 (J/kg), sigma 0.25
    q = (np.arange(9) + 0.5) / 9
    z = np.sqrt(2) * _erfinv(2 * q - 1)
    energies = 0.5 * (1.1 * tip_speed_m_s) ** 2 * np.exp(0.25 * z - 0.5 * 0.25**2)
    e50 = 3500.0 * (mid / 10.0) ** -0.6
    p_break = (1.0 - np.exp(-(energies[None, :] / e50[:, None]) ** 3)).mean(axis=1)
    broken = mass * p_break
    # Broadbent-Callcott progeny: B(y | x) = (1 - exp(-y / x)) / (1 - exp(-1))
    cum_prog = (1.0 - np.exp(-upper[:, None] / mid[None, :])) / (1.0 - np.exp(-1.0))
    cum_prog = np.where(upper[:, None] >= mid[None, :], 1.0, np.minimum(cum_prog, 1.0))
    product_cum = np.cumsum(mass - broken) + cum_prog @ broken
    return np.clip(np.interp(SIEVES_MM, upper, product_cum), 0.0, 1.0)


def _erfinv(y: np.ndarray) -> np.ndarray:
    """Inverse error function by Newton steps on math.erf (no scipy in the generator)."""
    import math

    x = np.zeros_like(y)
    for _ in range(60):
        err = np.array([math.erf(v) for v in x]) - y
        x = x - err / (2 / math.sqrt(math.pi) * np.exp(-x * x))
    return x


def _cut(speed: float, feed: PSD) -> BeltCut:
    prod = PSD.from_passing(SIEVES_MM, np.round(100 * _generator_product(speed), 6),
                            name=f"{speed:g}")
    return BeltCut(speed, RADIUS_M, feed, prod, f"{speed:g} m/s")


def test_generator_is_a_plausible_vsi():
    p69, p79 = _generator_product(69.0), _generator_product(79.0)
    assert np.all(p79 >= p69 - 1e-12) and p79[6] > p69[6] + 0.03  # finer at higher speed
    assert np.all(np.diff(p69) >= -1e-12) and p69[-1] == pytest.approx(1.0)


@pytest.mark.xfail(strict=True, reason=(
    "known gap (issue 19, item 3): the cubic fit's posterior has two f_mat basins (1.8 and "
    "0.07); with Table 3's 4 mm rows in the granite prior the MAP lands in the 1.8 basin, "
    "whose data fit is worse (Eq. 3: 29.4 against 21.3) and whose 65 m/s P80 misses by 9.9 % "
    "(limit 8 %); the log-normal strength (selection='lognormal', fitting E50, its spread "
    "and a size exponent, the calibrator's default) passes the same test; Eq. 1 is the "
    "thesis's model"))
def test_two_speeds_predict_the_third_and_extrapolate():
    _predict_the_third("eq1")


def test_lognormal_strength_predicts_the_third_and_extrapolates():
    """The log-normal strength per size (fitted: E50 of 10 mm, its spread, a size exponent)
    follows this Weibull-strength generator from two speeds: P80 at 65 m/s within 1 %
    where Eq. 1's cubic misses by 9.9 %."""
    _predict_the_third("lognormal")


def _predict_the_third(selection: str) -> None:
    feed = PSD.from_passing(SIEVES_MM, np.round(100 * _feed_passing(SIEVES_MM), 6), name="feed")
    cuts = {v: _cut(v, feed) for v in (65.0, 69.0, 74.0, 79.0, 85.0)}
    limits = {74.0: (0.08, 0.05), 65.0: (0.12, 0.08), 85.0: (0.12, 0.08)}
    for appearance in ("cubic", "t10e"):
        cal = Calibrator(seed=0, appearance=appearance, selection=selection).fit(
            [cuts[69.0], cuts[79.0]])
        for v, (tol20, tol) in limits.items():
            pred = cal.predict(feed, v, RADIUS_M)
            meas = cuts[v].product
            err = {x: abs(pred.pxx_mm(x) / meas.pxx_mm(x) - 1.0) for x in (20, 50, 80)}
            assert err[20] < tol20 and err[50] < tol and err[80] < tol, (appearance, v, err)
