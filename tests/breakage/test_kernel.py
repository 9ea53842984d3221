import numpy as np
import pytest

from vsikit.breakage import breakage_matrix, kernel
from vsikit.breakage.appearance import CubicAppearance
from vsikit.breakage.kernel import apply_impacts
from vsikit.psd import SizeGrid


def straightforward(b, feed, selections):
    p = np.broadcast_to(np.asarray(feed, float), selections[0].shape)
    for s in selections:
        broken = s * p
        p = broken @ b.T + (p - broken)
    return p


@pytest.mark.parametrize("impacts", [1, 2, 3])
@pytest.mark.parametrize("block_rows", [1, 7, 1024])
@pytest.mark.parametrize("shared", [True, False])
def test_blocked_kernel_equals_the_straightforward_formula(impacts, block_rows, shared):
    rng = np.random.default_rng(impacts * 10 + block_rows)
    grid = SizeGrid.default()
    b = breakage_matrix(grid, CubicAppearance())
    n, m = grid.n_classes, 50
    feed = rng.dirichlet(np.ones(n)) if shared else rng.dirichlet(np.ones(n), size=m)
    sel = [rng.uniform(0, 1, (m, n)) for _ in range(impacts)]
    got = apply_impacts(b, feed, sel, block_rows=block_rows)
    assert got == pytest.approx(straightforward(b, feed, sel), abs=1e-14)
    assert got.sum(axis=1) == pytest.approx(np.ones(m), abs=1e-12)  # mass is kept


@pytest.mark.parametrize("impacts", [1, 3])
@pytest.mark.parametrize("shared", [True, False])
def test_long_batch_in_place_dgemm_equals_the_blocked_path(impacts, shared, monkeypatch):
    """A batch of BLAS_ROWS rows or more takes one dgemm per impact adding into the
    output: the blocked path's sums to rounding, and the formula's."""
    rng = np.random.default_rng(impacts + 2 * shared)
    grid = SizeGrid.default()
    b = breakage_matrix(grid, CubicAppearance())
    n, m = grid.n_classes, kernel.BLAS_ROWS + 3
    feed = rng.dirichlet(np.ones(n)) if shared else rng.dirichlet(np.ones(n), size=m)
    sel = [rng.uniform(0, 1, (m, n)) for _ in range(impacts)]
    for s in sel:
        s.flags.writeable = False  # remembered selections are read-only
    got = apply_impacts(b, feed, sel)
    monkeypatch.setattr(kernel, "BLAS_ROWS", m + 1)
    blocked = apply_impacts(b, feed, sel)
    assert float(np.max(np.abs(got - blocked))) <= 4e-16
    assert got.flags.c_contiguous
    assert got == pytest.approx(straightforward(b, feed, sel), abs=1e-14)
