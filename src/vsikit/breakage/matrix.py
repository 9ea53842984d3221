"""Breakage matrices and the selection-breakage product.

See docs/model.md, "Appearance (progeny) models".
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.breakage.appearance import Appearance
from vsikit.psd.grid import SizeGrid


def _relative_sizes(grid: SizeGrid) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``xi = upper_i / upper_j`` where ``i >= j`` (1 elsewhere) and the lower triangle."""
    up = grid.upper_mm
    n = grid.n_classes
    xi = up[:, None] / up[None, :]
    lower = np.tril(np.ones((n, n), dtype=bool))
    return np.where(lower, np.minimum(xi, 1.0), 1.0), lower


def _valid_cumulative(raw: NDArray[np.float64], lower: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``raw`` B values ``(..., n, n)`` made a valid cumulative distribution per column."""
    n = lower.shape[0]
    B = np.where(lower, raw, 0.0)
    idx = np.arange(n)
    B[..., idx, idx] = 1.0
    B = np.clip(B, 0.0, 1.0)
    return np.where(lower, np.minimum.accumulate(np.where(lower, B, 1.0), axis=-2), 0.0)


def _fractional(B: NDArray[np.float64]) -> NDArray[np.float64]:
    """Breakage matrices ``b`` from cumulative ones ``B`` ``(..., n, n)``."""
    below = np.concatenate([B[..., 1:, :], np.zeros((*B.shape[:-2], 1, B.shape[-1]))],
                           axis=-2)
    b = B - below
    b[..., -1, -1] = 1.0  # the pan cannot get finer
    return np.tril(np.maximum(b, 0.0))


def cumulative_appearance_matrix(grid: SizeGrid, appearance: Appearance) -> NDArray[np.float64]:
    """``B[i, j]``: fraction of class-``j`` progeny passing the upper bound of class ``i``.

    Classes are coarse first; ``xi = upper_i / upper_j`` for ``i >= j``. ``B[j, j] = 1``,
    entries above the diagonal are 0, and each column is made non-increasing in ``i``
    (finer sieves pass less), so the result is a valid cumulative distribution.
    """
    xi, lower = _relative_sizes(grid)
    return _valid_cumulative(appearance.cumulative(xi), lower)


def breakage_matrix(grid: SizeGrid, appearance: Appearance) -> NDArray[np.float64]:
    """Fractional breakage matrix ``b`` (lower triangular, every column sums to 1).

    ``b[i, j]`` is the mass fraction of broken class-``j`` material that reports to
    class ``i``: the difference of :func:`cumulative_appearance_matrix` down a column.

    >>> from vsikit.breakage.appearance import CubicAppearance
    >>> b = breakage_matrix(SizeGrid.default(), CubicAppearance())
    >>> bool(np.allclose(b.sum(axis=0), 1.0)), bool(np.allclose(np.triu(b, 1), 0.0))
    (True, True)
    """
    return _fractional(cumulative_appearance_matrix(grid, appearance))


def stacked_breakage_matrices(grid: SizeGrid,
                              cumulative: Callable[[NDArray[np.float64]], NDArray[np.float64]]
                              ) -> NDArray[np.float64]:
    """:func:`breakage_matrix` of ``k`` appearances at once, ``(k, n, n)``: ``cumulative``
    maps relative sizes ``xi`` ``(n, n)`` to the ``k`` appearances' ``B(xi)`` ``(k, n, n)``.

    >>> from vsikit.breakage.appearance import CubicAppearance
    >>> g = SizeGrid.default()
    >>> betas = np.array([[0.0, 1.5, -0.9, 0.4], [0.1, 1.2, -0.5, 0.2]])
    >>> bs = stacked_breakage_matrices(g, lambda xi: CubicAppearance.stacked_cumulative(
    ...     betas, xi))
    >>> bool(np.array_equal(bs[1], breakage_matrix(g, CubicAppearance(tuple(betas[1])))))
    True
    """
    xi, lower = _relative_sizes(grid)
    return _fractional(_valid_cumulative(cumulative(xi), lower))


def impact_product(
    feed: ArrayLike, s: ArrayLike, b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """One impact: ``p = b diag(S) f + (I - diag(S)) f``.

    ``feed`` and ``s`` broadcast on the last axis (batches of shape ``(m, n)`` work);
    ``sum(p) == sum(f)`` exactly up to rounding because every column of ``b`` sums to 1.

    >>> b = np.array([[0.0, 0.0], [1.0, 1.0]])
    >>> impact_product([1.0, 0.0], [0.5, 0.0], b).tolist()
    [0.5, 0.5]
    """
    f = np.asarray(feed, dtype=float)
    sel = np.asarray(s, dtype=float)
    broken = sel * f
    return broken @ b.T + (f - broken)


def repeated_impacts(
    feed: ArrayLike, selections: list[NDArray[np.float64]], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Apply one impact per selection vector, in order (``k`` impacts)."""
    p = np.asarray(feed, dtype=float)
    for s in selections:
        p = impact_product(p, s, b)
    return p
