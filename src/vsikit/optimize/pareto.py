"""Pareto (non-dominated) filtering of evaluations: energy vs filler vs yield."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vsikit.optimize.objectives import OBJECTIVES, Evaluation

#: The metrics of the multi-objective mode, in the order energy, filler, yield.
PARETO_OBJECTIVES = tuple(OBJECTIVES[name][0] for name in ("energy", "filler", "yield"))


def non_dominated_mask(costs: NDArray[np.float64], rtol: float = 1e-9) -> NDArray[np.bool_]:
    """Rows of ``costs`` (all minimised) that no other row dominates; duplicates kept once.

    Values that differ by less than ``rtol`` times the largest magnitude in their column
    count as equal, so rounding noise of an iterative plant solve (a last-bit difference
    in filler) neither keeps a dominated setting nor drops a genuine one.

    >>> non_dominated_mask(np.array([[1, 5], [2, 2], [3, 3], [5, 1], [2, 2]])).tolist()
    [True, True, False, True, False]
    >>> non_dominated_mask(np.array([[1.0, 2.0 + 1e-15], [0.9, 2.0]])).tolist()
    [False, True]
    """
    c = np.asarray(costs, dtype=float)
    n = c.shape[0]
    tol = rtol * np.max(np.abs(c), axis=0) if n else np.zeros(0)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        if not keep[i]:
            continue
        others = np.delete(np.arange(n), i)
        le = np.all(c[others] <= c[i] + tol, axis=1)
        lt = np.any(c[others] < c[i] - tol, axis=1)
        if np.any(le & lt):
            keep[i] = False
            continue
        same = others[np.all(np.abs(c[others] - c[i]) <= tol, axis=1)]
        keep[same[same > i]] = False
    return keep


def non_dominated(evaluations: Sequence[Evaluation],
                  objectives: Sequence[str] = ("energy", "filler", "yield")) -> list[Evaluation]:
    """The evaluations no other one beats on every objective (finite values only)."""
    evs = [e for e in evaluations if all(math.isfinite(e.objective(o)) for o in objectives)]
    if not evs:
        return []
    costs = np.array([[e.objective(o) for o in objectives] for e in evs])
    mask = non_dominated_mask(costs)
    return [e for e, k in zip(evs, mask, strict=True) if k]
