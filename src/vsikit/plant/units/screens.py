"""Vibrating screens: decks with partition curves (Plitt, Whiten) and a capacity model.

Each deck sends a share ``T(x)`` of each size class to its oversize (evaluated at the
class's representative size); its undersize feeds the next deck down. The partition is
diagonal, so the oversize and undersize always add up to the deck's feed.

Partition curves (``y = x / d50``):

- Plitt: ``T = 1 - exp(-0.693 y^m)``, ``m`` = ``sharpness``;
- Whiten: ``T = (exp(a y) - 1) / (exp(a y) + exp(a) - 2)``, ``a`` = ``sharpness``;

and with a bypass ``b`` (fines carried over) ``T' = b + (1 - b) T``.

Capacity, Karra-type (Karra 1979, as used in process simulators): the undersize a deck
can pass is ``A B C D E F x area`` t/h, with the basic capacity
``A = 12.13 h^0.32 - 10.3`` (h < 51 mm) or ``0.34 h + 14.41`` (t/h/m^2, aperture h in
mm), the oversize factor ``B`` (from the feed's share above h), the half-size factor
``C`` (share below h/2), the deck factor ``D = 1.1 - 0.1 deck``, a wet-screening
factor ``E`` and the bulk-density factor ``F = density / 1.6``. The load is the
undersize in the deck's feed over that capacity. Above a load of 1 vsikit lowers the
deck's efficiency: each class's passing share ``1 - T`` is divided by the load (only
what the cloth can pass goes through) and the result warns.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from vsikit.errors import InputError
from vsikit.plant.stream import Stream
from vsikit.plant.units.base import Unit, UnitOutput, check_range, float_tuple
from vsikit.psd.grid import SizeGrid
from vsikit.psd.resample import fraction_below

PARTITION_MODELS = ("plitt", "whiten")


def plitt_partition(x_mm: NDArray[np.float64], d50_mm: float, m: float) -> NDArray[np.float64]:
    """Plitt's share to oversize ``1 - exp(-0.693 (x/d50)^m)``.

    >>> round(float(plitt_partition(np.array([4.0]), 4.0, 3.0)[0]), 3)
    0.5
    """
    return -np.expm1(-0.693 * (np.asarray(x_mm, dtype=float) / d50_mm) ** m)


def whiten_partition(x_mm: NDArray[np.float64], d50_mm: float, a: float) -> NDArray[np.float64]:
    """Whiten's share to oversize ``(e^(a y) - 1) / (e^(a y) + e^a - 2)``, ``y = x / d50``.

    >>> round(float(whiten_partition(np.array([4.0]), 4.0, 4.0)[0]), 6)
    0.5
    """
    y = np.minimum(np.asarray(x_mm, dtype=float) / d50_mm, 700.0 / a)
    ey = np.exp(a * y)
    return (ey - 1.0) / (ey + np.exp(a) - 2.0)


def karra_basic_capacity(aperture_mm: float) -> float:
    """Karra's basic capacity A (t/h per m^2) for a square aperture ``h`` (mm).

    >>> round(karra_basic_capacity(4.0), 2)
    8.6
    """
    h = aperture_mm
    return max(12.13 * h**0.32 - 10.3, 0.5) if h < 51.0 else 0.34 * h + 14.41


def karra_oversize_factor(q_over: float) -> float:
    """Factor B from the feed's mass share above the aperture."""
    b = 1.6 - 1.2 * q_over if q_over <= 0.87 else 4.275 - 4.25 * q_over
    return max(b, 0.05)


def karra_half_size_factor(r_half: float) -> float:
    """Factor C from the feed's mass share below half the aperture."""
    if r_half <= 0.3:
        return 0.7 + 1.2 * r_half
    if r_half <= 0.55:
        return float(2.053 * r_half**0.564)
    return float(3.35 * r_half**1.37)


@dataclass(frozen=True, kw_only=True)
class Screen(Unit):
    """A one- or multi-deck vibrating screen.

    Ports: a single-deck screen has outlets ``over`` and ``under``; an N-deck screen
    ``over1`` (top deck) .. ``overN`` and ``under`` (through the bottom deck).

    Parameters
    ----------
    apertures_mm:
        Deck apertures (mm), top deck first, decreasing. ``with_param`` also takes
        ``aperture_mm`` (the bottom deck, whose undersize is the fines product) and
        ``deck1_aperture_mm``, ``deck2_aperture_mm``, ...
    partition:
        ``"plitt"`` or ``"whiten"``.
    sharpness:
        Plitt's m or Whiten's alpha (dimensionless; larger = sharper cut).
    d50_ratio:
        Cut size over aperture (d50 = ratio x aperture) when ``d50_mm`` is not given.
    d50_mm:
        Cut sizes (mm) per deck; overrides ``d50_ratio`` when given.
    bypass:
        Share of each class carried to the oversize regardless of size (0 - 1).
    area_m2:
        Screening area of each deck (m^2); ``None`` disables the capacity model.
    bulk_density_t_m3:
        Bulk density of the feed (t/m^3) for Karra's factor F.
    wet_factor:
        Karra's factor E (1 for dry screening, up to about 1.25 with spray water).
    power_kw_per_m2:
        Drive power per m^2 of deck area (kW/m^2); the vibrator draws it at any load.

    Examples
    --------
    >>> g = SizeGrid((1.0, 2.0, 4.0, 8.0, 16.0))
    >>> s = Screen(name="scr", apertures_mm=(4.0,), d50_mm=(4.0,), sharpness=3.0)
    >>> out = s.run({"feed": Stream(g, [20.0, 20.0, 20.0, 20.0, 20.0])}, g)
    >>> round(out.streams["over"].tph + out.streams["under"].tph, 12)
    100.0
    """

    apertures_mm: tuple[float, ...]
    partition: str = "plitt"
    sharpness: float = 3.0
    d50_ratio: float = 0.9
    d50_mm: tuple[float, ...] = ()
    bypass: float = 0.0
    area_m2: float | None = None
    bulk_density_t_m3: float = 1.6
    wet_factor: float = 1.0
    power_kw_per_m2: float = 1.5

    type_name: ClassVar[str] = "screen"
    aliases: ClassVar[dict[str, str]] = {"d50": "d50_mm"}

    def validate(self) -> None:
        ap = float_tuple(self.apertures_mm, "apertures_mm")
        object.__setattr__(self, "apertures_mm", ap)
        object.__setattr__(self, "d50_mm", float_tuple(self.d50_mm, "d50_mm"))
        if not ap:
            raise InputError("a screen needs at least one deck aperture", field="apertures_mm")
        for a in ap:
            check_range(a, "apertures_mm", 0.0, lo_open=True)
        if any(b >= a for a, b in itertools.pairwise(ap)):
            raise InputError("deck apertures must decrease from the top deck down",
                             field="apertures_mm")
        if self.d50_mm and len(self.d50_mm) != len(ap):
            raise InputError(f"d50_mm needs one value per deck ({len(ap)})", field="d50_mm")
        for d in self.d50_mm:
            check_range(d, "d50_mm", 0.0, lo_open=True)
        if self.partition not in PARTITION_MODELS:
            raise InputError(f"unknown partition model {self.partition!r}; use "
                             + " or ".join(PARTITION_MODELS), field="partition")
        check_range(self.sharpness, "sharpness", 0.0, 100.0, lo_open=True)
        check_range(self.d50_ratio, "d50_ratio", 0.0, 2.0, lo_open=True)
        check_range(self.bypass, "bypass", 0.0, 1.0, hi_open=True)
        if self.area_m2 is not None:
            check_range(self.area_m2, "area_m2", 0.0, lo_open=True)
        check_range(self.bulk_density_t_m3, "bulk_density_t_m3", 0.1, 10.0)
        check_range(self.wet_factor, "wet_factor", 0.5, 2.0)
        check_range(self.power_kw_per_m2, "power_kw_per_m2", 0.0)

    @property
    def n_decks(self) -> int:
        """Number of decks."""
        return len(self.apertures_mm)

    @property
    def cut_sizes_mm(self) -> tuple[float, ...]:
        """d50 of each deck (mm), top deck first."""
        return self.d50_mm or tuple(self.d50_ratio * a for a in self.apertures_mm)

    def output_ports(self) -> tuple[str, ...]:
        if self.n_decks == 1:
            return ("over", "under")
        return (*(f"over{k + 1}" for k in range(self.n_decks)), "under")

    def with_param(self, key: str, value: Any) -> Unit:
        ap = list(self.apertures_mm)
        if key == "aperture_mm" or (key.startswith("deck") and key.endswith("_aperture_mm")):
            k = len(ap) if key == "aperture_mm" else _deck_number(key, self)
            ap[k - 1] = check_range(value, f"{self.name}.{key}", 0.0, lo_open=True)
            try:
                return super().with_param("apertures_mm", tuple(ap))
            except InputError as exc:
                raise InputError(exc.message, field=f"{self.name}.{key}") from None
        return super().with_param(key, value)

    def partitions(self, grid: SizeGrid) -> NDArray[np.float64]:
        """Share to oversize per deck and class at nominal load, shape ``(decks, n)``."""
        return _partitions(self, grid)

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        feed = inputs["feed"]
        parts = self.partitions(grid)
        ports = self.output_ports()
        out: dict[str, Stream] = {}
        info: dict[str, float | str] = {}
        warn: list[str] = []
        loads: list[float] = []
        cum = grid.passing(feed.class_tph)  # t/h passing each sieve: the deck's feed
        for k in range(self.n_decks):
            t = parts[k]
            if self.area_m2 is not None:
                load, cap = self._deck_load(feed, cum, k)
                loads.append(load)
                info[f"deck{k + 1}_capacity_tph"] = cap
                info[f"deck{k + 1}_load"] = load
                if load > 1.0:
                    t = 1.0 - (1.0 - t) / load
                    warn.append(f"screen '{self.name}' deck {k + 1} ({self.apertures_mm[k]:g} "
                                f"mm) is overloaded: load {load:.2f} x capacity, "
                                "efficiency lowered")
            over, feed_next = feed.partition(t)
            cum_next = grid.passing(feed_next.class_tph)
            under_share = fraction_below(grid.sieves, cum, self.apertures_mm[k])
            passed = fraction_below(grid.sieves, cum_next, self.apertures_mm[k])
            if under_share > 0:
                info[f"deck{k + 1}_efficiency_pct"] = 100.0 * float(passed / under_share)
            out[ports[k]] = over
            feed, cum = feed_next, cum_next
        out["under"] = feed
        area = self.area_m2 or 0.0
        return UnitOutput(out, power_kw=self.power_kw_per_m2 * area,
                          load_ratio=max(loads) if loads else None, info=info,
                          warnings=tuple(warn))

    def deck_load(self, deck_feed: Stream, k: int) -> tuple[float, float]:
        """(load ratio, capacity t/h of undersize) of deck ``k`` (0 = top) for its feed."""
        return self._deck_load(deck_feed, deck_feed.grid.passing(deck_feed.class_tph), k)

    def _deck_load(self, deck_feed: Stream, cum: NDArray[np.float64], k: int
                   ) -> tuple[float, float]:
        """:meth:`deck_load` with the feed's t/h passing each sieve (``cum``) given."""
        assert self.area_m2 is not None
        q = deck_feed.tph
        if q <= 0:
            return 0.0, float("inf")
        h = self.apertures_mm[k]
        g = deck_feed.grid
        passing = cum / q
        under = float(fraction_below(g.sieves, passing, h))
        half = float(fraction_below(g.sieves, passing, h / 2.0))
        cap = (karra_basic_capacity(h) * karra_oversize_factor(1.0 - under)
               * karra_half_size_factor(half) * (1.1 - 0.1 * (k + 1)) * self.wet_factor
               * self.bulk_density_t_m3 / 1.6 * self.area_m2)
        return under * q / cap, cap


def _deck_number(key: str, screen: Screen) -> int:
    text = key[len("deck"):-len("_aperture_mm")]
    if not text.isdigit() or not 1 <= int(text) <= screen.n_decks:
        raise InputError(f"no such deck: the screen has {screen.n_decks}",
                         field=f"{screen.name}.{key}")
    return int(text)


@lru_cache(maxsize=256)
def _partitions(screen: Screen, grid: SizeGrid) -> NDArray[np.float64]:
    x = grid.representative_mm
    rows = []
    for d50 in screen.cut_sizes_mm:
        if screen.partition == "plitt":
            t = plitt_partition(x, d50, screen.sharpness)
        else:
            t = whiten_partition(x, d50, screen.sharpness)
        rows.append(screen.bypass + (1.0 - screen.bypass) * t)
    out = np.array(rows)
    out.flags.writeable = False
    return out
