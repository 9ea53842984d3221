"""Strength per size: Eq. 1 in parameters that two-speed cuts fix, and a log-normal strength.

**Eq. 1 reparametrised** (``E50_ref``, ``e_scale_ref`` and ``alpha``).

Table 3 gives each rock as ``(f_mat, E0_min, alpha)``. With the DEM's spread of impact
energies, each energy quantile selects a class almost like a step, so ``f_mat`` hardly
changes a product while the energy that breaks a class does. The same rock written as

* ``e50_ref``: the one-impact energy that selects half of the reference size ``x_ref``
  (``S = 0.5`` at ``W = E50``): ``E50 = E0_min x_ref^(-alpha) + ln 2 / (f_mat x_ref)``;
* ``e_scale_ref``: the excess energy over the threshold that selects ``1 - 1/e`` of
  ``x_ref``, ``1 / (f_mat x_ref)`` (the sharpness of one quantile's selection);
* ``alpha``: the threshold's size exponent, unchanged,

is an exact, invertible mapping (:func:`to_e50`, :func:`from_e50`); every value is in the
rock's energy convention (default ``vabs-mm-kj``: ``x_ref`` in mm, energies in kJ/kg).
A calibration can fit ``log E50_ref`` and ``alpha`` (what the cuts fix) and hold
``e_scale_ref`` from the rock type.

**Log-normal strength** (``selection="lognormal"`` of
:class:`~vsikit.breakage.RockParameters`, :func:`lognormal_selection`). Single-particle
impact tests give the mass-specific energy that breaks a particle of size ``x`` as a
log-normal distribution whose median falls with size (Tavares & King 1998; the UFRJ
mechanistic model of Tavares and Carvalho): one impact at ``E`` breaks

    S(x, E) = Phi( ln(E / E50(x)) / sigma ),    E50(x) = E50_ref (x / x_ref)^(-phi)

with ``E50_ref`` the median (kJ/kg) at ``x_ref`` = :data:`X_REF_MM` (10 mm), ``sigma``
the spread of particle strengths (dimensionless, log) and ``phi`` the size exponent. Under
this selection the rock's t-family is evaluated at the size-normalised energy
``E E50_ref / E50(x)`` (:func:`normalised_energy_factor`): the progeny's fineness follows
``E / E50(x)``, as in the UFRJ model's ``t10 = A (1 - exp(-b' E / E50))``.

Examples
--------
>>> e50, scale, a = to_e50(1.36, 15.45, 0.85)  # Källered, 10 mm reference
>>> round(e50, 4), round(scale, 5), a
(2.2333, 0.07353, 0.85)
>>> f, e0, a = from_e50(e50, scale, a)
>>> round(f, 10), round(e0, 10), a
(1.36, 15.45, 0.85)
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.breakage.normal_cdf import normal_cdf
from vsikit.errors import InputError

#: Reference size of the reparametrisation (mm in the default convention).
X_REF_MM = 10.0
LN2 = math.log(2.0)


def to_e50(f_mat: float, e0_min: float, alpha: float, x_ref: float = X_REF_MM
           ) -> tuple[float, float, float]:
    """``(E50_ref, e_scale_ref, alpha)`` of a rock given as ``(f_mat, E0_min, alpha)``.

    >>> to_e50(1.0, 0.0, 1.0, x_ref=1.0)[0] == LN2
    True
    """
    if not (f_mat > 0 and x_ref > 0 and e0_min >= 0):
        raise InputError("f_mat and x_ref must be positive, E0_min >= 0", field="f_mat")
    scale = 1.0 / (f_mat * x_ref)
    return float(e0_min * x_ref ** (-alpha) + LN2 * scale), float(scale), float(alpha)


def from_e50(e50_ref: float, e_scale_ref: float, alpha: float, x_ref: float = X_REF_MM
             ) -> tuple[float, float, float]:
    """``(f_mat, E0_min, alpha)`` of a rock given as ``(E50_ref, e_scale_ref, alpha)``.

    ``E50_ref`` must be at least ``ln 2 e_scale_ref`` (a threshold >= 0).

    >>> from_e50(0.5, 1.0, 1.0)
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'e50_ref': must be at least ln 2 x e_scale_ref = 0.693, got 0.5
    """
    if not (e_scale_ref > 0 and x_ref > 0):
        raise InputError("must be positive", field="e_scale_ref")
    threshold = e50_ref - LN2 * e_scale_ref
    if threshold < -1e-12 * max(1.0, abs(e50_ref)):
        raise InputError(f"must be at least ln 2 x e_scale_ref = {LN2 * e_scale_ref:.3g}, "
                         f"got {e50_ref:g}", field="e50_ref")
    return (float(1.0 / (e_scale_ref * x_ref)), float(max(threshold, 0.0) * x_ref ** alpha),
            float(alpha))


def median_strength_j_kg(x_m: ArrayLike, e50_kj_kg: float, size_exp: float
                         ) -> NDArray[np.float64]:
    """Median breakage energy ``E50(x) = E50_ref (x / x_ref)^(-phi)`` in J/kg.

    ``x_m`` in metres; ``e50_kj_kg`` is ``E50_ref`` in kJ/kg at ``x_ref`` = 10 mm.

    >>> median_strength_j_kg([0.01, 0.0025], 3.0, 0.5).round(1).tolist()
    [3000.0, 6000.0]
    """
    x_mm = np.asarray(x_m, dtype=float) * 1e3
    return 1e3 * e50_kj_kg * (x_mm / X_REF_MM) ** (-size_exp)


def lognormal_selection(x_m: ArrayLike, energy_j_kg: ArrayLike, e50_kj_kg: float,
                        strength_sd: float, size_exp: float) -> NDArray[np.float64]:
    """Share of particles of size ``x_m`` (m) that one impact at ``energy_j_kg`` breaks.

    ``S = Phi(ln(E / E50(x)) / sigma)``; ``x_m`` broadcasts against ``energy_j_kg`` (give
    ``x_m[:, None]`` for energies per class and quantile). An energy of 0 breaks nothing.

    >>> s = lognormal_selection([0.01], [[1500.0, 3000.0, 6000.0]], 3.0, 0.5, 0.5)
    >>> s.round(4).tolist()
    [[0.0828, 0.5, 0.9172]]
    """
    e = np.asarray(energy_j_kg, dtype=float)
    e50 = median_strength_j_kg(x_m, e50_kj_kg, size_exp)
    with np.errstate(divide="ignore"):
        z = np.log(np.maximum(e, 0.0) / e50) / strength_sd
    return normal_cdf(z)


def normalised_energy_factor(x_m: ArrayLike, size_exp: float) -> NDArray[np.float64]:
    """``E50_ref / E50(x) = (x / x_ref)^phi``: what turns an impact energy into the energy
    a particle of the reference size would need for the same ``E / E50``.

    >>> normalised_energy_factor([0.01, 0.0025], 0.5).tolist()
    [1.0, 0.5]
    """
    return (np.asarray(x_m, dtype=float) * 1e3 / X_REF_MM) ** size_exp


def eq1_strength(f_mat: float, e0_min: float, alpha: float, x_ref: float = X_REF_MM
                 ) -> tuple[float, float]:
    """``(E50_ref, phi)`` of an Eq. 1 rock: its one-impact median energy at ``x_ref`` (the
    rock's units) and the local size exponent ``-d ln E50 / d ln x`` there.

    ``E50(x) = E0_min x^(-alpha) + ln 2 / (f_mat x)``, so ``phi`` lies between ``alpha``
    and 1 (Källered: 0.853). What a log-normal rock's prior takes from Eq. 1 rocks.

    >>> e50, phi = eq1_strength(1.36, 15.45, 0.85)
    >>> round(e50, 4), round(phi, 3)
    (2.2333, 0.853)
    """
    e50, scale, _ = to_e50(f_mat, e0_min, alpha, x_ref)
    threshold = e0_min * x_ref ** (-alpha)
    return e50, float((alpha * threshold + LN2 * scale) / e50)
