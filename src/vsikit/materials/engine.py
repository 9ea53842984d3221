"""Where the material database lives and how vsikit talks to it safely.

The database is an SQLAlchemy URL (SQLAlchemy itself is imported by the functions that
talk to a database, not by this module). :func:`database_url` resolves it: an explicit URL or
file path, else the environment variable ``VSIKIT_DB``, else
``platformdirs.user_data_dir("vsikit")/materials.sqlite``.

SQLite files are opened for several processes at once: write-ahead logging (WAL) so that
readers never block the writer, a busy timeout so that a writer waits for another's
transaction instead of failing, and ``BEGIN IMMEDIATE`` on write transactions so that the
write lock is taken up front (a transaction never has to upgrade a read lock, which SQLite
cannot wait for). :func:`run_write` retries a transaction that still found the database busy.
On PostgreSQL the busy timeout is the session's ``lock_timeout``: a writer waits that long
for another transaction's lock (a migration, an open session holding the table) and retries.

A user who may read but not write (a read-only PostgreSQL role, a read-only SQLite file or
``mode=ro`` URL) gets :class:`WriteDenied` naming the user and the database; the refused
transaction is rolled back, so nothing is half-written.

Examples
--------
>>> database_url("sqlite://")
'sqlite://'
>>> database_url("/tmp/x/materials.sqlite")
'sqlite:////tmp/x/materials.sqlite'
"""

from __future__ import annotations

import getpass
import os
import random
import sqlite3
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from vsikit.errors import InputError, VsikitError, output_path

if TYPE_CHECKING:  # SQLAlchemy is imported by the functions that use it: the sqlite3 path
    # (vsikit.materials.sqlite_direct) takes this module's names without it
    from sqlalchemy import Engine
    from sqlalchemy.engine import URL
    from sqlalchemy.orm import Session

#: Environment variable that names the database (URL or SQLite file path).
ENV_VAR = "VSIKIT_DB"
#: File name of the default database in the user's data dir.
DEFAULT_FILE = "materials.sqlite"
#: How long a writer waits for another process's transaction (seconds).
DEFAULT_BUSY_TIMEOUT_S = 30.0
#: Execution option that marks a connection as a writer (``BEGIN IMMEDIATE`` on SQLite).
WRITE_OPTION = "vsikit_write"
#: PostgreSQL's SQLSTATE of "insufficient privilege".
PG_DENIED_SQLSTATE = "42501"

T = TypeVar("T")


class DatabaseError(VsikitError):
    """The material database cannot be opened, read or written (message names the URL)."""


class WriteDenied(DatabaseError):
    """The database user may read the database but not write it (or create its tables).

    ``user`` is the database user (PostgreSQL's login role; for SQLite the system user).
    """

    def __init__(self, message: str, *, user: str) -> None:
        self.user = user
        super().__init__(message)


def default_database_path() -> Path:
    """``platformdirs.user_data_dir("vsikit")/materials.sqlite`` (not created here)."""
    import platformdirs

    return Path(platformdirs.user_data_dir("vsikit", appauthor=False)) / DEFAULT_FILE


def database_url(url: str | Path | None = None) -> str:
    """The SQLAlchemy URL of the database: ``url``, else ``$VSIKIT_DB``, else the default file.

    A value with ``://`` is taken as a URL (``sqlite:///file``, ``postgresql://...``);
    anything else as the path of an SQLite file.
    """
    if url is None or str(url).strip() == "":
        env = os.environ.get(ENV_VAR, "").strip()
        url = env if env else default_database_path()
    text = str(url).strip()
    if isinstance(url, Path) or "://" not in text:
        return "sqlite:///" + str(Path(text).expanduser().resolve())
    return text


def safe_url(url: str) -> str:
    """The URL with any password hidden, for messages."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:
        return url


def _is_memory(url: URL) -> bool:
    db = url.database or ""
    return db in ("", ":memory:") or url.query.get("mode") == "memory"


def make_engine(url: str, busy_timeout_s: float = DEFAULT_BUSY_TIMEOUT_S) -> Engine:
    """An engine for ``url``; SQLite gets WAL, a busy timeout and ``BEGIN IMMEDIATE`` writes,
    PostgreSQL the busy timeout as ``lock_timeout``."""
    from sqlalchemy import create_engine, event
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError
    from sqlalchemy.pool import StaticPool

    try:
        parsed = make_url(url)
    except ArgumentError as exc:
        raise DatabaseError(f"{url}: not a database URL or file path ({exc})") from exc
    if parsed.get_backend_name() != "sqlite":
        args: dict[str, Any] = {}
        if parsed.get_backend_name() == "postgresql" and "options" not in parsed.query \
                and parsed.get_driver_name() in ("psycopg", "psycopg2"):
            # a writer waits this long for another's lock, then run_write retries
            args["options"] = f"-c lock_timeout={int(busy_timeout_s * 1000)}"
        try:
            return create_engine(parsed, pool_pre_ping=True, connect_args=args)
        except Exception as exc:  # missing driver, bad options
            raise DatabaseError(f"{safe_url(url)}: cannot open the database ({exc})") from exc
    kwargs: dict[str, Any] = {"connect_args": {"timeout": busy_timeout_s}}
    if _is_memory(parsed):
        kwargs["poolclass"] = StaticPool
        kwargs["connect_args"]["check_same_thread"] = False
    elif parsed.database:
        path, uri = parsed.database, str(parsed.query.get("uri", "")).lower() == "true"
        if uri:   # sqlite:///file:/path/x.sqlite?mode=ro&uri=true: the file must exist
            path = path.removeprefix("file:")
        try:
            output_path(path, "--db", create=not uri)
        except InputError as exc:
            raise DatabaseError(f"{safe_url(url)}: {exc.message}") from None
    engine = create_engine(parsed, **kwargs)
    timeout_ms = int(busy_timeout_s * 1000)
    memory = _is_memory(parsed)

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn: Any, _record: Any) -> None:
        # Let SQLAlchemy's "begin" hook, not the driver, start transactions.
        dbapi_conn.isolation_level = None
        cur = dbapi_conn.cursor()
        cur.execute(f"PRAGMA busy_timeout = {timeout_ms}")
        if not memory:
            enable_wal(cur, busy_timeout_s)
        cur.execute("PRAGMA foreign_keys = ON")
        cur.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn: Any) -> None:
        write = conn.get_execution_options().get(WRITE_OPTION, False)
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    return engine


def enable_wal(cur: Any, timeout_s: float) -> None:
    """Switch the file to write-ahead logging, waiting while another process holds a lock.

    SQLite may answer this pragma with "database is locked" at once, without its busy
    handler, while another connection is creating or converting the same file; so retry
    with a growing pause until ``timeout_s``. WAL is stored in the file: later
    connections find it already set. A read-only connection leaves the file as it is.
    """
    deadline = time.monotonic() + timeout_s
    pause = 0.01
    while True:
        try:
            cur.execute("PRAGMA journal_mode = WAL")
            return
        except sqlite3.OperationalError as exc:
            if is_denied(exc):   # a read-only file or connection reads it as it is
                return
            if not is_busy(exc) or time.monotonic() > deadline:
                raise
            time.sleep(pause)
            pause = min(2 * pause, 0.25)


def is_busy(exc: BaseException) -> bool:
    """Whether ``exc`` says the database was locked by another writer (worth a retry)."""
    text = str(getattr(exc, "orig", exc)).lower()
    return any(w in text for w in ("database is locked", "database is busy", "deadlock",
                                   "could not serialize", "lock timeout"))


def is_denied(exc: BaseException) -> bool:
    """Whether ``exc`` says the user may not write (PostgreSQL privilege, read-only SQLite)."""
    orig = getattr(exc, "orig", exc)
    code = getattr(orig, "sqlstate", None) or getattr(orig, "pgcode", None)
    if code == PG_DENIED_SQLSTATE:
        return True
    text = str(orig).lower()
    return "readonly database" in text or "read-only database" in text


def database_user(engine: Engine) -> str:
    """Who the database sees: the URL's user (PostgreSQL), else the system user."""
    url = engine.url
    if url.get_backend_name() != "sqlite" and url.username:
        return str(url.username)
    try:
        return getpass.getuser()
    except (KeyError, OSError):   # no name for this uid
        return str(os.getuid())


def write_denied(engine: Engine, exc: BaseException, what: str = "write to") -> WriteDenied:
    """The :class:`WriteDenied` of ``exc``: names the user, the database and the reason."""
    user = database_user(engine)
    lines = str(getattr(exc, "orig", exc)).strip().splitlines()
    return WriteDenied(f"the database user {user!r} may not {what} {safe_url(str(engine.url))} "
                       f"({lines[0] if lines else 'permission denied'}); nothing was written. "
                       "Ask the database's administrator for write rights, or use a database "
                       "you may write to", user=user)


def run_write(engine: Engine, work: Callable[[Session], T], *, attempts: int = 6,
              first_wait_s: float = 0.05) -> T:
    """Run ``work(session)`` in one write transaction, retrying while the database is busy.

    The transaction commits when ``work`` returns and rolls back (changing nothing) when it
    raises. After ``attempts`` busy tries a :class:`DatabaseError` says so; a user without
    write rights gets :class:`WriteDenied`.
    """
    from sqlalchemy.exc import DBAPIError, OperationalError
    from sqlalchemy.orm import Session

    writer = engine.execution_options(**{WRITE_OPTION: True})
    wait = first_wait_s
    for attempt in range(1, attempts + 1):
        try:
            with Session(writer, expire_on_commit=False) as session, session.begin():
                return work(session)
        except DBAPIError as exc:
            if is_denied(exc):
                raise write_denied(engine, exc) from exc
            if not isinstance(exc, OperationalError):
                raise
            if not is_busy(exc):
                raise DatabaseError(f"{safe_url(str(engine.url))}: {exc.orig}") from exc
            if attempt == attempts:
                raise DatabaseError(f"{safe_url(str(engine.url))}: still busy after {attempts} "
                                    "tries; another process holds the database") from exc
            time.sleep(wait * (1.0 + random.random()))
            wait *= 2.0
    raise AssertionError("unreachable")  # pragma: no cover
