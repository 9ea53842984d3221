"""The batched residuals and Jacobians of a calibration give the one-vector-at-a-time
numbers, and the batched local fit follows scipy's own finite-difference path."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

from vsikit.breakage import RockParameters
from vsikit.calibration import BeltCut, Calibrator, synthetic_cuts
from vsikit.calibration.batched import BatchedModel
from vsikit.calibration.local_fit import central_jacobian, local_fit
from vsikit.calibration.problem import CalibrationProblem, Posterior
from vsikit.psd import RosinRammler

ROCK = RockParameters(0.5, 18.0, 0.9)
FEED = RosinRammler(7.0, 1.1).to_psd()


def _cuts(speeds: tuple[float, ...] = (60.0, 70.0, 80.0), **kw: object) -> list[BeltCut]:
    return synthetic_cuts(ROCK, FEED, list(speeds), noise_pct=0.5, seed=3, **kw)  # type: ignore[arg-type]


def _random_z(prob: CalibrationProblem, k: int, seed: int = 0) -> np.ndarray:
    lo, hi = prob.space.z_bounds
    return lo + (hi - lo) * np.random.default_rng(seed).uniform(size=(k, lo.size))


@pytest.mark.parametrize(("appearance", "impacts"), [("cubic", 1), ("cubic", 2), ("t10", 1)])
def test_batched_residuals_are_the_one_by_one_residuals(appearance: str, impacts: int) -> None:
    cuts = _cuts()
    # a second rotor radius: two groups of cuts, each its own array expression
    cuts = cuts + [BeltCut(c.tip_speed_m_s, 0.3, c.feed, c.product, c.label + " r2")
                   for c in cuts[:1]]
    cal = Calibrator(selection="eq1", appearance=appearance, impacts=impacts)
    prob = cal.problem(cuts)
    zs = assert_batched_residuals_are_the_one_by_one(prob)
    post = Posterior(prob, cal.prior, 0.8)
    assert np.max(np.abs(post.residuals_many(zs[:3])[1] - post.residuals(zs[1]))) < 1e-9


def test_models_that_do_not_batch_go_vector_by_vector() -> None:
    cuts = _cuts()
    # energy-dependent stream progeny (the VSI model batches: test_batched_vsi.py)
    prob = Calibrator(selection="eq1", appearance="t10e").problem(cuts)
    zs = _random_z(prob, 3)
    many = prob.residuals_many(zs)
    assert prob._batched is False
    assert np.array_equal(many[2], prob.residuals(zs[2]))
    cascade = [BeltCut(c.tip_speed_m_s, c.rotor_radius_m, c.feed, c.product, c.label,
                       cascade_pct=10.0) for c in cuts]
    prob = Calibrator(appearance="cubic", selection="eq1").problem(cascade)
    assert np.array_equal(prob.residuals_many(zs[:1, :5])[0], prob.residuals(zs[0, :5]))
    assert prob._batched is False


def test_central_jacobian_is_a_central_difference_inside_the_bounds() -> None:
    lo, hi = np.zeros(2), np.array([1.0, 2.0])

    def many(zs: np.ndarray) -> np.ndarray:
        return np.column_stack([zs[:, 0] ** 2, np.sin(zs[:, 1]) * zs[:, 0]])

    for z in (np.array([0.5, 1.0]), np.array([1.0, 2.0]), np.array([0.0, 0.0])):
        jac = central_jacobian(many, z, (lo, hi), 1e-5)
        exact = np.array([[2 * z[0], 0.0], [np.sin(z[1]), z[0] * np.cos(z[1])]])
        assert np.allclose(jac, exact, atol=1e-4)


def test_local_fit_holds_a_bound_the_optimum_lies_beyond() -> None:
    def many(zs: np.ndarray) -> np.ndarray:  # optimum (2, -1) outside the box [0, 3]^2
        return np.column_stack([zs[:, 0] - 2.0, 3.0 * (zs[:, 1] + 1.0), zs[:, 0] * zs[:, 1]])

    fit = local_fit(many, np.array([2.5, 2.5]), (np.zeros(2), np.full(2, 3.0)), tol=1e-12)
    assert fit.success and fit.x[1] == 0.0
    assert fit.x[0] == pytest.approx(2.0, abs=1e-8)
    assert fit.cost == pytest.approx(0.5 * 9.0, rel=1e-12)


def test_local_fit_reaches_scipys_optimum_of_a_calibration() -> None:
    """On the model's kinked objective the batched fit ends no worse than trust-region
    reflective least squares with scipy's own finite differences."""
    for speeds in ((60.0, 80.0), (55.0, 70.0, 85.0)):
        prob = Calibrator(appearance="cubic", selection="eq1").problem(_cuts(speeds))
        post = Posterior(prob, Calibrator(appearance="cubic", selection="eq1").prior, 1.0)
        lo, hi = prob.space.z_bounds
        z0 = prob.space.start_z()
        ours = local_fit(post.residuals_many, z0, (lo, hi), max_iterations=50, tol=1e-9)
        theirs = least_squares(post.residuals, z0, bounds=(lo, hi), method="trf",
                               diff_step=1e-5, x_scale="jac", ftol=1e-9, xtol=1e-9,
                               gtol=1e-9, max_nfev=500)
        assert np.all((ours.x >= lo) & (ours.x <= hi))
        assert ours.cost <= theirs.cost * (1 + 1e-9)
        assert ours.cost == pytest.approx(0.5 * post.objective(ours.x), rel=1e-12)


def test_batched_band_draws_give_the_machines_bands() -> None:


    cuts = _cuts((60.0, 70.0, 80.0))
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0).fit([cuts[0], cuts[2]])
    assert_batched_bands_are_the_machines(cal, cuts[1], rtol=1e-12, atol=1e-10)


def assert_batched_residuals_are_the_one_by_one(prob: CalibrationProblem) -> np.ndarray:
    """70 random vectors (more than one chunk): batched and one-by-one residuals agree to
    1e-9 %-points; returns the vectors."""
    zs = _random_z(prob, 70)
    many = prob.residuals_many(zs)
    assert isinstance(prob._batched, BatchedModel)
    one = np.array([prob.residuals(z) for z in zs])
    assert many.shape == one.shape == (70, prob.n_residuals)
    assert np.max(np.abs(many - one)) < 1e-9
    return zs


def assert_batched_bands_are_the_machines(cal: Calibrator, cut: BeltCut, rtol: float,
                                          atol: float) -> None:
    """The fit's bands at ``cut``'s feed (70 and 85 m/s), batched and machine by machine,
    agree to ``rtol`` on P20/P50/P80 and ``atol`` (%-points) on the passing curves."""
    from unittest.mock import patch

    from vsikit.calibration import calibrator

    args = (cut.feed, [70.0, 85.0], cut.rotor_radius_m)
    batched = cal.prediction_bands(*args)
    with patch.object(calibrator, "draw_products", lambda *a: None):  # machine by machine
        machines = cal.prediction_bands(*args)
    for a, b in zip(batched, machines, strict=True):
        for x in (20, 50, 80):
            assert np.allclose(a[f"P{x}_band_mm"], b[f"P{x}_band_mm"], rtol=rtol, atol=0.0)
        for side in ("low", "high"):
            assert np.allclose(a["passing_band_pct"][side], b["passing_band_pct"][side],
                               rtol=0.0, atol=atol)


def test_a_model_the_batched_expression_does_not_reproduce_goes_one_by_one() -> None:
    """Another selection model (here: Eq. 1's values read wrongly) is never batched."""
    from unittest.mock import patch

    from vsikit.calibration import batched

    prob = Calibrator(appearance="cubic", selection="eq1").problem(_cuts())
    wrong = batched.stream_products

    def halved(template, grid, feeds, speeds, rock, bs):  # type: ignore[no-untyped-def]
        return wrong(template, grid, feeds, speeds, {**rock, "f_mat": rock["f_mat"] / 2}, bs)

    with patch.object(batched, "stream_products", halved):
        assert batched.BatchedModel.build(prob) is None
        zs = _random_z(prob, 2)
        assert np.array_equal(prob.residuals_many(zs)[1], prob.residuals(zs[1]))
    assert prob._batched is False


def test_a_model_that_does_not_batch_is_fitted_by_trust_region_per_start() -> None:
    from vsikit.calibration.local_fit import local_fits

    prob = Calibrator(selection="eq1", appearance="t10e").problem(_cuts((60.0, 80.0)))
    assert not prob.batchable  # energy-dependent progeny: one vector per model call
    post = Posterior(prob, Calibrator(selection="eq1", appearance="t10e").prior, 1.0)
    lo, hi = prob.space.z_bounds
    z0 = prob.space.start_z()
    (ours,) = local_fits(post.residuals_many, z0[None, :], (lo, hi), max_iterations=30,
                         tol=1e-6, lean=True)
    theirs = least_squares(post.residuals, np.clip(z0, lo + 1e-9 * (hi - lo),
                                                   hi - 1e-9 * (hi - lo)),
                           bounds=(lo, hi), method="trf", diff_step=1e-5, x_scale="jac",
                           ftol=1e-6, xtol=1e-6, gtol=1e-6, max_nfev=30 * z0.size)
    assert np.array_equal(ours.x, theirs.x) and ours.cost == theirs.cost
