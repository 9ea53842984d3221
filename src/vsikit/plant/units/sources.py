"""Feed sources and product piles: where mass enters and leaves a plant."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from vsikit.errors import InputError
from vsikit.plant.stream import Stream, water_for
from vsikit.plant.units.base import Unit, UnitOutput, check_range, float_tuple
from vsikit.psd.distribution import PSD
from vsikit.psd.fitting import GatesGaudinSchuhmann, RosinRammler
from vsikit.psd.grid import SizeGrid


@dataclass(frozen=True, kw_only=True)
class FeedSource(Unit):
    """A fresh-feed source: a PSD and a rate.

    The PSD is given as cumulative % passing (``sieves_mm`` and ``passing_pct``, e.g.
    read from a CSV by the plant-file loader), or as a Rosin-Rammler curve
    (``x63_mm``, ``rr_n``), or as a Gates-Gaudin-Schuhmann curve (``top_size_mm``,
    ``ggs_m``). Exactly one description must be given.

    Parameters
    ----------
    rate_tph:
        Solids feed rate (t/h).
    sieves_mm, passing_pct:
        A measured curve (resampled onto the plant grid with PCHIP on log size).
    x63_mm, rr_n:
        Rosin-Rammler size (mm) and uniformity.
    top_size_mm, ggs_m:
        Gates-Gaudin-Schuhmann top size (mm) and slope.
    moisture_pct:
        Moisture, % of wet mass.
    source_file:
        Where the curve came from (for reports only).

    Examples
    --------
    >>> f = FeedSource(name="feed", rate_tph=100.0, x63_mm=8.0, rr_n=1.2)
    >>> out = f.run({}, SizeGrid.default())
    >>> round(out.streams["out"].tph, 9)
    100.0
    """

    rate_tph: float
    sieves_mm: tuple[float, ...] = ()
    passing_pct: tuple[float, ...] = ()
    x63_mm: float | None = None
    rr_n: float | None = None
    top_size_mm: float | None = None
    ggs_m: float | None = None
    moisture_pct: float = 0.0
    source_file: str = ""

    type_name: ClassVar[str] = "feed"
    input_ports: ClassVar[tuple[str, ...]] = ()

    def validate(self) -> None:
        check_range(self.rate_tph, "rate_tph", 0.0)
        object.__setattr__(self, "sieves_mm", float_tuple(self.sieves_mm, "sieves_mm"))
        object.__setattr__(self, "passing_pct", float_tuple(self.passing_pct, "passing_pct"))
        check_range(self.moisture_pct, "moisture_pct", 0.0, 100.0, hi_open=True)
        given = [bool(self.sieves_mm or self.passing_pct), self.x63_mm is not None or
                 self.rr_n is not None, self.top_size_mm is not None or self.ggs_m is not None]
        if sum(given) != 1:
            raise InputError("give exactly one feed PSD: a curve (csv or sieves_mm + "
                             "passing_pct), Rosin-Rammler (x63_mm, rr_n) or GGS "
                             "(top_size_mm, ggs_m)", field="psd")
        if given[0] and len(self.sieves_mm) != len(self.passing_pct):
            raise InputError("sieves_mm and passing_pct need the same length",
                             field="passing_pct")
        if given[1]:
            if self.x63_mm is None or self.rr_n is None:
                raise InputError("Rosin-Rammler needs both x63_mm and rr_n", field="rr_n")
            check_range(self.x63_mm, "x63_mm", 0.0, lo_open=True)
            check_range(self.rr_n, "rr_n", 0.0, lo_open=True)
        if given[2]:
            if self.top_size_mm is None or self.ggs_m is None:
                raise InputError("GGS needs both top_size_mm and ggs_m", field="ggs_m")
            check_range(self.top_size_mm, "top_size_mm", 0.0, lo_open=True)
            check_range(self.ggs_m, "ggs_m", 0.0, lo_open=True)

    def output_ports(self) -> tuple[str, ...]:
        return ("out",)

    def feed_psd(self, grid: SizeGrid) -> PSD:
        """The feed's PSD on ``grid`` with the feed rate."""
        return PSD(grid, _feed_fractions(self, grid), self.rate_tph, self.name)

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        frac = _feed_fractions(self, grid)
        return UnitOutput({"out": Stream(grid, frac * self.rate_tph,
                                         water_for(self.rate_tph, self.moisture_pct))})


@lru_cache(maxsize=256)
def _feed_fractions(feed: FeedSource, grid: SizeGrid) -> NDArray[np.float64]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if feed.sieves_mm:
            psd = PSD.from_passing(feed.sieves_mm, feed.passing_pct, grid,
                                   source=feed.source_file or None)
        elif feed.x63_mm is not None and feed.rr_n is not None:
            psd = RosinRammler(feed.x63_mm, feed.rr_n).to_psd(grid)
        else:
            assert feed.top_size_mm is not None and feed.ggs_m is not None
            psd = GatesGaudinSchuhmann(feed.top_size_mm, feed.ggs_m).to_psd(grid)
    frac = np.array(psd.fractions)
    frac.flags.writeable = False
    return frac


@dataclass(frozen=True)
class SpecLimit:
    """A grading limit: between ``min_pct`` and ``max_pct`` % passing ``sieve_mm``.

    >>> SpecLimit(4.0, 85.0, 100.0).check(90.0)
    True
    """

    sieve_mm: float
    min_pct: float = 0.0
    max_pct: float = 100.0

    def __post_init__(self) -> None:
        check_range(self.sieve_mm, "sieve_mm", 0.0, lo_open=True)
        check_range(self.min_pct, "min_pct", 0.0, 100.0)
        check_range(self.max_pct, "max_pct", self.min_pct, 100.0)

    def check(self, passing_pct: float) -> bool:
        """Whether a passing value meets this limit."""
        return self.min_pct - 1e-9 <= passing_pct <= self.max_pct + 1e-9


@dataclass(frozen=True, kw_only=True)
class Product(Unit):
    """A product pile or stockpile (a sink), with an optional grading specification.

    Parameters
    ----------
    spec:
        Grading limits on % passing given sieves.
    min_rate_tph, max_rate_tph:
        Optional bounds on the rate to this pile (t/h).

    Examples
    --------
    >>> p = Product(name="sand", spec=(SpecLimit(4.0, 85.0),))
    >>> g = SizeGrid((1.0, 4.0, 16.0))
    >>> out = p.report(Stream(g, [5.0, 45.0, 50.0]))
    >>> out.info["spec_met"]
    'yes'
    """

    spec: tuple[SpecLimit, ...] = ()
    min_rate_tph: float | None = None
    max_rate_tph: float | None = None

    type_name: ClassVar[str] = "product"

    def validate(self) -> None:
        for s in self.spec:
            if not isinstance(s, SpecLimit):
                raise InputError("spec entries need sieve_mm, min_pct and max_pct",
                                 field="spec")
        if self.min_rate_tph is not None:
            check_range(self.min_rate_tph, "min_rate_tph", 0.0)
        if self.max_rate_tph is not None:
            check_range(self.max_rate_tph, "max_rate_tph", self.min_rate_tph or 0.0)

    def output_ports(self) -> tuple[str, ...]:
        return ()

    def check(self, stream: Stream) -> list[dict[str, object]]:
        """One row per limit: sieve, limits, value and whether it is met."""
        rows: list[dict[str, object]] = []
        values = stream.percents_below([lim.sieve_mm for lim in self.spec])
        q = stream.tph
        for lim, v in zip(self.spec, values, strict=True):
            rows.append({"limit": f"passing {lim.sieve_mm:g} mm", "min": lim.min_pct,
                         "max": lim.max_pct, "value": v,
                         "met": bool(q > 0 and lim.check(v))})
        if self.min_rate_tph is not None or self.max_rate_tph is not None:
            lo = self.min_rate_tph or 0.0
            hi = self.max_rate_tph if self.max_rate_tph is not None else float("inf")
            rows.append({"limit": "rate t/h", "min": lo, "max": hi, "value": q,
                         "met": bool(lo - 1e-9 <= q <= hi + 1e-9)})
        return rows

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        """A sink has no outlets; the specification is checked by :meth:`report`."""
        return UnitOutput({})

    def report(self, feed: Stream, rows: list[dict[str, object]] | None = None) -> UnitOutput:
        """The spec check of the final feed as a unit output (info and warnings); ``rows``:
        :meth:`check`'s rows of ``feed`` when already made (the solver makes them once)."""
        rows = self.check(feed) if rows is None else rows
        failed = [str(r["limit"]) for r in rows if not r["met"]]
        warn = (f"product '{self.name}' misses its specification: " + ", ".join(failed),) \
            if failed else ()
        info: dict[str, float | str] = {"spec_met": "no" if failed else "yes"} if rows else {}
        return UnitOutput({}, info=info, warnings=warn)
