"""vsikit.calibration.stats_subset gives scipy.stats's numbers bit for bit (the calibration's
multistart candidates and the fines test's F quantile), and does not import scipy.stats."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from scipy.stats import f as scipy_f
from scipy.stats import qmc as scipy_qmc

from vsikit.calibration.stats_subset import f, qmc


@pytest.mark.parametrize("d", [1, 2, 3, 5, 8])
@pytest.mark.parametrize("n", [1, 7, 32, 64])
def test_latin_hypercube_candidates_equal_scipys(d, n):
    lo = np.linspace(-3.0, 0.5, d)
    hi = lo + np.linspace(0.1, 7.0, d)
    for seed in range(12):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # scipy may warn about its seed keyword
            want = scipy_qmc.scale(scipy_qmc.LatinHypercube(
                d=d, seed=np.random.default_rng(seed)).random(n), lo, hi)
        got = qmc.scale(qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n),
                        lo, hi)
        assert got.shape == (n, d)
        np.testing.assert_array_equal(got, want)
    for seed in (0, 5, None):   # an int or no seed makes its own generator
        eng = qmc.LatinHypercube(d=d, seed=seed)
        u = eng.random(n)
        assert np.all((u >= 0) & (u < 1))
        assert all(sorted(np.floor(u[:, j] * n).astype(int)) == list(range(n)) for j in range(d))


def test_scale_refuses_what_scipy_refuses():
    with pytest.raises(ValueError, match="not in unit hypercube"):
        qmc.scale(np.array([[1.5]]), [0.0], [1.0])
    with pytest.raises(ValueError, match="not consistent"):
        qmc.scale(np.array([[0.5]]), [1.0], [0.0])
    with pytest.raises(ValueError, match="2D"):
        qmc.scale(np.array([0.5]), [0.0], [1.0])


def test_f_quantile_equals_scipys():
    qs = [0.0, 1e-9, 0.05, 0.5, 0.9, 0.95, 0.99, 1 - 1e-12, 1.0]
    for dfn in (1, 2, 3, 5, 11, 16, 40):
        for dfd in (1, 2, 4, 9, 16, 33, 120):
            for q in qs:
                want, got = scipy_f.ppf(q, dfn, dfd), f.ppf(q, dfn, dfd)
                assert type(got) is type(want) is np.float64
                assert got == want or (np.isnan(got) and np.isnan(want)), (q, dfn, dfd)
    for bad in ((0.5, 0, 3), (0.5, 3, -1), (1.5, 3, 3), (-0.1, 3, 3)):
        assert np.isnan(f.ppf(*bad)) and np.isnan(scipy_f.ppf(*bad))


def test_the_calibration_does_not_import_scipy_stats():
    code = ("import sys, vsikit.calibration, vsikit.cli.calibrate, vsikit.jobs.calibrate; "
            "print('scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"
