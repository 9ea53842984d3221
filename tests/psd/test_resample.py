import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsikit.errors import InputError
from vsikit.psd import PSD, OversizeWarning, SizeGrid, pxx_mm, resample_passing


def test_resampling_hits_measured_points_exactly():
    g = SizeGrid.default()
    s = [0.063, 0.25, 1, 4, 8, 16]
    p = [1.0, 4.0, 12.0, 40.0, 60.0, 100.0]
    out = resample_passing(s, p, g)
    for size, pct in zip(s, p, strict=True):
        k = list(g.sieves_mm).index(size)
        assert out[k] * 100 == pytest.approx(pct)
    assert np.all(out[g.sieves > 16] == 1.0)


def test_never_invents_mass_above_a_full_top_sieve():
    g = SizeGrid.default()
    out = resample_passing([1, 4, 8], [5, 90, 100], g)
    assert np.all(out[g.sieves >= 8] == 1.0)
    assert np.all(np.diff(out) >= 0)


def test_oversize_goes_to_the_next_class_up_with_a_warning():
    g = SizeGrid.default()
    with pytest.warns(OversizeWarning, match="oversize"):
        psd = PSD.from_passing([1, 4, 16], [10, 40, 95], g)
    k16 = g.class_index(16.0)  # class (11.2, 16]
    assert psd.fractions[k16 - 1] == pytest.approx(0.05)  # class (16, 22.4] holds the 5 %
    assert psd.passing_pct[list(g.sieves_mm).index(16.0)] == pytest.approx(95.0)


def test_oversize_without_a_class_above_is_put_in_the_top_class():
    g = SizeGrid((1.0, 2.0, 4.0))
    with pytest.warns(OversizeWarning, match="no class above"):
        out = resample_passing([1, 2, 4], [10, 50, 90], g)
    assert out[-1] == 1.0


@pytest.mark.parametrize(
    ("sieves", "passing", "field", "row", "text"),
    [
        ([1, 2, 4], [10, 5, 100], "passing_pct", 2, "decreases"),
        ([1, 2, 4], [10, 50, 101], "passing_pct", 3, "0 - 100"),
        ([1, 2, 4], [-1, 50, 100], "passing_pct", 1, "0 - 100"),
        ([1, 2, 2], [10, 50, 100], "sieve_mm", 3, "duplicate"),
        ([1, 4, 2], [10, 50, 100], "sieve_mm", 3, "not sorted"),
        ([1, float("nan"), 4], [10, 50, 100], "sieve_mm", 2, "NaN"),
        ([1, 2, 4], [10, float("nan"), 100], "passing_pct", 2, "NaN"),
        ([-1, 2, 4], [10, 50, 100], "sieve_mm", 1, "positive"),
        ([1, 2, 4], [0.1, 0.55, 1.0], "passing_pct", 3, "look like fractions"),
        ([1, 2, 4, 8], [0.0, 0.2, 0.4, 0.9], "passing_pct", 4, "look like fractions"),
    ],
)
def test_bad_curves_name_row_and_field(sieves, passing, field, row, text):
    with pytest.raises(InputError, match=text) as info:
        resample_passing(sieves, passing, SizeGrid.default(), source="cut.csv")
    assert info.value.field == field
    assert info.value.row == row
    assert info.value.file == "cut.csv"


curves = st.lists(st.floats(0.0, 100.0), min_size=3, max_size=12).map(sorted)


def test_a_curve_that_passes_more_than_1_percent_is_not_taken_for_fractions():
    # 2 % at the top sieve is a (mostly oversize) curve in percent: kept, with the warning
    with pytest.warns(OversizeWarning, match="98 % is oversize"):
        out = resample_passing([1, 2, 4], [0.5, 1.0, 2.0], SizeGrid.default())
    assert out[-1] == 1.0
    # and an empty curve (nothing passes the measured sieves) is not fractions either
    with pytest.warns(OversizeWarning):
        resample_passing([1, 2], [0.0, 0.0], SizeGrid.default())


@settings(max_examples=60, deadline=None)
@given(curves)
def test_resampled_curve_is_monotone_and_bounded(passing):
    passing[-1] = 100.0
    sieves = np.geomspace(0.05, 40.0, len(passing))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = resample_passing(sieves, passing, SizeGrid.default())
    assert np.all(np.diff(out) >= 0)
    assert np.all((out >= 0) & (out <= 1))


def test_pxx_log_linear_and_batched():
    s = np.array([1.0, 2.0, 4.0])
    p = np.array([[0.2, 0.5, 1.0], [0.1, 0.3, 1.0]])
    out = pxx_mm(s, p, 50)
    assert out[0] == pytest.approx(2.0)
    t = (0.5 - 0.3) / 0.7
    assert out[1] == pytest.approx(np.exp(np.log(2) * (1 - t) + np.log(4) * t))
    # below the smallest sieve: linear from the origin
    assert float(pxx_mm(s, p[0], 10)) == pytest.approx(0.5)


def test_psd_queries():
    psd = PSD.from_passing([0.063, 1, 4, 16], [2, 20, 55, 100], mass_flow_tph=120)
    assert psd.filler_pct == pytest.approx(2.0)
    assert psd.percent_below(4.0) == pytest.approx(55.0)
    assert psd.class_mass_tph.sum() == pytest.approx(120.0)
    assert psd.p20_mm == pytest.approx(1.0)
    assert psd.p20_mm < psd.p50_mm < psd.p80_mm < 16
    assert psd.top_size_mm == 16.0


def test_psd_rejects_bad_fractions():
    g = SizeGrid((1.0, 2.0))
    with pytest.raises(InputError, match="sum to 1"):
        PSD(g, np.array([0.5, 0.6]))
    with pytest.raises(InputError, match="non-negative"):
        PSD(g, np.array([1.5, -0.5]))
    with pytest.raises(InputError, match="mass flow"):
        PSD(g, np.array([0.5, 0.5]), mass_flow_tph=-1)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=14),
       st.lists(st.floats(0.05, 3.0), min_size=14, max_size=14))
def test_numpy_pchip_matches_scipy_to_1e_12(values, gaps):
    from scipy.interpolate import PchipInterpolator

    from vsikit.psd.resample import pchip

    y = np.array(values)
    x = np.cumsum(np.array(gaps[: y.size]))
    t = np.linspace(x[0], x[-1], 301)
    with np.errstate(over="ignore"):  # scipy's own harmonic mean overflows on tiny secants
        expect = PchipInterpolator(x, y)(t)
    assert np.max(np.abs(pchip(x, y, t) - expect)) <= 1e-12


def test_numpy_pchip_on_log_sieves_matches_scipy_on_a_sieve_curve():
    from scipy.interpolate import PchipInterpolator

    from vsikit.psd.resample import pchip

    s = np.log([0.063, 0.125, 0.25, 1.0, 4.0, 8.0, 16.0])
    p = np.array([0.01, 0.02, 0.04, 0.12, 0.40, 0.60, 1.0])
    t = np.log(np.geomspace(0.063, 16.0, 500))
    assert np.max(np.abs(pchip(s, p, t) - PchipInterpolator(s, p)(t))) < 1e-12
