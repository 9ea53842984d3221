"""The product kernel: apply impacts to a batch of feeds with a breakage matrix.

One impact turns class fractions ``p`` into ``p' = b (S p) + (1 - S) p``, i.e. for a
batch of row vectors ``p' = p + (S * p) M`` with ``M = b^T - I``. For the first impact
of a batch that shares one feed ``f`` this is a single matrix product,
``p' = f + S (diag(f) M)``, with no element-wise temporaries. The batch is processed in
blocks of :data:`BLOCK_ROWS` rows, so that every operand stays in cache and no large
temporary is allocated (fresh large arrays cost a page fault per 4 KiB on first touch,
which made the straightforward formula memory- rather than compute-bound). Each product
is written ``M^T S^T`` into the transposed view of the output, so that BLAS runs the long
batch dimension through its kernel rather than 16-wide rows.

A batch of at least :data:`BLAS_ROWS` rows goes through BLAS's ``dgemm`` with
``beta = 1`` instead (scipy's wrapper, imported on first use: numpy's ``matmul`` always
overwrites its output): the output is filled with the feed and the product is added to
it in place, ``p'^T = M_f^T S^T + f``, so that neither a product buffer nor the pass
adding the feed to it is needed (BLAS's own first pass over the output, which zeroes it
for ``beta = 0``, now writes the feed). The sums agree with the blocked path's to
rounding (a few 1e-17 on PSD fractions).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Rows per block: 2048 rows x 16 classes x 8 bytes = 256 KiB per operand (fits in L2).
BLOCK_ROWS = 2048

#: Batches of at least this many rows are one ``dgemm`` per impact with ``beta = 1``
#: (fewer rows: the blocked numpy path, which needs no scipy import).
BLAS_ROWS = 4096


def apply_impacts(b: NDArray[np.float64], feed: ArrayLike,
                  selections: Sequence[NDArray[np.float64]],
                  block_rows: int = BLOCK_ROWS) -> NDArray[np.float64]:
    """Product class fractions after successive impacts, shape ``(m, n)``.

    Parameters
    ----------
    b:
        Breakage matrix ``(n, n)``, lower triangular; ``b[i, j]`` is the fraction of
        broken class ``j`` that reports to class ``i`` (classes coarse first).
    feed:
        Feed class fractions: one ``(n,)`` vector shared by the batch, or ``(m, n)``.
    selections:
        One selection array ``(m, n)`` per impact (probability each class breaks).
    block_rows:
        Rows processed at a time.

    Examples
    --------
    >>> b = np.array([[0.0, 0.0], [1.0, 1.0]])  # class 0 breaks into class 1
    >>> apply_impacts(b, [1.0, 0.0], [np.array([[0.25, 0.0], [1.0, 0.0]])]).tolist()
    [[0.75, 0.25], [0.0, 1.0]]
    """
    f = np.asarray(feed, dtype=float)
    m, n = selections[0].shape
    if m >= BLAS_ROWS:
        return _apply_in_place(b, f, selections)
    step = max(1, min(int(block_rows), m))
    M = b.T - np.eye(n)
    shared = f.ndim == 1
    Mf = f[:, None] * M if shared else M
    MfT, MT = Mf.T, M.T  # the long batch as BLAS's long dimension
    out = np.empty((m, n))
    broken = np.empty((step, n))
    gain = np.empty((step, n))
    rows = np.broadcast_to(f, (m, n))
    fill = np.tile(f, (step, 1)) if shared else rows  # f on every row of a block
    for i in range(0, m, step):
        j = min(i + step, m)
        o, k = out[i:j], j - i
        if shared:  # p' = f + S diag(f) M: one product, as (M^T diag(f)) S^T (see above)
            np.matmul(MfT, selections[0][i:j].T, out=gain[:k].T)
            np.add(gain[:k], fill[:k], out=o)  # same shapes: no 16-wide broadcast loop
        else:
            _impact(selections[0][i:j], rows[i:j], MT, o, broken[:k], gain[:k])
        for s in selections[1:]:
            _impact(s[i:j], o, MT, o, broken[:k], gain[:k])
    return out


def _impact(s: NDArray[np.float64], p: NDArray[np.float64], MT: NDArray[np.float64],
            out: NDArray[np.float64], broken: NDArray[np.float64],
            gain: NDArray[np.float64]) -> None:
    """``out = p + (s * p) M`` in preallocated buffers (``out`` may be ``p``), the product
    as ``M^T (s * p)^T`` (``MT`` is ``M^T``)."""
    np.multiply(s, p, out=broken)
    np.matmul(MT, broken.T, out=gain.T)
    np.add(p, gain, out=out)


def _apply_in_place(b: NDArray[np.float64], f: NDArray[np.float64],
                    selections: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
    """:func:`apply_impacts` as one ``dgemm`` per impact adding to the output in place
    (``beta = 1``): ``p'^T = (diag(f) M)^T S^T + f`` for a shared feed's first impact,
    ``p'^T = M^T (S * p)^T + p^T`` for the others."""
    from scipy.linalg.blas import dgemm  # lazy: the CLI's small batches never need it

    m, n = selections[0].shape
    M = b.T - np.eye(n)
    # the feed on every row, the first term of the first impact (tile: a block copy, not
    # numpy's 16-wide broadcasting loop, which takes twice as long)
    out = np.tile(f, (m, 1)) if f.ndim == 1 else np.array(np.broadcast_to(f, (m, n)))
    rest = selections
    if f.ndim == 1:
        _add_product(dgemm, np.asfortranarray((f[:, None] * M).T), selections[0], out)
        rest = selections[1:]
    if rest:
        MT = np.asfortranarray(M.T)
        broken = np.empty((m, n))
        for s in rest:
            np.multiply(s, out, out=broken)
            _add_product(dgemm, MT, broken, out)
    return out


def _add_product(dgemm: Any, AT: NDArray[np.float64], x: NDArray[np.float64],
                 out: NDArray[np.float64]) -> None:
    """``out += x A`` for row-major ``x`` and ``out``: ``out^T += A^T x^T`` with ``AT`` the
    column-major ``A^T``; both transposes are views, so BLAS writes into ``out``."""
    res = dgemm(1.0, AT, x.T, beta=1.0, c=out.T, overwrite_c=True)
    if not np.may_share_memory(res, out):  # the wrapper had to copy (an unusual layout)
        out[...] = res.T
