"""Appearance (progeny) functions: the thesis's cubic (Eq. 2), the JK t10 family and its
energy-dependent form (progeny finer at higher impact energy).

An appearance function gives ``B(xi)``: the cumulative fraction of a parent's progeny
that passes a size ``xi`` times the parent's size (``0 < xi <= 1``). Every model here
has ``B(1) = 1`` enforced when the matrix is built (see :mod:`vsikit.breakage.matrix`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from vsikit.errors import InputError

#: Default cubic coefficients (beta1..beta4). They sum to 1 (so ``B(1) = 1``) and give a
#: progeny curve with about 57 % below half the parent size, 32 % below a quarter and
#: 14 % below a tenth: a plausible impact-breakage progeny for hard rock.
DEFAULT_BETA: tuple[float, float, float, float] = (0.0, 1.5, -0.9, 0.4)


@runtime_checkable
class Appearance(Protocol):
    """Anything with ``cumulative(xi) -> B``, vectorised over ``xi``."""

    def cumulative(self, xi: NDArray[np.float64]) -> NDArray[np.float64]:
        """Cumulative progeny fraction passing relative size ``xi``."""
        ...


@dataclass(frozen=True)
class CubicAppearance:
    """Thesis Eq. 2: ``B(xi) = beta1 + beta2 xi + beta3 xi^2 + beta4 xi^3``, clipped to [0, 1].

    >>> round(float(CubicAppearance().cumulative(np.array([0.5]))[0]), 3)
    0.575
    """

    beta: tuple[float, float, float, float] = DEFAULT_BETA

    def __post_init__(self) -> None:
        b = tuple(float(v) for v in self.beta)
        if len(b) != 4 or not all(np.isfinite(b)):
            raise InputError("beta needs four finite coefficients beta1..beta4", field="beta")
        object.__setattr__(self, "beta", b)

    def cumulative(self, xi: NDArray[np.float64]) -> NDArray[np.float64]:
        """``B(xi)`` clipped to [0, 1]."""
        return self.stacked_cumulative(np.array([self.beta]), xi)[0]

    @staticmethod
    def stacked_cumulative(betas: NDArray[np.float64], xi: NDArray[np.float64]
                           ) -> NDArray[np.float64]:
        """:meth:`cumulative` of ``k`` coefficient rows ``betas`` ``(k, 4)`` at once:
        shape ``(k,) + xi.shape``.

        >>> CubicAppearance.stacked_cumulative(np.array([DEFAULT_BETA]), np.array([0.5]))
        array([[0.575]])
        """
        bb = np.asarray(betas, dtype=float)
        x = np.asarray(xi, dtype=float)
        b1, b2, b3, b4 = (bb[:, i].reshape((-1,) + (1,) * x.ndim) for i in range(4))
        return np.clip(b1 + x * (b2 + x * (b3 + x * b4)), 0.0, 1.0)


@dataclass(frozen=True)
class T10Appearance:
    """The JK t10 family as a one-parameter progeny curve.

    ``t_n`` is the fraction passing ``1/n`` of the parent size; ``t10`` sets the
    fineness. vsikit uses the smooth family

        B(xi) = 1 - (1 - t10) ** (((1/xi - 1) / 9) ** (-shape))

    which passes through ``B(0.1) = t10``, tends to 1 at ``xi = 1`` and to 0 as
    ``xi -> 0``; ``shape`` (about 0.5 - 1.2) sets how fast fines fall off. ``t10`` may
    be given directly or from the specific energy with the JK relation
    ``t10 = A (1 - exp(-b Ecs))`` (``Ecs`` in kWh/t), see :meth:`from_energy`.

    >>> a = T10Appearance(t10=0.2)
    >>> round(float(a.cumulative(np.array([0.1]))[0]), 6)
    0.2
    """

    t10: float = 0.2
    shape: float = 0.8

    def __post_init__(self) -> None:
        if not 0.0 < self.t10 < 1.0:
            raise InputError(f"t10 must lie in (0, 1), got {self.t10}", field="t10")
        if self.shape <= 0:
            raise InputError(f"shape must be positive, got {self.shape}", field="shape")

    @classmethod
    def from_energy(cls, ecs_kwh_t: float, a_pct: float = 50.0, b: float = 1.0,
                    shape: float = 0.8) -> T10Appearance:
        """``t10 = A (1 - exp(-b Ecs))`` with ``A`` in % and ``Ecs`` in kWh/t.

        >>> round(T10Appearance.from_energy(1.0, 50.0, 1.0).t10, 4)
        0.3161
        """
        t10 = a_pct / 100.0 * (1.0 - np.exp(-b * ecs_kwh_t))
        return cls(float(np.clip(t10, 1e-6, 1 - 1e-6)), shape)

    def cumulative(self, xi: NDArray[np.float64]) -> NDArray[np.float64]:
        """``B(xi)``; exactly 1 at ``xi >= 1``."""
        x = np.clip(np.asarray(xi, dtype=float), 1e-12, 1.0)
        with np.errstate(divide="ignore", over="ignore"):
            expo = ((1.0 / x - 1.0) / 9.0) ** (-self.shape)
            out = 1.0 - (1.0 - self.t10) ** expo
        return np.where(x >= 1.0, 1.0, np.clip(out, 0.0, 1.0))


#: 1 kWh/t in J/kg.
J_KG_PER_KWH_T = 3600.0


@dataclass(frozen=True)
class EnergyT10Appearance:
    """Energy-dependent progeny: the t10 family with ``t10 = A (1 - exp(-b E))``.

    The progeny get finer as the impact energy rises (JK drop-weight relation): at a
    mass-specific impact energy ``E`` (kWh/t) the progeny curve is
    :class:`T10Appearance` with ``t10 = t10_max (1 - exp(-t10_rate E))``. The VSI model
    evaluates it at each tip speed's mean impact energy, so the product's shape, not only
    the broken share, responds to tip speed.

    Parameters
    ----------
    t10_max:
        ``A`` as a fraction (0 - 1): the finest t10 at very high energy.
    t10_rate:
        ``b`` in t/kWh: how fast t10 approaches ``A``.
    shape:
        Shape of the t10 family's curve (see :class:`T10Appearance`).

    Examples
    --------
    >>> app = EnergyT10Appearance(0.45, 1.0)
    >>> round(app.at_energy(1.0).t10, 4), round(app.at_energy(2.0).t10, 4)
    (0.2845, 0.3891)
    >>> round(float(app.cumulative(np.array([0.1]))[0]), 4)  # at 1 kWh/t
    0.2845
    """

    t10_max: float = 0.45
    t10_rate: float = 1.0
    shape: float = 0.8

    def __post_init__(self) -> None:
        if not 0.0 < self.t10_max < 1.0:
            raise InputError(f"t10_max must lie in (0, 1), got {self.t10_max}", field="t10_max")
        if not self.t10_rate > 0:
            raise InputError(f"t10_rate must be positive, got {self.t10_rate}",
                             field="t10_rate")
        if self.shape <= 0:
            raise InputError(f"shape must be positive, got {self.shape}", field="shape")

    def at_energy(self, energy_kwh_t: float) -> T10Appearance:
        """The progeny curve at a mass-specific impact energy (kWh/t)."""
        t10 = self.t10_max * (1.0 - np.exp(-self.t10_rate * max(float(energy_kwh_t), 0.0)))
        return T10Appearance(float(np.clip(t10, 1e-6, 1 - 1e-6)), self.shape)

    def cumulative(self, xi: NDArray[np.float64]) -> NDArray[np.float64]:
        """``B(xi)`` at 1 kWh/t (for plots; the VSI model uses :meth:`at_energy`)."""
        return self.at_energy(1.0).cumulative(xi)


def appearance_from_name(name: str, **params: float) -> Appearance:
    """Build an appearance model by name: ``"cubic"`` (``beta``), ``"t10"`` or ``"t10e"``."""
    key = name.lower()
    if key == "cubic":
        return CubicAppearance(**params)  # type: ignore[arg-type]
    if key in ("t10", "jk", "jk-t10"):
        return T10Appearance(**params)
    if key in ("t10e", "t10-energy"):
        return EnergyT10Appearance(**params)
    raise InputError(f"unknown appearance model {name!r}; use 'cubic', 't10' or 't10e'",
                     field="appearance")
