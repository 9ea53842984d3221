"""Decision variables and the sampling designs."""

from __future__ import annotations

import numpy as np
import pytest

from vsikit.errors import InputError
from vsikit.optimize import Variable, design
from vsikit.optimize.pareto import non_dominated_mask


def test_parse_and_errors():
    v = Variable.parse(" vsi.tip_speed_m_s = 45:85:5")
    assert (v.name, v.low, v.high, v.points) == ("vsi.tip_speed_m_s", 45.0, 85.0, 5)
    assert v.grid().tolist() == [45.0, 55.0, 65.0, 75.0, 85.0]
    for bad in ("vsi.tip_speed_m_s", "vsi.tip_speed_m_s=45", "x=a:b", "=1:2", "x=5:1",
                "x=1:2:1"):
        with pytest.raises(InputError):
            Variable.parse(bad)


def test_grid_designs_cover_the_box():
    pts = design([Variable("a", 0, 1), Variable("b", 10, 20)])
    assert pts.shape == (121, 2)
    assert pts.min(axis=0).tolist() == [0.0, 10.0] and pts.max(axis=0).tolist() == [1.0, 20.0]


def test_sobol_design_is_seeded_and_includes_centre_and_corners():
    vs = [Variable(f"x{i}", 0.0, 2.0) for i in range(4)]
    a, b, c = design(vs, seed=1), design(vs, seed=1), design(vs, seed=2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.allclose(a[0], 1.0)
    assert {tuple(r) for r in a[1:17]} == {tuple(r) for r in
                                          np.array(np.meshgrid(*[[0, 2]] * 4)).reshape(4, -1).T}
    assert np.all((a >= 0) & (a <= 2))


def test_non_dominated_mask_by_hand():
    costs = np.array([[1.0, 3.0, 0.0], [2.0, 2.0, 0.0], [2.0, 3.0, 0.0], [1.0, 3.0, 0.0],
                      [0.5, 5.0, -1.0]])
    assert non_dominated_mask(costs).tolist() == [True, True, False, False, True]
