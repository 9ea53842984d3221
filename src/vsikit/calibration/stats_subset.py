"""The two pieces of ``scipy.stats`` the calibration uses, without importing ``scipy.stats``.

Importing ``scipy.stats`` (every distribution, test and sampler) takes longer than a whole
``vsikit calibrate`` fit of an example site. The calibration needs only

* :data:`qmc`: ``qmc.LatinHypercube(d=..., seed=GENERATOR).random(n)`` and ``qmc.scale``,
  the multistart's candidate points: the same numbers, bit for bit, as
  :mod:`scipy.stats.qmc` (scrambled, strength 1, no optimisation; the engine draws from a
  child of the generator's seed sequence, as scipy's does);
* :data:`f`: ``f.ppf(q, dfn, dfd)``, the F distribution's quantile, which is
  :func:`scipy.special.fdtri` (``scipy.special`` is loaded by ``scipy.optimize`` anyway).

``tests/calibration/test_stats_subset.py`` compares both with ``scipy.stats``.

Examples
--------
>>> import numpy as np
>>> u = qmc.LatinHypercube(d=2, seed=np.random.default_rng(0)).random(4)
>>> sorted(np.floor(u[:, 0] * 4).astype(int).tolist())      # one point per stratum
[0, 1, 2, 3]
>>> qmc.scale(np.array([[0.5, 0.25]]), [0.0, -2.0], [2.0, 2.0]).tolist()
[[1.0, -1.0]]
>>> round(float(f.ppf(0.95, 4, 20)), 4)
2.8661
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


class LatinHypercube:
    """Scrambled Latin hypercube sampling in ``[0, 1)^d`` (``scipy.stats.qmc``'s default).

    Parameters
    ----------
    d:
        Dimension (number of parameters).
    seed:
        A :class:`numpy.random.Generator` (the engine draws from a child of its seed
        sequence), an int or ``None`` (a new generator from it).
    """

    def __init__(self, d: int, *, seed: Any = None) -> None:
        if not np.issubdtype(type(d), np.integer) or d < 0:
            raise ValueError("d must be a non-negative integer value")
        self.d = d
        if isinstance(seed, np.random.Generator):
            bits = seed.bit_generator
            child = bits.seed_seq.spawn(1)[0]  # type: ignore[attr-defined]
            self.rng = np.random.Generator(type(bits)(child))
        else:
            self.rng = np.random.default_rng(seed)

    def random(self, n: int = 1) -> NDArray[np.float64]:
        """``n`` points, one in each of the ``n`` strata of every coordinate."""
        samples = self.rng.uniform(size=(n, self.d))
        perms = np.tile(np.arange(1, n + 1), (self.d, 1))
        for i in range(self.d):
            self.rng.shuffle(perms[i, :])
        return np.asarray((perms.T - samples) / n, dtype=np.float64)


def scale(sample: ArrayLike, l_bounds: ArrayLike, u_bounds: ArrayLike) -> NDArray[np.float64]:
    """Points of the unit hypercube mapped onto the box ``[l_bounds, u_bounds]``."""
    s = np.asarray(sample)
    if s.ndim != 2:
        raise ValueError("Sample is not a 2D array")
    lower = np.broadcast_to(l_bounds, s.shape[1])
    upper = np.broadcast_to(u_bounds, s.shape[1])
    if not np.all(lower < upper):
        raise ValueError("Bounds are not consistent 'l_bounds' < 'u_bounds'")
    if s.max() > 1.0 or s.min() < 0.0:
        raise ValueError("Sample is not in unit hypercube")
    return np.asarray(s * (upper - lower) + lower, dtype=np.float64)


def _f_ppf(q: float, dfn: float, dfd: float) -> np.float64:
    """Quantile ``q`` of the F distribution with ``dfn`` and ``dfd`` degrees of freedom
    (``scipy.stats.f.ppf``: 0 at ``q = 0``, infinite at 1, NaN outside)."""
    from scipy.special import fdtri

    if not (dfn > 0 and dfd > 0 and 0 <= q <= 1):
        return np.float64(np.nan)
    if q == 0:
        return np.float64(0.0)
    if q == 1:
        return np.float64(np.inf)
    return np.float64(fdtri(dfn, dfd, q))


#: ``scipy.stats.qmc``'s Latin hypercube and scaling.
qmc = SimpleNamespace(LatinHypercube=LatinHypercube, scale=scale)
#: ``scipy.stats.f``'s quantile function.
f = SimpleNamespace(ppf=_f_ppf)
