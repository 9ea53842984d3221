"""Vogel-Peukert selection (thesis Eq. 1) with a size-scaled threshold, in any unit reading."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def threshold_energy_j_kg(x_m: ArrayLike, e0_min: float | NDArray[np.float64],
                          alpha: float | NDArray[np.float64], *,
                          size_unit_m: float = 1.0,
                          energy_unit_j_kg: float = 1.0) -> NDArray[np.float64]:
    """Mass-specific threshold energy ``W_m,min,i = E0_min * x_i ** (-alpha)`` in J/kg.

    ``x_m`` is the representative class size in **metres**; ``E0_min`` is read in the
    units of the rock's energy convention (:mod:`vsikit.breakage.convention`): ``x`` in
    units of ``size_unit_m`` and the result in units of ``energy_unit_j_kg``, converted
    here to J/kg. With ``alpha = 1`` it reduces to Vogel & Peukert's ``x W_m,min = const``.

    >>> round(float(threshold_energy_j_kg(0.01, 20.0, 1.0)), 6)
    2000.0
    >>> round(float(threshold_energy_j_kg(0.01, 20.0, 1.0, size_unit_m=1e-3,
    ...                                   energy_unit_j_kg=1e3)), 6)  # mm and kJ/kg
    2000.0
    """
    x = np.asarray(x_m, dtype=float) / size_unit_m
    return energy_unit_j_kg * e0_min * x ** (-alpha)


def selection(
    x_m: ArrayLike,
    energy_j_kg: ArrayLike,
    f_mat: float | NDArray[np.float64],
    e0_min: float | NDArray[np.float64],
    alpha: float | NDArray[np.float64],
    k: float = 1.0,
    *,
    size_unit_m: float = 1.0,
    energy_unit_j_kg: float = 1.0,
) -> NDArray[np.float64]:
    """Breakage probability ``S_i = 1 - exp(-f_mat x_i k max(0, W - W_m,min,i))``.

    Parameters
    ----------
    x_m:
        Representative class sizes (m), shape ``(n,)``.
    energy_j_kg:
        Mass-specific impact energy (J/kg); broadcasts against ``x_m`` (a scalar, one
        value per class, or a batch ``(m, n)``).
    f_mat:
        Material breakage property in the units that ``size_unit_m`` and
        ``energy_unit_j_kg`` set: kg/(kJ·mm) in the default convention, kg/(J·m) in the
        legacy si-vtip2.
    e0_min, alpha:
        Threshold scale (kJ/kg·mm^alpha by default; J/kg·m^alpha in si-vtip2) and size
        exponent, see :func:`threshold_energy_j_kg`. ``f_mat``, ``e0_min`` and ``alpha``
        may be arrays broadcasting against the others (several rocks at once).
    k:
        Number of impacts at this energy in Eq. 1 (the thesis's ``k``).
    size_unit_m, energy_unit_j_kg:
        Units of the rock's convention (SI by default): ``f_mat x W`` is evaluated with
        ``x`` in ``size_unit_m`` and ``W`` in ``energy_unit_j_kg``.

    Examples
    --------
    >>> s = selection([0.01, 0.001], 5000.0, f_mat=1.0, e0_min=20.0, alpha=1.0)
    >>> np.round(s, 4).tolist()
    [1.0, 0.0]
    """
    x = np.asarray(x_m, dtype=float)
    w = np.asarray(energy_j_kg, dtype=float)
    # in place on one temporary (a large batch's fresh temporaries cost more than the
    # arithmetic): the same operations in the same order as -expm1(-f x k max(0, W - Wmin))
    excess = np.asarray(w - threshold_energy_j_kg(x, e0_min, alpha, size_unit_m=size_unit_m,
                                                  energy_unit_j_kg=energy_unit_j_kg))
    np.maximum(excess, 0.0, out=excess)
    scale = 1.0 / (size_unit_m * energy_unit_j_kg)
    coef = -f_mat * scale * x * k
    if np.broadcast_shapes(np.shape(coef), excess.shape) == excess.shape:
        z = np.multiply(coef, excess, out=excess)
    else:
        z = coef * excess
    np.expm1(z, out=z)
    out = np.negative(z, out=z)
    return out if out.ndim else out[()]  # a scalar for scalar inputs, as before


def expected_selection(
    x_m: ArrayLike,
    energies_j_kg: ArrayLike,
    weights: ArrayLike,
    f_mat: float,
    e0_min: float,
    alpha: float,
    k: float = 1.0,
    *,
    size_unit_m: float = 1.0,
    energy_unit_j_kg: float = 1.0,
) -> NDArray[np.float64]:
    """Selection as the expectation of Eq. 1 over an energy distribution per class.

    Parameters
    ----------
    x_m:
        Class sizes (m), shape ``(n,)``.
    energies_j_kg:
        Energy bin values (J/kg), shape ``(..., n, n_e)`` or ``(n_e,)``.
    weights:
        Probability of each bin per class, same trailing shape; each row sums to 1.

    Examples
    --------
    >>> s = expected_selection([0.01], [[0.0, 5000.0]], [[0.5, 0.5]], 1.0, 20.0, 1.0)
    >>> round(float(s[0]), 4)
    0.5
    """
    x = np.asarray(x_m, dtype=float)[..., :, None]
    w = np.asarray(energies_j_kg, dtype=float)
    p = np.asarray(weights, dtype=float)
    s = selection(x, w, f_mat, e0_min, alpha, k, size_unit_m=size_unit_m,
                  energy_unit_j_kg=energy_unit_j_kg)
    return np.sum(p * s, axis=-1)
