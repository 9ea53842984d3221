import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsikit.breakage import (
    DEFAULT_BETA,
    CubicAppearance,
    RockParameters,
    T10Appearance,
    appearance_from_name,
    breakage_matrix,
    cumulative_appearance_matrix,
    expected_selection,
    impact_product,
    repeated_impacts,
    selection,
    threshold_energy_j_kg,
)
from vsikit.errors import InputError
from vsikit.psd import SizeGrid


def test_selection_matches_equation_1_by_hand():
    x = np.array([0.01, 0.004])
    w = 3000.0
    s = selection(x, w, f_mat=0.8, e0_min=20.0, alpha=0.9, k=2)
    wmin = 20.0 * x**-0.9
    expected = 1 - np.exp(-0.8 * x * 2 * np.maximum(0, w - wmin))
    assert s == pytest.approx(expected, rel=1e-12)
    assert threshold_energy_j_kg(0.001, 10.0, 1.0) == pytest.approx(10000.0)


def test_no_breakage_below_threshold_and_monotone_in_energy():
    x = np.full(50, 0.005)
    w = np.linspace(0, 10000, 50)
    s = selection(x, w, 1.0, 20.0, 0.9)
    wmin = float(threshold_energy_j_kg(0.005, 20.0, 0.9))
    assert np.all(s[w <= wmin] == 0.0)
    assert np.all(np.diff(s) >= 0)


def test_expected_selection_of_a_point_mass_is_selection():
    x = np.array([0.02, 0.01, 0.005])
    e = np.array([[1000.0, 4000.0]] * 3)
    w_point = np.array([[0.0, 1.0]] * 3)
    assert expected_selection(x, e, w_point, 1.0, 20.0, 0.9) == pytest.approx(
        selection(x, 4000.0, 1.0, 20.0, 0.9))
    w_half = np.array([[0.5, 0.5]] * 3)
    mixed = expected_selection(x, e, w_half, 1.0, 20.0, 0.9)
    assert mixed == pytest.approx(0.5 * selection(x, 1000.0, 1.0, 20.0, 0.9)
                                  + 0.5 * selection(x, 4000.0, 1.0, 20.0, 0.9))


@pytest.mark.parametrize("appearance", [CubicAppearance(), T10Appearance(0.15, 0.7),
                                        CubicAppearance((0.1, 2.0, -3.0, 1.5))])
def test_breakage_matrix_is_lower_triangular_with_unit_columns(appearance):
    g = SizeGrid.default()
    b = breakage_matrix(g, appearance)
    assert np.allclose(b.sum(axis=0), 1.0, atol=1e-12)
    assert np.allclose(np.triu(b, 1), 0.0)
    assert np.all(b >= 0)
    B = cumulative_appearance_matrix(g, appearance)
    assert np.allclose(np.diag(B), 1.0)
    assert np.all(np.diff(np.tril(B), axis=0)[np.tril_indices(g.n_classes - 1)] <= 1e-15)


def test_cubic_default_progeny_values():
    a = CubicAppearance()
    assert sum(DEFAULT_BETA) == pytest.approx(1.0)
    assert a.cumulative(np.array([0.5, 0.25, 0.1])) == pytest.approx([0.575, 0.325, 0.1414],
                                                                     abs=1e-3)


def test_t10_family_passes_through_t10_and_from_energy():
    a = T10Appearance(0.3, 0.9)
    assert float(a.cumulative(np.array([0.1]))[0]) == pytest.approx(0.3)
    assert float(a.cumulative(np.array([1.0]))[0]) == 1.0
    vals = a.cumulative(np.geomspace(1e-4, 1, 30))
    assert np.all(np.diff(vals) >= 0)
    t_lo = T10Appearance.from_energy(0.2).t10
    t_hi = T10Appearance.from_energy(2.0).t10
    assert 0 < t_lo < t_hi < 0.5
    assert appearance_from_name("t10", t10=0.2).cumulative(np.array([0.1]))[0] == (
        pytest.approx(0.2))
    with pytest.raises(InputError, match="unknown appearance"):
        appearance_from_name("nope")


def test_impact_product_by_hand():
    b = np.array([[0.2, 0.0, 0.0], [0.5, 0.6, 0.0], [0.3, 0.4, 1.0]])
    f = np.array([0.5, 0.3, 0.2])
    s = np.array([0.8, 0.5, 0.0])
    p = impact_product(f, s, b)
    expected = b @ (s * f) + (1 - s) * f
    assert p == pytest.approx(expected)
    assert p.sum() == pytest.approx(1.0)
    two = repeated_impacts(f, [s, s], b)
    assert two == pytest.approx(impact_product(p, s, b))


grids = st.lists(st.floats(0.02, 200.0), min_size=2, max_size=25, unique=True).map(
    lambda v: SizeGrid(tuple(sorted(v)))).filter(
    lambda g: bool(np.all(np.diff(np.log(g.sieves)) > 1e-3)))


@settings(max_examples=80, deadline=None)
@given(grids, st.integers(0, 2**32 - 1),
       st.tuples(st.floats(-1, 1), st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3)))
def test_impact_conserves_mass_and_never_coarsens(grid, seed, beta):
    rng = np.random.default_rng(seed)
    f = rng.dirichlet(np.ones(grid.n_classes)) * rng.uniform(0.1, 500)
    s = rng.uniform(0, 1, grid.n_classes)
    b = breakage_matrix(grid, CubicAppearance(beta))
    p = impact_product(f, s, b)
    assert p.sum() == pytest.approx(f.sum(), rel=1e-12)
    assert np.all(p >= -1e-12)
    assert np.all(grid.passing(p) >= grid.passing(f) - 1e-9 * f.sum())


def test_rock_parameters_validation():
    with pytest.raises(InputError, match="f_mat"):
        RockParameters(-1.0, 20.0, 0.9)
    with pytest.raises(InputError, match="beta"):
        RockParameters(1.0, 20.0, 0.9, beta=(1.0, 2.0))  # type: ignore[arg-type]
