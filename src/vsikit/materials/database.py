"""The material database: rocks of known breakage parameters, stored with SQLAlchemy.

Examples
--------
>>> db = MaterialDatabase.open("sqlite://")          # in memory; seeded with Table 3
>>> len(db.list()), db.get("Granite, Källered (16 mm)").params.f_mat
(19, 1.36)
>>> [r.site for r in db.find("GRANITE", top_size_mm=11.2)]
['Tierp', 'Gävle', 'Gävle']
>>> rid = db.add(RockRecord(name="Example granite", rock_type="granite", f_mat=1.2,
...                         e0_min=17.0, alpha=0.88, top_size_mm=16.0))
>>> db.get(rid).name, db.get(str(rid)).provenance
('Example granite', 'calibrated')
>>> db.close()
"""

from __future__ import annotations

import builtins
import difflib
import unicodedata
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import TypeVar, cast

from sqlalchemy import Engine, String, Table, false, func, insert, literal, select, update
from sqlalchemy.exc import IntegrityError, SQLAlchemyError
from sqlalchemy.orm import Session

from vsikit.errors import InputError
from vsikit.materials.engine import (
    DEFAULT_BUSY_TIMEOUT_S,
    DatabaseError,
    WriteDenied,
    database_url,
    make_engine,
    run_write,
    safe_url,
    write_denied,
)
from vsikit.materials.migrations import ensure_schema, schema_version
from vsikit.materials.record import (
    DEFAULT_SIZE_TOLERANCE,
    RockRecord,
    find_record,
    records_of_type,
    rock_types_of,
)
from vsikit.materials.schema import CURRENT_VERSION, RockRow, row_values, to_record

T = TypeVar("T")

#: Rows per INSERT/SELECT statement of a batch write (below every backend's parameter limit).
BATCH_ROWS = 500


class RecordRejected(InputError):
    """A record of a batch cannot be stored; ``index`` is its position in the batch."""

    def __init__(self, message: str, *, index: int, field: str | None = "name") -> None:
        self.index = index
        super().__init__(message, field=field)


class RecordConflict(RecordRejected):
    """A record's name is taken; ``index`` is its position in the batch being written."""


def column_limits() -> dict[str, int]:
    """The longest text each length-limited column holds (characters), by field name.

    >>> column_limits()["name"]
    200
    """
    return {c.name: int(c.type.length) for c in RockRow.__table__.columns
            if isinstance(c.type, String) and c.type.length is not None}


def check_lengths(values: dict[str, object], index: int,
                  limits: dict[str, int] | None = None) -> None:
    """Refuse text longer than its column (PostgreSQL would refuse, SQLite would keep it)."""
    for key, limit in (limits or column_limits()).items():
        v = values.get(key)
        if isinstance(v, str) and len(v) > limit:
            raise RecordRejected(f"{len(v)} characters, the database holds at most {limit}",
                                 index=index, field=key)


def _ids_of(session: Session, names: list[str]) -> dict[str, int]:
    """The ids of those ``names`` already stored: a few IN lookups, or one scan for many."""
    if len(names) > 4 * BATCH_ROWS:
        want = set(names)
        rows = session.execute(select(RockRow.name, RockRow.id))
        return {n: rid for n, rid in rows if n in want}
    out: dict[str, int] = {}
    for k in range(0, len(names), BATCH_ROWS):
        hits = session.execute(select(RockRow.name, RockRow.id).where(
            RockRow.name.in_(names[k:k + BATCH_ROWS])))
        out.update({n: rid for n, rid in hits})
    return out


class MaterialDatabase:
    """Rock records in an SQLite file (default) or any SQLAlchemy database.

    Open it with :meth:`open`; every write is one transaction, so a failed write changes
    nothing, and several processes may write to one SQLite file at once.
    """

    def __init__(self, engine: Engine, schema_version: int) -> None:
        self._engine = engine
        self.schema_version = schema_version

    @classmethod
    def open(cls, url: str | Path | None = None, *, seed: bool = True,
             busy_timeout_s: float = DEFAULT_BUSY_TIMEOUT_S) -> MaterialDatabase:
        """Open (create, migrate and on first use seed) the database.

        Parameters
        ----------
        url:
            An SQLAlchemy URL (``sqlite:///file.sqlite``, ``postgresql://...``) or an SQLite
            file path; ``None`` takes ``$VSIKIT_DB``, else
            ``platformdirs.user_data_dir("vsikit")/materials.sqlite``.
        seed:
            Fill a new database with the 19 published rows of the thesis's Table 3.
        busy_timeout_s:
            How long a writer waits for another process's transaction (SQLite; on PostgreSQL
            the session's ``lock_timeout``).
        """
        full = database_url(url)
        engine = make_engine(full, busy_timeout_s)
        try:
            version = ensure_schema(engine, seed=seed)
        except WriteDenied as exc:
            denied = _schema_denied(engine, exc)
            engine.dispose()
            raise denied from exc
        except DatabaseError:
            engine.dispose()
            raise
        except SQLAlchemyError as exc:
            engine.dispose()
            raise DatabaseError(f"{safe_url(full)}: {getattr(exc, 'orig', exc)}") from exc
        return cls(engine, version)

    @property
    def url(self) -> str:
        """The database URL, password hidden."""
        return safe_url(str(self._engine.url))

    @property
    def engine(self) -> Engine:
        """The SQLAlchemy engine (for tools that need raw access)."""
        return self._engine

    def close(self) -> None:
        """Release the connections."""
        self._engine.dispose()

    def __enter__(self) -> MaterialDatabase:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- reading -------------------------------------------------------------------------
    def list(self) -> list[RockRecord]:
        """Every record, in the order they were added."""
        try:
            with Session(self._engine) as session:
                rows = session.scalars(select(RockRow).order_by(RockRow.id)).all()
                return [to_record(r) for r in rows]
        except SQLAlchemyError as exc:
            raise DatabaseError(f"{self.url}: {getattr(exc, 'orig', exc)}") from exc

    def get(self, name_or_id: str | int) -> RockRecord:
        """The record with this name (exact, else case-insensitive) or id.

        Raises :class:`~vsikit.errors.InputError` naming the key when there is none.
        """
        records = self.list()
        hit = find_record(records, name_or_id)
        if hit is None:
            near = similar_names(str(name_or_id), [r.name for r in records])
            hint = f"; did you mean {' or '.join(repr(n) for n in near)}?" if near else ""
            raise InputError(f"no rock named or numbered {str(name_or_id)!r} in {self.url} "
                             f"('vsikit materials list' shows them){hint}", field="material")
        return hit

    def find(self, rock_type: str, top_size_mm: float | None = None, *,
             size_tolerance: float = DEFAULT_SIZE_TOLERANCE) -> builtins.list[RockRecord]:
        """Records of a geological type (case-insensitive), optionally near a top size.

        With ``top_size_mm``, only records whose top size is within a factor
        ``1 + size_tolerance`` of it (either way) are kept; records without one are left out.
        """
        return records_of_type(self.list(), rock_type, top_size_mm,
                               size_tolerance=size_tolerance)

    def rock_types(self) -> builtins.list[str]:
        """The geological types present, sorted, one spelling each."""
        return rock_types_of(self.list())

    # -- writing -------------------------------------------------------------------------
    def add(self, rec: RockRecord, *, replace: bool = False) -> int:
        """Store ``rec`` in one transaction and return its id.

        A record of the same name is an :class:`~vsikit.errors.InputError`, unless
        ``replace`` is set: then that record is overwritten in place (same id; the time is
        the record's ``created_at``, else now).
        """
        return self.add_many([rec], replace=replace)[0]

    def add_many(self, records: Sequence[RockRecord], *,
                 replace: bool = False) -> builtins.list[int]:
        """Store several records in one transaction: all land or none (return their ids).

        A taken or repeated name raises :class:`RecordConflict` with the batch ``index``.
        """
        seen: dict[str, int] = {}
        for i, rec in enumerate(records):
            if rec.name in seen:
                raise RecordConflict(f"name {rec.name!r} repeats record {seen[rec.name] + 1}",
                                     index=i)
            seen[rec.name] = i

        rows = [row_values(rec) for rec in records]
        limits = column_limits()
        for i, values in enumerate(rows):
            check_lengths(values, i, limits)

        def work(session: Session) -> builtins.list[int]:
            existing = _ids_of(session, list(seen))
            if existing and not replace:
                i = min(seen[n] for n in existing)
                name = records[i].name
                raise RecordConflict(f"a rock named {name!r} already exists (id "
                                     f"{existing[name]}); choose another name or replace it",
                                     index=i)
            updates = [{"id": existing[r.name], **v} for r, v in zip(records, rows, strict=True)
                       if r.name in existing]
            if updates:
                session.execute(update(RockRow), updates)
            new = [v for r, v in zip(records, rows, strict=True) if r.name not in existing]
            last = session.scalar(select(func.max(RockRow.id))) or 0
            try:
                for k in range(0, len(new), BATCH_ROWS):
                    session.execute(insert(cast(Table, RockRow.__table__)), new[k:k + BATCH_ROWS])
            except IntegrityError as exc:  # another writer took a name meanwhile
                first = next(i for i, r in enumerate(records) if r.name not in existing)
                what = f"a rock named {records[first].name!r}" if len(new) == 1 else \
                    "a rock of this batch"
                raise RecordConflict(f"{what} already exists (another writer added it "
                                     "meanwhile); run the import again", index=first) from exc
            fresh = {str(v["name"]) for v in new}
            added = session.execute(select(RockRow.name, RockRow.id).where(RockRow.id > last))
            ids = {**existing, **{n: rid for n, rid in added if n in fresh}}
            return [ids[r.name] for r in records]

        return self._write(work)

    def check_writable(self) -> None:
        """Raise :class:`~vsikit.materials.engine.WriteDenied` unless this user may add
        records (to ask before a long piece of work whose result is to be saved).

        An insert of no rows: the database checks the right to insert, nothing is written.
        """
        table = cast(Table, RockRow.__table__)

        def probe(session: Session) -> None:
            session.execute(insert(table).from_select(
                ["name"], select(literal("")).where(false())))

        self._write(probe)

    def delete(self, name_or_id: str | int) -> RockRecord:
        """Remove one record (looked up as :meth:`get` does) and return what it held."""
        rec = self.get(name_or_id)

        def work(session: Session) -> None:
            row = session.get(RockRow, rec.id)
            if row is None:
                raise InputError(f"rock {rec.name!r} was removed meanwhile", field="material")
            session.delete(row)

        self._write(work)
        return rec

    def _write(self, work: Callable[[Session], T]) -> T:
        try:
            return run_write(self._engine, work)
        except SQLAlchemyError as exc:
            raise DatabaseError(f"{self.url}: {getattr(exc, 'orig', exc)}") from exc


def _schema_denied(engine: Engine, exc: WriteDenied) -> WriteDenied:
    """The error of a user who may not create or upgrade the tables (which, and how to)."""
    try:
        with engine.connect() as conn:
            found = schema_version(conn)
    except (SQLAlchemyError, DatabaseError):
        found = -1
    if found == 0:
        what = "create the tables of the empty database"
    elif found > 0:
        what = f"upgrade from schema version {found} to {CURRENT_VERSION} the database"
    else:
        what = "create or upgrade the tables of"
    denied = write_denied(engine, exc.__cause__ or exc, what)
    return WriteDenied(str(denied) + " (a writer role creates or upgrades them by opening the "
                       "database once with this vsikit)", user=denied.user)


def _plain(text: str) -> str:
    """Lower case without accents: ``Källered`` -> ``kallered``."""
    decomposed = unicodedata.normalize("NFKD", text.casefold())
    return "".join(c for c in decomposed if not unicodedata.combining(c))


def similar_names(key: str, names: list[str], most: int = 3) -> list[str]:
    """Names a mistyped ``key`` may have meant: those that contain it (accents and case
    aside), else the closest by spelling.

    >>> similar_names("kallered", ["Granite, Källered (16 mm)", "Diabase, Ubbarp (19 mm)"])
    ['Granite, Källered (16 mm)']
    >>> similar_names("Diabse, Ubbarp (19 mm)", ["Diabase, Ubbarp (19 mm)"])
    ['Diabase, Ubbarp (19 mm)']
    """
    plain = _plain(key.strip())
    if not plain:
        return []
    inside = [n for n in names if plain in _plain(n)]
    if inside:
        return inside[:most]
    by_plain = {_plain(n): n for n in names}
    return [by_plain[m] for m in difflib.get_close_matches(plain, list(by_plain), n=most,
                                                          cutoff=0.6)]
