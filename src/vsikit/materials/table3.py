"""The thesis's Table 3 as the records a new material database is seeded with.

Both ways of creating a database, SQLAlchemy's (:mod:`vsikit.materials.migrations`) and
the standard library's ``sqlite3`` (:mod:`vsikit.materials.sqlite_direct`), seed these
records, so a new database holds the same rows whichever path created it.

Examples
--------
>>> recs = table3_records()
>>> sorted({r.provenance for r in recs}), recs[0].params.source("f_mat")
(['published'], 'published')
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable

from vsikit.breakage.params import thesis_table3
from vsikit.materials.models import LABELLED, model_fields
from vsikit.materials.record import RockRecord

#: Where the seeded rows come from.
TABLE3_SOURCE = "Grunditz (2021) thesis, Table 3 (Paper C)"
TABLE3_NOTES = ("Published calibrated values; Table 3 gives no appearance coefficients, so beta "
                "is vsikit's default cubic; read in the energy convention vabs-mm-kj (x in mm, "
                "energies in kJ/kg, W = 0.5 v_abs^2; docs/model.md).")


def unique_names(labels: Iterable[str]) -> list[str]:
    """Labels made unique: every member of a repeated label gets `` #1``, `` #2``, ...

    >>> unique_names(["a", "b", "a"])
    ['a #1', 'b', 'a #2']
    """
    labels = list(labels)
    counts = Counter(labels)
    seen: Counter[str] = Counter()
    out = []
    for lab in labels:
        if counts[lab] > 1:
            seen[lab] += 1
            out.append(f"{lab} #{seen[lab]}")
        else:
            out.append(lab)
    return out


def rock_label(rock_type: str, site: str | None, top_size_mm: float | None) -> str:
    """``"Granite, Källered (16 mm)"``: the name vsikit gives a row that has none.

    >>> rock_label("Granite", "Tierp", 11.2)
    'Granite, Tierp (11.2 mm)'
    """
    label = rock_type
    if site:
        label += f", {site}"
    if top_size_mm is not None:
        label += f" ({top_size_mm:g} mm)"
    return label


def table3_records() -> list[RockRecord]:
    """The 19 rows of the thesis's Table 3 as records marked ``published``.

    >>> recs = table3_records()
    >>> len(recs), recs[0].name, recs[0].provenance
    (19, 'Diabase, Ubbarp (19 mm)', 'published')
    >>> [r.name for r in recs if "Gävle (11.2" in r.name]
    ['Granite, Gävle (11.2 mm) #1', 'Granite, Gävle (11.2 mm) #2']
    """
    rows = thesis_table3()
    names = unique_names(rock_label(r.rock_type, r.site, r.top_size_mm) for r in rows)
    return [RockRecord(name=n, rock_type=r.rock_type, site=r.site, location="Sweden",
                       top_size_mm=r.top_size_mm, feed_source=r.feed_source,
                       f_mat=r.params.f_mat, e0_min=r.params.e0_min, alpha=r.params.alpha,
                       beta=r.params.beta, provenance="published", data_source=TABLE3_SOURCE,
                       notes=TABLE3_NOTES, energy_convention=r.params.convention,
                       flags=r.flags, **{**model_fields(r.params),
                                         "param_sources": TABLE3_SOURCES})
            for n, r in zip(names, rows, strict=True)]


#: Where a Table 3 row's values come from: Eq. 1's three are the thesis's; the cubic, the
#: t-family and surface breakage are vsikit's defaults (Table 3 gives no appearance).
TABLE3_SOURCES: dict[str, str] = {
    **dict.fromkeys(LABELLED, "held"), **dict.fromkeys(("f_mat", "e0_min", "alpha"), "published"),
    **dict.fromkeys(("t10_max", "t10_rate_t_kwh", "fine_slope", "surface_rate_kg_kj",
                     "surface_size_ratio", "surface_slope"), "held")}
