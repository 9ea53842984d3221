"""ORM tables of the material database (schema version :data:`CURRENT_VERSION`).

The tables, as of schema version 6:

``rocks``
    one row per rock record (:class:`vsikit.materials.RockRecord`), ``name`` unique;
``schema_version``
    one row per applied schema step (``version``, ``applied_at`` UTC, ``description``);
    the database's version is the largest ``version``.

Older layouts and the steps that upgrade them live in :mod:`vsikit.materials.migrations`.

Examples
--------
>>> sorted(c.name for c in RockRow.__table__.columns)[:4]
['alpha', 'beta1', 'beta2', 'beta3']
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import DateTime, Float, Index, Integer, String, Text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from vsikit.breakage.convention import LEGACY_CONVENTION
from vsikit.materials.record import RockRecord
from vsikit.vsi.energy_id import EnergySourceId

#: The schema version this vsikit writes and reads.
CURRENT_VERSION = 6


class Base(DeclarativeBase):
    """Declarative base of the material database's tables."""


class RockRow(Base):
    """A stored rock record (table ``rocks``)."""

    __tablename__ = "rocks"
    __table_args__ = (
        Index("ix_rocks_name", "name", unique=True),
        Index("ix_rocks_rock_type", "rock_type"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(200))
    rock_type: Mapped[str] = mapped_column(String(100))
    site: Mapped[str | None] = mapped_column(String(200), default="")
    location: Mapped[str | None] = mapped_column(String(200), default="")
    top_size_mm: Mapped[float | None] = mapped_column(Float, nullable=True)
    feed_source: Mapped[str | None] = mapped_column(String(100), default="")
    f_mat: Mapped[float] = mapped_column(Float)
    e0_min: Mapped[float] = mapped_column(Float)
    alpha: Mapped[float] = mapped_column(Float)
    beta1: Mapped[float] = mapped_column(Float)
    beta2: Mapped[float] = mapped_column(Float)
    beta3: Mapped[float] = mapped_column(Float)
    beta4: Mapped[float] = mapped_column(Float)
    provenance: Mapped[str] = mapped_column(String(20))
    created_at: Mapped[datetime | None] = mapped_column(DateTime, nullable=True)
    data_source: Mapped[str | None] = mapped_column(Text, default="")
    fit_rms_pct: Mapped[float | None] = mapped_column(Float, nullable=True)
    notes: Mapped[str | None] = mapped_column(Text, default="")
    energy_convention: Mapped[str | None] = mapped_column(String(40), nullable=True)
    flags: Mapped[str | None] = mapped_column(Text, default="")
    uncertainty: Mapped[str | None] = mapped_column(Text, nullable=True)
    energy_kind: Mapped[str | None] = mapped_column(String(20), nullable=True)
    energy_params: Mapped[str | None] = mapped_column(Text, nullable=True)
    progeny_model: Mapped[str | None] = mapped_column(String(40), nullable=True)
    progeny_params: Mapped[str | None] = mapped_column(Text, nullable=True)
    surface: Mapped[str | None] = mapped_column(Text, nullable=True)
    param_sources: Mapped[str | None] = mapped_column(Text, nullable=True)
    strength: Mapped[str | None] = mapped_column(Text, nullable=True)


class SchemaVersionRow(Base):
    """One applied schema step (table ``schema_version``)."""

    __tablename__ = "schema_version"

    version: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    applied_at: Mapped[datetime | None] = mapped_column(DateTime, nullable=True)
    description: Mapped[str | None] = mapped_column(Text, default="")


def utc_now() -> datetime:
    """The current UTC time as a naive datetime (how the tables store times)."""
    return datetime.now(UTC).replace(tzinfo=None)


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


def to_record(row: RockRow) -> RockRecord:
    """The :class:`RockRecord` of a stored row (times come back as UTC-aware)."""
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
