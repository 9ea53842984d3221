"""The records of an SQLite material database read with the standard library's ``sqlite3``.

``vsikit predict --material NAME`` (and every other front end that names a stored rock,
through :func:`vsikit.materials.use.stored_rock`) needs the records of one database; the
import of SQLAlchemy alone takes longer than the rest of that command. For a plain SQLite
file (``sqlite:////path/file.sqlite`` or a file path, no URL options) at the current
schema version, :func:`read_records` reads every record with ``sqlite3``, connected as
:func:`vsikit.materials.engine.make_engine` connects (busy timeout, write-ahead logging)
and turned into records by the same :func:`vsikit.materials.rows.to_record`. A file that
does not exist yet (or holds no tables) is created and seeded as
:func:`vsikit.materials.migrations.ensure_schema` creates it: the same statements
(:data:`~vsikit.materials.rows.SQLITE_DDL`), the same Table 3 records
(:func:`vsikit.materials.table3.table3_records`) and row values, in one ``BEGIN
IMMEDIATE`` transaction that re-checks under the write lock, so that several processes may
make their first use of one file at once.

Anything else gives ``None``, and the caller takes the SQLAlchemy path
(:class:`~vsikit.materials.MaterialDatabase`), which answers as it always has: another
URL (PostgreSQL, in memory, ``?mode=ro&uri=true``), an older schema (it is migrated
there), a newer one, a file that is not a vsikit database, one that cannot be opened,
written or read, a row that is not a valid record. So every migration and every error
message stays the SQLAlchemy path's own.

Examples
--------
>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "rocks.sqlite"
>>> recs = read_records(f"sqlite:///{path}")            # created and seeded here
>>> len(recs), recs[0].name, recs[0].id
(19, 'Diabase, Ubbarp (19 mm)', 1)
>>> read_records(f"sqlite:///{path}") == recs, read_records("postgresql://h/db")
(True, None)
"""

from __future__ import annotations

import sqlite3
from datetime import datetime
from pathlib import Path
from typing import Any
from urllib.parse import quote

from vsikit.errors import VsikitError, output_path
from vsikit.materials.engine import DEFAULT_BUSY_TIMEOUT_S, enable_wal
from vsikit.materials.record import RockRecord
from vsikit.materials.rows import (
    CURRENT_VERSION,
    SQLITE_DDL,
    parse_time,
    row_values,
    sqlite_time,
    to_record,
    utc_now,
)
from vsikit.materials.table3 import table3_records

#: The tables of a vsikit database.
TABLES = frozenset({"rocks", "schema_version"})
#: Characters of a file name that SQLAlchemy's URL parser may read otherwise (a query,
#: a fragment, percent escapes): such a file takes the SQLAlchemy path.
_URL_SPECIAL = frozenset("?#%")
#: What a failed read or creation raises: the SQLAlchemy path answers these instead.
_FALL_BACK = (sqlite3.Error, VsikitError, ValueError, TypeError, AttributeError, KeyError)


class _Row:
    """A row of ``rocks`` by column name (what :func:`~vsikit.materials.rows.to_record`
    reads), ``created_at`` as the datetime SQLAlchemy would give."""

    def __init__(self, values: dict[str, Any]) -> None:
        self.__dict__.update(values)
        self.created_at = parse_time(values["created_at"])


def sqlite_file(url: str) -> Path | None:
    """The file of a plain SQLite URL (``sqlite:///`` and a path, no options), else
    ``None`` (another database, one in memory, a URL with options).

    >>> sqlite_file("sqlite:////tmp/rocks.sqlite"), sqlite_file("sqlite://")
    (PosixPath('/tmp/rocks.sqlite'), None)
    >>> sqlite_file("sqlite:////tmp/r.sqlite?mode=ro&uri=true") is None
    True
    """
    if not url.startswith("sqlite:///"):
        return None
    path = url[len("sqlite:///"):]
    if not path or path == ":memory:" or _URL_SPECIAL.intersection(path) \
            or any(ord(c) < 32 for c in path):
        return None
    return Path(path)


def shown_url(url: str) -> str:
    """The plain SQLite URL ``url`` as messages show it: what
    :func:`vsikit.materials.engine.safe_url` (SQLAlchemy's rendering) gives, without it.

    >>> shown_url("sqlite:////tmp/Gävle rocks.sqlite")
    'sqlite:////tmp/G%C3%A4vle rocks.sqlite'
    """
    return "sqlite:///" + quote(url[len("sqlite:///"):], safe=" +/")


def _tables(conn: sqlite3.Connection) -> set[str]:
    return {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}


def _version(conn: sqlite3.Connection) -> int | None:
    """The schema version: 0 for a database without tables, ``None`` for one that only
    the SQLAlchemy path should judge (no ``schema_version`` table, or it is empty)."""
    tables = _tables(conn) & TABLES
    if not tables:
        return 0
    if "schema_version" not in tables:
        return None
    version = conn.execute("SELECT max(version) FROM schema_version").fetchone()[0]
    return int(version) if version else None


def _bind(value: Any) -> Any:
    return sqlite_time(value) if isinstance(value, datetime) else value


def _create(conn: sqlite3.Connection) -> int | None:
    """Create the tables and seed Table 3 in one write transaction; the version found."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        if _tables(conn) & TABLES:   # another process created them meanwhile
            conn.execute("ROLLBACK")
            return _version(conn)
        for ddl in SQLITE_DDL:
            conn.execute(ddl)
        conn.execute("INSERT INTO schema_version (version, applied_at, description) "
                     "VALUES (?, ?, ?)", (CURRENT_VERSION, sqlite_time(utc_now()), "created"))
        rows = [row_values(r) for r in table3_records()]
        columns = list(rows[0])
        conn.executemany(f"INSERT INTO rocks ({', '.join(columns)}) VALUES "
                         f"({', '.join('?' * len(columns))})",
                         [[_bind(v[c]) for c in columns] for v in rows])
        conn.execute("COMMIT")
    except BaseException:
        if conn.in_transaction:
            conn.execute("ROLLBACK")
        raise
    return CURRENT_VERSION


def connect(path: Path, busy_timeout_s: float = DEFAULT_BUSY_TIMEOUT_S) -> sqlite3.Connection:
    """A connection to ``path`` set up as :func:`~vsikit.materials.engine.make_engine`'s:
    transactions begun explicitly, the busy timeout, WAL, foreign keys."""
    conn = sqlite3.connect(path, timeout=busy_timeout_s, isolation_level=None)
    try:
        cur = conn.cursor()
        cur.execute(f"PRAGMA busy_timeout = {int(busy_timeout_s * 1000)}")
        enable_wal(cur, busy_timeout_s)
        cur.execute("PRAGMA foreign_keys = ON")
        cur.close()
    except BaseException:
        conn.close()
        raise
    return conn


def read_records(url: str, busy_timeout_s: float = DEFAULT_BUSY_TIMEOUT_S
                 ) -> list[RockRecord] | None:
    """Every record of the SQLite database ``url`` in the order they were added (as
    :meth:`~vsikit.materials.MaterialDatabase.list` gives them), creating and seeding a
    new file; ``None`` where the SQLAlchemy path must answer (see the module's text).

    ``url`` is a resolved URL (:func:`vsikit.materials.engine.database_url`).
    """
    path = sqlite_file(url)
    if path is None:
        return None
    try:
        output_path(path, "--db")   # as make_engine: missing folders made, a folder refused
        conn = connect(path, busy_timeout_s)
    except _FALL_BACK:
        return None
    try:
        conn.execute("BEGIN")          # one snapshot for the version and the rows
        version = _version(conn)
        if version == 0:
            conn.execute("COMMIT")
            version = _create(conn)
            conn.execute("BEGIN")
        if version != CURRENT_VERSION:
            return None
        cur = conn.execute("SELECT * FROM rocks ORDER BY id")
        names = [d[0] for d in cur.description]
        rows = cur.fetchall()
        conn.execute("COMMIT")
        return [to_record(_Row(dict(zip(names, r, strict=True)))) for r in rows]
    except _FALL_BACK:
        return None
    finally:
        conn.close()
