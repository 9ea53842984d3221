"""Appearance (progeny) functions: the thesis's cubic (Eq. 2) and the JK t10 family.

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
        b1, b2, b3, b4 = self.beta
        x = np.asarray(xi, dtype=float)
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


def appearance_from_name(name: str, **params: float) -> Appearance:
    """Build an appearance model by name: ``"cubic"`` (``beta``) or ``"t10"``."""
    key = name.lower()
    if key == "cubic":
        return CubicAppearance(**params)  # type: ignore[arg-type]
    if key in ("t10", "jk", "jk-t10"):
        return T10Appearance(**params)
    raise InputError(f"unknown appearance model {name!r}; use 'cubic' or 't10'",
                     field="appearance")
