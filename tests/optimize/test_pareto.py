"""Pareto filtering: dominance, duplicates and rounding noise of iterative solves."""

from __future__ import annotations

import numpy as np

from vsikit.optimize.pareto import non_dominated_mask


def test_dominated_rows_and_duplicates_are_dropped():
    c = np.array([[1.0, 5.0, 0.0], [2.0, 2.0, 0.0], [3.0, 3.0, 0.0], [2.0, 2.0, 0.0],
                  [1.0, 5.0, -1.0]])
    assert non_dominated_mask(c).tolist() == [False, True, False, False, True]


def test_last_bit_noise_does_not_keep_a_dominated_setting():
    # two plant settings: the second is better in energy and yield, the filler differs
    # only in the last bit (as two converged solves of the same flows do)
    energy, filler, neg_yield = [1.7882233492660105, 1.7878874723798128], \
        [2.372265540715108, 2.3722655407151083], [-86.15155982781945, -86.16774446924855]
    c = np.column_stack([energy, filler, neg_yield])
    assert non_dominated_mask(c).tolist() == [False, True]
    # without the tolerance the noise would keep both
    assert non_dominated_mask(c, rtol=0.0).tolist() == [True, True]
    # a genuine trade-off well above the noise keeps both
    c2 = np.array([[1.0, 2.0, -80.0], [1.1, 2.0, -81.0]])
    assert non_dominated_mask(c2).tolist() == [True, True]
