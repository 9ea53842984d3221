"""The PSD type: mass fractions over a size grid, optionally with a mass flow (t/h)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.errors import InputError
from vsikit.psd.grid import FILLER_SIZE_MM, SizeGrid, as_grid
from vsikit.psd.resample import OversizeWarning, fraction_below, pxx_mm, resample_passing

#: How far the class fractions' sum may lie from 1: numpy's ``isclose(total, 1)`` with
#: ``atol=1e-9`` (and its default ``rtol=1e-5``), as plain float arithmetic.
_SUM_TOLERANCE = 1e-9 + 1e-5


@dataclass(frozen=True, eq=False)
class PSD:
    """A particle size distribution on a :class:`SizeGrid`.

    Parameters
    ----------
    grid:
        The size grid (classes coarse first, pan last).
    fractions:
        Mass fraction of each class; non-negative, summing to 1.
    mass_flow_tph:
        Optional mass flow carried by this PSD, in tonnes per hour.
    name:
        Optional label used in reports.

    Examples
    --------
    >>> psd = PSD.from_passing([0.063, 1, 4, 16], [2, 20, 55, 100])
    >>> round(psd.p50_mm, 2), round(psd.filler_pct, 1)
    (3.38, 2.0)
    """

    grid: SizeGrid
    fractions: NDArray[np.float64]
    mass_flow_tph: float | None = None
    name: str = field(default="")

    def __post_init__(self) -> None:
        f = np.array(self.fractions, dtype=float)  # a copy
        if f.shape != (self.grid.n_classes,):
            raise InputError(
                f"expected {self.grid.n_classes} class fractions, got shape {f.shape}",
                field="fractions")
        total = float(f.sum())  # NaN or infinite when any fraction is
        low = float(f.min())
        if (not math.isfinite(total) and not np.all(np.isfinite(f))) or low < -1e-12:
            raise InputError("class fractions must be finite and non-negative", field="fractions")
        if not abs(total - 1.0) <= _SUM_TOLERANCE:
            raise InputError(f"class fractions must sum to 1, got {total:.12g}", field="fractions")
        if low < 0.0:
            f = np.clip(f, 0.0, None)
        f.flags.writeable = False
        object.__setattr__(self, "fractions", f)
        if self.mass_flow_tph is not None:
            q = float(self.mass_flow_tph)
            if not np.isfinite(q) or q < 0:
                raise InputError(f"mass flow must be >= 0 t/h, got {q}", field="mass_flow_tph")
            object.__setattr__(self, "mass_flow_tph", q)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_passing(
        cls,
        sieves_mm: ArrayLike,
        passing_pct: ArrayLike,
        grid: SizeGrid | Sequence[float] | None = None,
        *,
        mass_flow_tph: float | None = None,
        name: str = "",
        source: str | None = None,
    ) -> PSD:
        """Build a PSD from cumulative % passing on any sieves (resampled onto ``grid``).

        A curve whose sieves reach above the grid's top sieve puts the mass coarser
        than that top sieve into the top class, and an :class:`OversizeWarning` naming
        ``source`` says how much (give a grid reaching the curve's top to keep it).

        >>> import warnings
        >>> with warnings.catch_warnings(record=True) as w:
        ...     warnings.simplefilter("always")
        ...     psd = PSD.from_passing([1, 63, 125], [5, 85, 100], source="feed.csv")
        >>> round(float(psd.fractions[0]), 3), "7.31 % of" in str(w[0].message)
        (0.15, True)
        """
        g = as_grid(grid)
        passing = resample_passing(sieves_mm, passing_pct, g, source=source)
        if passing[-1] < 1.0 - 1e-12:
            s_top = float(np.max(np.asarray(sieves_mm, dtype=float)))
            where = f"{source}: " if source else ""
            warnings.warn(
                f"{where}{100 * (1 - passing[-1]):.3g} % of the PSD is coarser than the grid's "
                f"top sieve {g.sieves[-1]:g} mm and is put in the top class; give a grid "
                f"reaching {s_top:g} mm (--sieves-mm, or [grid] in a plant file) to keep "
                "its size", OversizeWarning, stacklevel=2)
            passing = passing.copy()
            passing[-1] = 1.0
        return cls(g, g.fractions(passing), mass_flow_tph, name)

    @classmethod
    def from_mass(
        cls, grid: SizeGrid, masses: ArrayLike, *, name: str = "", per_hour: bool = True
    ) -> PSD:
        """Build a PSD from class masses (t/h when ``per_hour``); the total becomes the flow."""
        m = np.asarray(masses, dtype=float)
        total = float(m.sum())
        if total <= 0:
            raise InputError("total mass must be positive", field="masses")
        return cls(grid, m / total, total if per_hour else None, name)

    def with_mass_flow(self, mass_flow_tph: float | None) -> PSD:
        """The same distribution carrying another mass flow (t/h)."""
        return PSD(self.grid, self.fractions, mass_flow_tph, self.name)

    def renamed(self, name: str) -> PSD:
        """The same PSD with another label."""
        return PSD(self.grid, self.fractions, self.mass_flow_tph, name)

    # ------------------------------------------------------------------ queries
    @property
    def passing(self) -> NDArray[np.float64]:
        """Cumulative fraction (0 - 1) passing each grid sieve, sieves increasing."""
        return self.grid.passing(self.fractions)

    @property
    def passing_pct(self) -> NDArray[np.float64]:
        """Cumulative % passing each grid sieve, sieves increasing."""
        return 100.0 * self.passing

    @property
    def class_mass_tph(self) -> NDArray[np.float64]:
        """Mass flow in each class (t/h); needs ``mass_flow_tph``."""
        if self.mass_flow_tph is None:
            raise InputError("this PSD carries no mass flow", field="mass_flow_tph")
        return self.fractions * self.mass_flow_tph

    def pxx_mm(self, xx_pct: float) -> float:
        """Size (mm) at which ``xx_pct`` % passes (log-linear between sieves)."""
        return float(pxx_mm(self.grid.sieves, self.passing, xx_pct))

    @property
    def p20_mm(self) -> float:
        """Size (mm) at which 20 % passes."""
        return self.pxx_mm(20)

    @property
    def p50_mm(self) -> float:
        """Size (mm) at which 50 % passes."""
        return self.pxx_mm(50)

    @property
    def p80_mm(self) -> float:
        """Size (mm) at which 80 % passes."""
        return self.pxx_mm(80)

    def percent_below(self, size_mm: float) -> float:
        """Mass % below ``size_mm`` (log-linear between sieves)."""
        return 100.0 * float(fraction_below(self.grid.sieves, self.passing, size_mm))

    @property
    def filler_pct(self) -> float:
        """Mass % below 0.063 mm (filler)."""
        return self.percent_below(FILLER_SIZE_MM)

    @property
    def top_size_mm(self) -> float:
        """The smallest sieve that passes (almost) everything: 99.5 %."""
        k = int(np.argmax(self.passing >= 0.995))
        return float(self.grid.sieves[k])

    def summary(self) -> dict[str, float]:
        """P20/P50/P80 (mm) and filler (%) as a dict, for tables and JSON."""
        return {"P20_mm": self.p20_mm, "P50_mm": self.p50_mm, "P80_mm": self.p80_mm,
                "filler_pct": self.filler_pct}

    def to_table(self) -> list[tuple[float, float]]:
        """(sieve_mm, passing_pct) rows, sieves increasing."""
        return list(zip(self.grid.sieves.tolist(), self.passing_pct.tolist(), strict=True))

    def resampled(self, grid: SizeGrid) -> PSD:
        """This PSD on another grid (monotone resampling of its cumulative curve)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return PSD.from_passing(self.grid.sieves, self.passing_pct, grid,
                                    mass_flow_tph=self.mass_flow_tph, name=self.name)

    def __repr__(self) -> str:
        flow = f", {self.mass_flow_tph:.4g} t/h" if self.mass_flow_tph is not None else ""
        return (f"PSD({self.name or 'unnamed'}: P80 {self.p80_mm:.3g} mm, "
                f"filler {self.filler_pct:.2g} %{flow})")
