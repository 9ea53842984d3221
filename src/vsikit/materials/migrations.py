"""Schema versions of the material database, the steps between them, and first-use seeding.

History of the layout (each step upgrades the version before it, inside one transaction):

version 1
    ``rocks(id, rock_type, site, top_size_mm, feed_source, f_mat, e0_min, alpha,
    provenance, created_at)`` and ``schema_version(version, applied_at, description)``.
version 2
    adds ``name`` (unique; filled from "Type, Site (top mm)" for old rows), ``location``,
    ``beta1..beta4`` (filled with the default cubic appearance), ``data_source``,
    ``fit_rms_pct``, ``notes`` and an index on ``rock_type``.
version 3
    adds ``energy_convention``, ``flags`` and ``uncertainty`` (a calibration's parameter
    covariance, JSON). Rows holding the thesis's Table 3 (published,
    with a Table 3 name and its values) get
    the default convention (``vabs-mm-kj``, the reading Table 3 is taken in) and their
    flags (``duplicate``, ``non-breaking``); every other row was calibrated with vsikit's
    earlier SI reading and frictionless energy and gets ``si-vtip2``, which predictions
    convert with a warning.
version 4
    adds ``energy_kind`` and ``energy_params`` (JSON): the energy source the parameters
    were calibrated under (:mod:`vsikit.vsi.energy_id`). Rows get what
    :func:`vsikit.vsi.energy_id.implied_source` gives: ``legacy`` for ``si-vtip2`` rows,
    ``default`` for published and estimated rows and for calibrations whose notes name
    the default source, ``unknown`` for every other calibration (its source was not
    recorded: predictions with it warn, and calibration priors leave it out).
version 5
    adds ``progeny_model`` (``cubic``, ``t10``, ``t10e``), ``progeny_params`` (JSON object
    of the progeny model's parameters), ``surface`` (JSON object of a surface-breakage
    model, or NULL) and ``param_sources`` (JSON object: per parameter ``cuts``, ``prior``,
    ``held``, ``published`` or ``unknown``; :mod:`vsikit.materials.models`). Older rows
    get the cubic model of their ``beta``, no surface breakage (NULL) and the label
    ``unknown`` for every parameter; a fresh database's Table 3 rows get the t-family and
    surface breakage their published rows carry (``vsikit.breakage.params.VSI_DEFAULTS``).
    The columns are added with SQLAlchemy types compiled for the database's dialect
    (SQLite and PostgreSQL).
version 6
    adds ``strength`` (JSON object of a log-normal strength per size: ``e50_kj_kg``,
    ``strength_sd``, ``strength_size_exp``; NULL, as every older row gets, for a rock that
    selects by thesis Eq. 1).

:func:`ensure_schema` brings a database to :data:`~vsikit.materials.schema.CURRENT_VERSION`:
an empty one is created at the current layout and seeded with the thesis's Table 3
(provenance ``published``); an older one is upgraded step by step, keeping its rows; a
newer one is refused. Only one process migrates at a time (the write lock, or a PostgreSQL
advisory lock), and a failed step leaves the database as it was.

Examples
--------
>>> [v for v, _, _ in MIGRATIONS]
[2, 3, 4, 5, 6]
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from sqlalchemy import (
    Connection,
    Engine,
    String,
    Text,
    bindparam,
    func,
    insert,
    inspect,
    select,
    text,
    update,
)
from sqlalchemy.orm import Session

from vsikit.breakage import DEFAULT_BETA
from vsikit.breakage.convention import LEGACY_CONVENTION
from vsikit.materials.engine import DatabaseError, run_write, safe_url
from vsikit.materials.models import LABELLED
from vsikit.materials.schema import CURRENT_VERSION, Base, RockRow, SchemaVersionRow, row_values
from vsikit.materials.schema import utc_now as _now
from vsikit.materials.table3 import (  # the seed rows, shared with the sqlite3 path
    TABLE3_NOTES,
    TABLE3_SOURCE,
    TABLE3_SOURCES,
    rock_label,
    table3_records,
    unique_names,
)
from vsikit.vsi.energy_id import implied_source

__all__ = ["MIGRATIONS", "TABLE3_NOTES", "TABLE3_SOURCE", "TABLE3_SOURCES", "describe_history",
           "ensure_schema", "rock_label", "schema_version", "table3_records", "unique_names"]

_PG_LOCK_KEY = 74_731_013

def _to_v2(conn: Connection) -> None:
    """Version 1 -> 2: names, location, beta, data source, fit quality, notes."""
    b1, b2, b3, b4 = DEFAULT_BETA
    for ddl in ("ALTER TABLE rocks ADD COLUMN name VARCHAR(200)",
                "ALTER TABLE rocks ADD COLUMN location VARCHAR(200) DEFAULT ''",
                f"ALTER TABLE rocks ADD COLUMN beta1 FLOAT DEFAULT {b1!r}",
                f"ALTER TABLE rocks ADD COLUMN beta2 FLOAT DEFAULT {b2!r}",
                f"ALTER TABLE rocks ADD COLUMN beta3 FLOAT DEFAULT {b3!r}",
                f"ALTER TABLE rocks ADD COLUMN beta4 FLOAT DEFAULT {b4!r}",
                "ALTER TABLE rocks ADD COLUMN data_source TEXT DEFAULT ''",
                "ALTER TABLE rocks ADD COLUMN fit_rms_pct FLOAT",
                "ALTER TABLE rocks ADD COLUMN notes TEXT DEFAULT ''"):
        conn.execute(text(ddl))
    old = conn.execute(text("SELECT id, rock_type, site, top_size_mm FROM rocks ORDER BY id")).all()
    names = unique_names(rock_label(r.rock_type, r.site, r.top_size_mm) for r in old)
    if old:   # one statement for all rows (a round trip per row is slow on a server)
        conn.execute(update(RockRow).where(RockRow.id == bindparam("rid")).values(
            name=bindparam("new_name")),
            [{"rid": r.id, "new_name": n} for r, n in zip(old, names, strict=True)])
    conn.execute(text("CREATE UNIQUE INDEX ix_rocks_name ON rocks (name)"))
    conn.execute(text("CREATE INDEX ix_rocks_rock_type ON rocks (rock_type)"))


def _to_v3(conn: Connection) -> None:
    """Version 2 -> 3: the energy convention of every row and its flags."""
    conn.execute(text("ALTER TABLE rocks ADD COLUMN energy_convention VARCHAR(40)"))
    conn.execute(text("ALTER TABLE rocks ADD COLUMN flags TEXT DEFAULT ''"))
    conn.execute(text("ALTER TABLE rocks ADD COLUMN uncertainty TEXT"))
    conn.execute(update(RockRow).values(energy_convention=LEGACY_CONVENTION, flags=""))
    published = {r.name: r for r in table3_records()}
    rows = conn.execute(select(RockRow.id, RockRow.name, RockRow.provenance, RockRow.f_mat,
                               RockRow.e0_min, RockRow.alpha)).all()
    for r in rows:
        rec = published.get(r.name)
        if rec is not None and r.provenance == "published" and \
                (r.f_mat, r.e0_min, r.alpha) == (rec.f_mat, rec.e0_min, rec.alpha):
            conn.execute(update(RockRow).where(RockRow.id == r.id).values(
                energy_convention=rec.energy_convention, flags=";".join(rec.flags)))


def _to_v4(conn: Connection) -> None:
    """Version 3 -> 4: the energy source each row's parameters were calibrated under."""
    conn.execute(text("ALTER TABLE rocks ADD COLUMN energy_kind VARCHAR(20)"))
    conn.execute(text("ALTER TABLE rocks ADD COLUMN energy_params TEXT"))
    rows = conn.execute(select(RockRow.id, RockRow.provenance, RockRow.energy_convention,
                               RockRow.notes)).all()
    values = []
    for r in rows:
        sid = implied_source(r.provenance or "", r.energy_convention or LEGACY_CONVENTION,
                             r.notes or "")
        values.append({"rid": r.id, "kind": sid.kind, "kind_params": json.dumps(dict(sid.params))})
    if values:   # one statement for all rows
        conn.execute(update(RockRow).where(RockRow.id == bindparam("rid")).values(
            energy_kind=bindparam("kind"), energy_params=bindparam("kind_params")), values)


def _add_column(conn: Connection, name: str, type_: Any) -> None:
    ddl = type_.compile(dialect=conn.dialect)
    conn.execute(text(f"ALTER TABLE rocks ADD COLUMN {name} {ddl}"))


def _to_v5(conn: Connection) -> None:
    """Version 4 -> 5: the progeny model, surface breakage and parameter sources."""
    _add_column(conn, "progeny_model", String(40))
    _add_column(conn, "progeny_params", Text())
    _add_column(conn, "surface", Text())
    _add_column(conn, "param_sources", Text())
    unknown = json.dumps(dict.fromkeys(LABELLED, "unknown"), sort_keys=True)
    conn.execute(update(RockRow).values(progeny_model="cubic", progeny_params="{}",
                                        surface=None, param_sources=unknown))


def _to_v6(conn: Connection) -> None:
    """Version 5 -> 6: the log-normal strength (NULL: the rock selects by Eq. 1)."""
    _add_column(conn, "strength", Text())


#: Ordered upgrade steps: (version reached, description, step).
MIGRATIONS: list[tuple[int, str, Callable[[Connection], None]]] = [
    (2, "record names, location, appearance beta, data source, fit quality, notes", _to_v2),
    (3, "energy convention of the parameters and flags", _to_v3),
    (4, "energy source the parameters were calibrated under", _to_v4),
    (5, "progeny model, surface breakage and parameter sources", _to_v5),
    (6, "log-normal strength per size", _to_v6),
]


def schema_version(conn: Connection) -> int:
    """The database's schema version: 0 when empty; :class:`DatabaseError` if not vsikit's."""
    tables = set(inspect(conn).get_table_names())
    if "schema_version" not in tables:
        if "rocks" in tables:
            raise DatabaseError(f"{safe_url(str(conn.engine.url))}: has a 'rocks' table but no "
                                "schema_version table; not a vsikit material database")
        return 0
    version = conn.execute(select(func.max(SchemaVersionRow.version))).scalar()
    return int(version or 0)


def _check_not_newer(version: int, url: str) -> None:
    if version > CURRENT_VERSION:
        raise DatabaseError(f"{safe_url(url)}: schema version {version} is newer than this "
                            f"vsikit understands ({CURRENT_VERSION}); upgrade vsikit")


def _upgrade(session: Session, seed: bool) -> int:
    conn = session.connection()
    if conn.dialect.name == "postgresql":
        conn.execute(text(f"SELECT pg_advisory_xact_lock({_PG_LOCK_KEY})"))
    version = schema_version(conn)  # again, now under the lock
    _check_not_newer(version, str(conn.engine.url))
    if version == 0:
        Base.metadata.create_all(conn)
        conn.execute(insert(SchemaVersionRow), [{"version": CURRENT_VERSION, "applied_at": _now(),
                                                 "description": "created"}])
        if seed:
            conn.execute(insert(RockRow), [row_values(r) for r in table3_records()])
        return CURRENT_VERSION
    for target, description, step in MIGRATIONS:
        if target > version:
            step(conn)
            conn.execute(insert(SchemaVersionRow), [{"version": target, "applied_at": _now(),
                                                     "description": description}])
            version = target
    return version


def ensure_schema(engine: Engine, *, seed: bool = True) -> int:
    """Create, upgrade or accept the database behind ``engine``; return its version.

    A database already at the current version is only read (no write lock taken).
    """
    url = str(engine.url)
    with engine.connect() as conn:
        version = schema_version(conn)
    _check_not_newer(version, url)
    if version == CURRENT_VERSION:
        return version

    def work(session: Session) -> int:
        return _upgrade(session, seed)

    return run_write(engine, work)


def describe_history(engine: Engine) -> list[dict[str, Any]]:
    """The applied schema steps, oldest first (``version``, ``applied_at``, ``description``)."""
    with Session(engine) as session:
        rows = session.scalars(select(SchemaVersionRow).order_by(SchemaVersionRow.version)).all()
        return [{"version": r.version, "applied_at": r.applied_at, "description": r.description}
                for r in rows]
