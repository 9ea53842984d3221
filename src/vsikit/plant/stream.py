"""Streams: mass flow per size class (t/h) on a plant's size grid, plus water.

A :class:`Stream` stores the solids as one mass flow per class (coarse first, pan
last, as :class:`vsikit.psd.SizeGrid`), so sums and splits are plain vector sums and
conserve mass exactly. Water (t/h) rides along for moisture bookkeeping.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.errors import InputError
from vsikit.psd.distribution import PSD
from vsikit.psd.grid import SizeGrid
from vsikit.psd.resample import fraction_below


@dataclass(frozen=True, eq=False)
class Stream:
    """Solids mass flow per size class (t/h) and water (t/h) on a size grid.

    Parameters
    ----------
    grid:
        The plant's size grid.
    class_tph:
        Solids mass flow in each class (t/h), coarse first; non-negative.
    water_tph:
        Water carried by the stream (t/h), for moisture; 0 for dry material.

    Examples
    --------
    >>> g = SizeGrid((1.0, 4.0, 16.0))
    >>> s = Stream(g, [10.0, 30.0, 60.0])
    >>> a, b = s.split(0.25)
    >>> a.tph, b.tph, (a + b).tph
    (25.0, 75.0, 100.0)
    >>> round(s.percent_below(4.0), 6)
    90.0
    """

    grid: SizeGrid
    class_tph: NDArray[np.float64]
    water_tph: float = 0.0

    def __post_init__(self) -> None:
        m = np.array(self.class_tph, dtype=float)
        if m.shape != (self.grid.n_classes,):
            raise InputError(f"expected {self.grid.n_classes} class flows, got shape {m.shape}",
                             field="class_tph")
        if not np.all(np.isfinite(m)):
            raise InputError("class flows must be finite", field="class_tph")
        m = np.maximum(m, 0.0)
        m.flags.writeable = False
        object.__setattr__(self, "class_tph", m)
        object.__setattr__(self, "water_tph", max(float(self.water_tph), 0.0))

    # ------------------------------------------------------------------ construction
    @classmethod
    def trusted(cls, grid: SizeGrid, class_tph: NDArray[np.float64], water_tph: float = 0.0
                ) -> Stream:
        """A stream from a vector already known to be finite and non-negative (no checks).

        The solver's hot path uses it; everything else should call the constructor.
        """
        obj = object.__new__(cls)
        class_tph.flags.writeable = False  # (so the remembered total stays true)
        object.__setattr__(obj, "grid", grid)
        object.__setattr__(obj, "class_tph", class_tph)
        object.__setattr__(obj, "water_tph", float(water_tph))
        return obj

    @classmethod
    def empty(cls, grid: SizeGrid) -> Stream:
        """A stream carrying nothing."""
        return cls(grid, np.zeros(grid.n_classes))

    @classmethod
    def from_psd(cls, psd: PSD, tph: float | None = None, moisture_pct: float = 0.0) -> Stream:
        """A stream of ``tph`` t/h (default: the PSD's mass flow) with that PSD."""
        q = psd.mass_flow_tph if tph is None else float(tph)
        if q is None:
            raise InputError("a stream needs a mass flow (t/h)", field="mass_flow_tph")
        return cls(psd.grid, psd.fractions * q, water_for(q, moisture_pct))

    # ------------------------------------------------------------------ queries
    @property
    def tph(self) -> float:
        """Total solids mass flow (t/h); summed once (the class flows are read-only)."""
        q: float | None = self.__dict__.get("_tph")
        if q is None:
            q = float(self.class_tph.sum())
            object.__setattr__(self, "_tph", q)
        return q

    @property
    def moisture_pct(self) -> float:
        """Water as % of the wet mass (0 when the stream is empty)."""
        total = self.tph + self.water_tph
        return 100.0 * self.water_tph / total if total > 0 else 0.0

    @property
    def fractions(self) -> NDArray[np.float64]:
        """Class mass fractions (uniform when the stream is empty)."""
        q = self.tph
        if q <= 0:
            return np.full(self.grid.n_classes, 1.0 / self.grid.n_classes)
        return self.class_tph / q

    def psd(self, name: str = "") -> PSD:
        """The solids' PSD carrying this stream's mass flow."""
        return PSD(self.grid, self.fractions, self.tph, name)

    def percent_below(self, size_mm: float) -> float:
        """Mass % below ``size_mm`` (NaN for an empty stream)."""
        return float(self.percents_below((size_mm,))[0])

    def percents_below(self, sizes_mm: Sequence[float]) -> list[float]:
        """Mass % below each of ``sizes_mm`` (NaN for an empty stream): one passing curve
        for them all, the arithmetic of :meth:`PSD.percent_below`."""
        q = self.tph
        if not q > 0:
            return [float("nan")] * len(sizes_mm)
        g = self.grid
        passing = g.passing(self.class_tph / q)
        return [100.0 * float(fraction_below(g.sieves, passing, x)) for x in sizes_mm]

    # ------------------------------------------------------------------ arithmetic
    def __add__(self, other: Stream) -> Stream:
        if other.grid != self.grid:
            raise InputError("cannot mix streams on different size grids", field="grid")
        return Stream.trusted(self.grid, self.class_tph + other.class_tph,
                              self.water_tph + other.water_tph)

    def scaled(self, factor: float) -> Stream:
        """Every class (and the water) times ``factor``."""
        return Stream(self.grid, self.class_tph * factor, self.water_tph * factor)

    def split(self, fraction: float) -> tuple[Stream, Stream]:
        """``(fraction of it, the rest)``; the rest is the difference, so mass closes."""
        if not 0.0 <= fraction <= 1.0:
            raise InputError(f"split fraction must lie in 0 - 1, got {fraction}",
                             field="fraction")
        return self.partition(np.full(self.grid.n_classes, float(fraction)))

    def partition(self, to_first: ArrayLike) -> tuple[Stream, Stream]:
        """Split class by class: ``to_first[i]`` of class ``i`` goes to the first stream.

        The second stream is the feed minus the first, so the two always add up to the
        feed. Water splits in proportion to the solids (moisture is kept).
        """
        t = np.clip(np.asarray(to_first, dtype=float), 0.0, 1.0)
        first = self.class_tph * t
        second = np.maximum(self.class_tph - first, 0.0)
        if self.water_tph > 0:
            q = self.tph
            w1 = self.water_tph * (float(first.sum()) / q if q > 0 else 0.0)
        else:
            w1 = 0.0
        return (Stream.trusted(self.grid, first, w1),
                Stream.trusted(self.grid, second, self.water_tph - w1))

    def with_classes(self, class_tph: ArrayLike) -> Stream:
        """Another solids vector with this stream's water (crusher products)."""
        m = np.maximum(np.asarray(class_tph, dtype=float), 0.0)
        return Stream.trusted(self.grid, m, self.water_tph)


def water_for(solids_tph: float, moisture_pct: float) -> float:
    """Water (t/h) that gives ``moisture_pct`` % moisture (wet basis) on ``solids_tph``.

    >>> round(water_for(95.0, 5.0), 6)
    5.0
    """
    if not 0.0 <= moisture_pct < 100.0:
        raise InputError(f"moisture must lie in 0 - 100 %, got {moisture_pct}",
                         field="moisture_pct")
    return solids_tph * moisture_pct / (100.0 - moisture_pct)


def total(streams: list[Stream], grid: SizeGrid) -> Stream:
    """The sum of ``streams`` (an empty stream when there are none)."""
    out = Stream.empty(grid)
    for s in streams:
        out = out + s
    return out
