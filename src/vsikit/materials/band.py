"""Prediction for an untested site: every rock of its type, a central curve and a band.

A new site of a known geological type has no belt cuts, so there is no single right set of
breakage parameters. :func:`predict_band` predicts the product with every matching rock
record and reports

* the central prediction: the pointwise median (default) or mean of the members'
  cumulative passing curves, itself a valid PSD;
* the band: the pointwise minimum and maximum of the members' curves;
* the P20/P50/P80 and filler range over the members.

The central curve lies inside the band at every sieve, so its Pxx lie inside the members'
Pxx ranges.

Examples
--------
>>> from vsikit.materials import MaterialDatabase
>>> from vsikit.psd import RosinRammler
>>> db = MaterialDatabase.open("sqlite://")
>>> feed = RosinRammler(6.0, 1.3).to_psd()
>>> band = rock_type_band(db, "granite", feed, rotor_radius_m=0.255, tip_speed_m_s=70.0)
>>> len(band.members), bool(band.pxx_range(50)[0] <= band.central.p50_mm <= band.pxx_range(50)[1])
(5, True)

Table 3 has five granites (the Gävle 4 mm row among them: it breaks by surface breakage
with vsikit's progeny). Rows flagged ``duplicate``, ``non-breaking``, ``at-bound`` or
``poorly-determined`` are left out unless asked for (``include_flagged=True``).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from vsikit.errors import InputError
from vsikit.materials.record import RockRecord
from vsikit.materials.use import rock_for_use
from vsikit.psd import PSD
from vsikit.vsi import EnergySource, VSICrusher
from vsikit.vsi.crusher import EnergyMismatchWarning

if TYPE_CHECKING:
    from vsikit.materials.database import MaterialDatabase
    from vsikit.materials.use import StoredRocks

CENTRAL_METHODS = ("median", "mean")


@dataclass(frozen=True)
class PredictionBand:
    """Products of one feed and machine for several rocks, with their central curve and band.

    ``products[i]`` belongs to ``members[i]``; all PSDs share the feed's grid.
    """

    feed: PSD
    rotor_radius_m: float
    tip_speed_m_s: float
    members: tuple[RockRecord, ...]
    products: tuple[PSD, ...]
    central: PSD
    central_method: str
    energy_source: str

    @property
    def sieves_mm(self) -> NDArray[np.float64]:
        """The sieves (mm), increasing."""
        return self.feed.grid.sieves

    @property
    def member_passing_pct(self) -> NDArray[np.float64]:
        """Cumulative % passing of every member, shape ``(n_members, n_sieves)``."""
        return np.array([p.passing_pct for p in self.products])

    @property
    def min_passing_pct(self) -> NDArray[np.float64]:
        """Lower edge of the band: the smallest % passing at each sieve."""
        return self.member_passing_pct.min(axis=0)

    @property
    def max_passing_pct(self) -> NDArray[np.float64]:
        """Upper edge of the band: the largest % passing at each sieve."""
        return self.member_passing_pct.max(axis=0)

    def pxx_range(self, xx_pct: float) -> tuple[float, float]:
        """(smallest, largest) Pxx in mm over the members."""
        v = [p.pxx_mm(xx_pct) for p in self.products]
        return float(np.min(v)), float(np.max(v))

    def filler_range(self) -> tuple[float, float]:
        """(smallest, largest) filler % (below 0.063 mm) over the members."""
        v = [p.filler_pct for p in self.products]
        return float(np.min(v)), float(np.max(v))

    def member_table(self) -> list[dict[str, Any]]:
        """One row per member: id, name, parameters and P20/P50/P80/filler of its product."""
        rows = []
        for rec, prod in zip(self.members, self.products, strict=True):
            rows.append({"id": rec.id, "name": rec.name, "provenance": rec.provenance,
                         "top_size_mm": rec.top_size_mm, "f_mat": rec.f_mat,
                         "e0_min": rec.e0_min, "alpha": rec.alpha, **prod.summary()})
        return rows

    def as_dict(self) -> dict[str, Any]:
        """Plain values for JSON: curves, band, Pxx ranges and the members."""
        out: dict[str, Any] = {
            "tip_speed_m_s": self.tip_speed_m_s, "rotor_radius_m": self.rotor_radius_m,
            "energy_source": self.energy_source, "central_method": self.central_method,
            "n_members": len(self.members),
            "sieves_mm": self.sieves_mm.tolist(),
            "feed_passing_pct": self.feed.passing_pct.tolist(),
            "central_passing_pct": self.central.passing_pct.tolist(),
            "band_min_passing_pct": self.min_passing_pct.tolist(),
            "band_max_passing_pct": self.max_passing_pct.tolist(),
        }
        for xx in (20, 50, 80):
            lo, hi = self.pxx_range(xx)
            out[f"P{xx}_mm"] = {"central": self.central.pxx_mm(xx), "min": lo, "max": hi}
        lo, hi = self.filler_range()
        out["filler_pct"] = {"central": self.central.filler_pct, "min": lo, "max": hi}
        out["members"] = self.member_table()
        return out


def predict_band(feed: PSD, records: Sequence[RockRecord], rotor_radius_m: float,
                 tip_speed_m_s: float, *, energy_source: EnergySource | None = None,
                 impacts: int = 1, central: str = "median") -> PredictionBand:
    """Predict ``feed`` through one VSI with every record's rock; central curve and band.

    Parameters
    ----------
    feed:
        The feed PSD.
    records:
        The rocks to try (e.g. :meth:`MaterialDatabase.find`); at least one.
    rotor_radius_m, tip_speed_m_s:
        The machine (m, m/s).
    energy_source:
        Impact energies; ``None`` is the default analytic exit energy.
    impacts:
        Number of impacts ``k``.
    central:
        ``"median"`` (robust to one odd rock) or ``"mean"`` of the cumulative curves.
    """
    if not records:
        raise InputError("no rock records to predict with", field="rock_type")
    if central not in CENTRAL_METHODS:
        raise InputError(f"must be one of {', '.join(CENTRAL_METHODS)}, got {central!r}",
                         field="central")
    products = []
    describe = ""
    for rec in records:
        kw: dict[str, Any] = {} if energy_source is None else {"energy_source": energy_source}
        # rock_type_band keeps only rocks of this source; any other warns in the crusher
        rock = rock_for_use(rec, energy_source, allow_energy_mismatch=True)
        vsi = VSICrusher(rotor_radius_m, tip_speed_m_s, rock, impacts=impacts, **kw)
        describe = vsi.energy_source.describe()
        products.append(vsi.product(feed).renamed(rec.name))
    passing = np.array([p.passing for p in products])
    mid = np.median(passing, axis=0) if central == "median" else passing.mean(axis=0)
    mid = np.maximum.accumulate(np.clip(mid, 0.0, 1.0))
    grid = feed.grid
    frac = np.clip(grid.fractions(mid), 0.0, None)
    central_psd = PSD(grid, frac / frac.sum(), mass_flow_tph=feed.mass_flow_tph,
                      name=f"{central} of {len(records)} rocks")
    return PredictionBand(feed, float(rotor_radius_m), float(tip_speed_m_s), tuple(records),
                          tuple(products), central_psd, central, describe)


def rock_type_band(db: MaterialDatabase | StoredRocks, rock_type: str, feed: PSD,
                   rotor_radius_m: float, tip_speed_m_s: float, *, top_size_mm: float | None = None,
                   size_tolerance: float | None = None, include_flagged: bool = False,
                   same_energy: bool = True, **kwargs: Any) -> PredictionBand:
    """:func:`predict_band` with every record of ``rock_type`` (and near ``top_size_mm``).

    Records flagged ``duplicate``, ``non-breaking``, ``at-bound`` or ``poorly-determined``
    are left out unless ``include_flagged``. With ``same_energy`` (default) so are the
    records calibrated under an energy source other than ``energy_source`` (the default
    when not given; :mod:`vsikit.vsi.energy_id`), with an
    :class:`~vsikit.vsi.crusher.EnergyMismatchWarning` naming them; ``same_energy=False``
    keeps them (each then warns). No matching record raises
    :class:`~vsikit.errors.InputError` listing the known types.
    """
    from vsikit.vsi.energy_id import DEFAULT_SOURCE_ID, source_id

    find_kw = {} if size_tolerance is None else {"size_tolerance": size_tolerance}
    records = [r for r in db.find(rock_type, top_size_mm, **find_kw)
               if include_flagged or not r.excluded_from_bands]
    if not records:
        near = f" with a top size near {top_size_mm:g} mm" if top_size_mm is not None else ""
        raise InputError(f"no rock of type {rock_type!r}{near} in {db.url}; known types: "
                         f"{', '.join(db.rock_types())}", field="rock_type")
    if same_energy:
        source = kwargs.get("energy_source")
        used = DEFAULT_SOURCE_ID if source is None else source_id(source)
        other = [r for r in records if not r.source_id.accepts(used)]
        records = [r for r in records if r.source_id.accepts(used)]
        if other and not records:
            raise InputError(f"every {rock_type} rock was calibrated under another energy "
                             f"source than {used.text}: " + ", ".join(
                                 f"{r.name} ({r.energy_source})" for r in other)
                             + "; predict with their energy options, or allow the mismatch "
                             "(--allow-energy-mismatch)", field="rock_type")
        if other:
            warnings.warn(EnergyMismatchWarning(
                f"left out {len(other)} {rock_type} rock(s) calibrated under another energy "
                f"source than {used.text}: " + ", ".join(f"{r.name} ({r.energy_source})"
                                                         for r in other)), stacklevel=2)
    return predict_band(feed, records, rotor_radius_m, tip_speed_m_s, **kwargs)
