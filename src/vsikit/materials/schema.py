"""ORM tables of the material database (schema version :data:`CURRENT_VERSION`).

The tables, as of schema version 6:

``rocks``
    one row per rock record (:class:`vsikit.materials.RockRecord`), ``name`` unique;
``schema_version``
    one row per applied schema step (``version``, ``applied_at`` UTC, ``description``);
    the database's version is the largest ``version``.

Older layouts and the steps that upgrade them live in :mod:`vsikit.materials.migrations`;
the values of a row (:func:`row_values`, :func:`to_record`) in :mod:`vsikit.materials.rows`.

Examples
--------
>>> sorted(c.name for c in RockRow.__table__.columns)[:4]
['alpha', 'beta1', 'beta2', 'beta3']
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import DateTime, Float, Index, Integer, String, Text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

# How a record becomes a row and back lives without SQLAlchemy (the sqlite3 path uses it);
# imported here so that both paths take one definition.
from vsikit.materials.rows import (
    CURRENT_VERSION,
    row_values,
    stored_source,
    to_record,
    utc_now,
)

__all__ = ["CURRENT_VERSION", "Base", "RockRow", "SchemaVersionRow", "row_values",
           "stored_source", "to_record", "utc_now"]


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
