"""A rock record as the columns of a stored row, and back, without the database layer.

The material database's tables are declared once, as SQLAlchemy ORM classes
(:mod:`vsikit.materials.schema`). What a row holds and how a record becomes one is here,
free of SQLAlchemy, so that the SQLAlchemy path and the standard library's ``sqlite3``
path (:mod:`vsikit.materials.sqlite_direct`, which ``vsikit predict --material`` takes)
write and read the same values:

* :func:`row_values`: the column values of a record (``id`` left out);
* :func:`to_record`: the record of a row (any object with the columns as attributes: an
  ORM row or a ``sqlite3`` row by name);
* :data:`SQLITE_DDL`: the statements SQLAlchemy's ``create_all`` issues for a new SQLite
  database at :data:`CURRENT_VERSION`, word for word (``tests/materials`` compiles the ORM
  tables and compares);
* :func:`sqlite_time` / :func:`parse_time`: how SQLAlchemy stores and reads a time in
  SQLite.

Examples
--------
>>> from vsikit.materials.record import RockRecord
>>> rec = RockRecord(name="Test granite", rock_type="granite", f_mat=1.2, e0_min=17.0,
...                  alpha=0.88, top_size_mm=16.0)
>>> values = row_values(rec)
>>> values["beta1"] == rec.beta[0], values["progeny_model"], values["surface"]
(True, 'cubic', None)
>>> from types import SimpleNamespace
>>> back = to_record(SimpleNamespace(id=7, **values))
>>> back == rec.with_values(id=7), back.created_at.tzinfo is not None
(True, True)
>>> sqlite_time(parse_time("2026-01-02 03:04:05.000006"))
'2026-01-02 03:04:05.000006'
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from vsikit.breakage.convention import LEGACY_CONVENTION
from vsikit.materials.record import RockRecord
from vsikit.vsi.energy_id import EnergySourceId

#: The schema version this vsikit writes and reads.
CURRENT_VERSION = 6

#: The DDL of a new SQLite database at :data:`CURRENT_VERSION`: exactly what SQLAlchemy's
#: ``Base.metadata.create_all`` issues for :mod:`vsikit.materials.schema`'s tables, in its
#: order (a test compares it with the compiled ORM tables).
SQLITE_DDL = (
    "CREATE TABLE rocks (\n\tid INTEGER NOT NULL, \n\tname VARCHAR(200) NOT NULL, "
    "\n\trock_type VARCHAR(100) NOT NULL, \n\tsite VARCHAR(200), \n\tlocation VARCHAR(200), "
    "\n\ttop_size_mm FLOAT, \n\tfeed_source VARCHAR(100), \n\tf_mat FLOAT NOT NULL, "
    "\n\te0_min FLOAT NOT NULL, \n\talpha FLOAT NOT NULL, \n\tbeta1 FLOAT NOT NULL, "
    "\n\tbeta2 FLOAT NOT NULL, \n\tbeta3 FLOAT NOT NULL, \n\tbeta4 FLOAT NOT NULL, "
    "\n\tprovenance VARCHAR(20) NOT NULL, \n\tcreated_at DATETIME, \n\tdata_source TEXT, "
    "\n\tfit_rms_pct FLOAT, \n\tnotes TEXT, \n\tenergy_convention VARCHAR(40), "
    "\n\tflags TEXT, \n\tuncertainty TEXT, \n\tenergy_kind VARCHAR(20), "
    "\n\tenergy_params TEXT, \n\tprogeny_model VARCHAR(40), \n\tprogeny_params TEXT, "
    "\n\tsurface TEXT, \n\tparam_sources TEXT, \n\tstrength TEXT, \n\tPRIMARY KEY (id)\n)",
    "CREATE INDEX ix_rocks_rock_type ON rocks (rock_type)",
    "CREATE UNIQUE INDEX ix_rocks_name ON rocks (name)",
    "CREATE TABLE schema_version (\n\tversion INTEGER NOT NULL, \n\tapplied_at DATETIME, "
    "\n\tdescription TEXT, \n\tPRIMARY KEY (version)\n)",
)


def utc_now() -> datetime:
    """The current UTC time as a naive datetime (how the tables store times)."""
    return datetime.now(UTC).replace(tzinfo=None)


def sqlite_time(when: datetime) -> str:
    """``when`` as SQLAlchemy's SQLite ``DATETIME`` stores it (always six digits of
    microseconds)."""
    return (f"{when.year:04d}-{when.month:02d}-{when.day:02d} {when.hour:02d}:"
            f"{when.minute:02d}:{when.second:02d}.{when.microsecond:06d}")


def parse_time(text: str | None) -> datetime | None:
    """A stored SQLite ``DATETIME`` read back as SQLAlchemy reads it
    (``datetime.fromisoformat``); ``None`` stays ``None``."""
    return None if text is None else datetime.fromisoformat(text)


def row_values(rec: RockRecord, created_at: datetime | None = None) -> dict[str, Any]:
    """Column values of ``rec`` for an insert or update (``id`` left out).

    The time stored is ``created_at``, else the record's own, else now (UTC).
    """
    b1, b2, b3, b4 = rec.beta
    when = created_at if created_at is not None else rec.created_at
    if when is None:
        when = utc_now()
    elif when.tzinfo is not None:
        when = when.astimezone(UTC).replace(tzinfo=None)
    return {"name": rec.name, "rock_type": rec.rock_type, "site": rec.site,
            "location": rec.location, "top_size_mm": rec.top_size_mm,
            "feed_source": rec.feed_source, "f_mat": rec.f_mat, "e0_min": rec.e0_min,
            "alpha": rec.alpha, "beta1": b1, "beta2": b2, "beta3": b3, "beta4": b4,
            "provenance": rec.provenance, "created_at": when, "data_source": rec.data_source,
            "fit_rms_pct": rec.fit_rms_pct, "notes": rec.notes,
            "energy_convention": rec.energy_convention, "flags": ";".join(rec.flags),
            "uncertainty": json.dumps(rec.uncertainty.as_dict()) if rec.uncertainty else None,
            "energy_kind": rec.source_id.kind,
            "energy_params": json.dumps(dict(rec.source_id.params)),
            "progeny_model": rec.progeny_model,
            "progeny_params": json.dumps(dict(rec.progeny_params)),
            "surface": json.dumps(dict(rec.surface)) if rec.surface else None,
            "param_sources": json.dumps(dict(rec.param_sources)),
            "strength": json.dumps(dict(rec.strength)) if rec.strength else None}


def to_record(row: Any) -> RockRecord:
    """The :class:`RockRecord` of a stored row (times come back as UTC-aware).

    ``row`` is anything with the columns as attributes and ``created_at`` a naive UTC
    :class:`~datetime.datetime` or ``None``: an ORM row, or a ``sqlite3`` row by name.
    """
    when = row.created_at.replace(tzinfo=UTC) if row.created_at is not None else None
    return RockRecord(
        id=row.id, name=row.name, rock_type=row.rock_type, site=row.site or "",
        location=row.location or "", top_size_mm=row.top_size_mm,
        feed_source=row.feed_source or "", f_mat=row.f_mat, e0_min=row.e0_min,
        alpha=row.alpha, beta=(row.beta1, row.beta2, row.beta3, row.beta4),
        provenance=row.provenance, created_at=when, data_source=row.data_source or "",
        fit_rms_pct=row.fit_rms_pct, notes=row.notes or "",
        energy_convention=row.energy_convention or LEGACY_CONVENTION,
        flags=tuple(f for f in (row.flags or "").split(";") if f),
        uncertainty=json.loads(row.uncertainty) if row.uncertainty else None,
        energy_source=stored_source(row.energy_kind, row.energy_params).text,
        progeny_model=row.progeny_model or "cubic",
        progeny_params=json.loads(row.progeny_params or "{}"), surface=row.surface,
        param_sources=json.loads(row.param_sources or "{}"), strength=row.strength)


def stored_source(kind: str | None, params: str | None) -> EnergySourceId:
    """The energy source of the columns ``energy_kind`` and ``energy_params`` (JSON object
    of text values); a row without a kind is ``unknown``.

    >>> stored_source("table", '{"statistic": "mean", "sha256": "ab"}').text
    'table:statistic=mean,sha256=ab'
    """
    if not kind:
        return EnergySourceId("unknown")
    return EnergySourceId(kind, tuple((str(k), str(v))
                                      for k, v in json.loads(params or "{}").items()))
