import numpy as np
import pytest

from vsikit.errors import InputError
from vsikit.psd import DEFAULT_SIEVES_MM, SizeGrid


def test_default_grid_is_root2_series_with_pan():
    g = SizeGrid.default()
    assert g.sieves_mm == DEFAULT_SIEVES_MM
    assert g.n_classes == 16
    assert g.upper_mm[0] == 90.0 and g.lower_mm[0] == 63.0
    assert g.upper_mm[-1] == 0.063 and g.lower_mm[-1] == 0.0
    # representative size is the geometric mean of the bounds
    assert g.representative_mm[0] == pytest.approx(np.sqrt(63 * 90))
    assert g.representative_mm[-1] == pytest.approx(0.063 / np.sqrt(2))
    assert np.allclose(g.representative_m, g.representative_mm / 1000)


def test_passing_and_fractions_are_inverse_on_batches():
    g = SizeGrid.default()
    rng = np.random.default_rng(1)
    f = rng.dirichlet(np.ones(g.n_classes), size=5)
    p = g.passing(f)
    assert p.shape == (5, g.n_classes)
    assert np.allclose(p[:, -1], 1.0)
    assert np.all(np.diff(p, axis=1) >= -1e-15)
    assert np.allclose(g.fractions(p), f)


@pytest.mark.parametrize("sieves", [(1.0,), (2.0, 1.0), (1.0, 1.0, 2.0), (-1.0, 2.0),
                                    (1.0, float("nan"))])
def test_bad_grids_are_rejected(sieves):
    with pytest.raises(InputError, match="sieves_mm"):
        SizeGrid(sieves)


def test_class_index():
    g = SizeGrid((1.0, 2.0, 4.0))
    assert g.class_index(3.0) == 0
    assert g.class_index(2.0) == 1
    assert g.class_index(0.5) == 2
    with pytest.raises(InputError):
        g.class_index(5.0)
