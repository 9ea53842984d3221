"""CSV import and export of rock records.

One record per row, header on row 1. Columns (only the first five are required):

``name, rock_type, f_mat, e0_min, alpha`` then ``site, location, top_size_mm, feed_source,
beta1, beta2, beta3, beta4, provenance, data_source, fit_rms_pct, notes, energy_convention,
energy_source, flags, progeny_model, progeny_params, surface, param_sources, strength``
(the last four JSON objects: :mod:`vsikit.materials.models`; a row without them is the
cubic of its beta, without surface breakage, its sources ``unknown``, selecting by Eq. 1).

``energy_source`` is the identifier of the energy source the values were calibrated under
(:mod:`vsikit.vsi.energy_id`, e.g. ``default`` or ``table:statistic=mean,sha256=...``).
A row without it (an older export, an empty cell) gets what the row implies
(:func:`vsikit.vsi.energy_id.implied_source`): ``legacy`` for ``si-vtip2``, ``default``
for published and estimated values and for calibrations whose notes name the default
source, ``unknown`` for any other calibration.

An export also writes ``id`` and ``created_at``; an import ignores ``id`` (the database
numbers its rows) and keeps ``created_at`` when it is filled in (ISO 8601, UTC when no zone).
Commas or semicolons separate the values; the file is UTF-8 (a BOM is fine).

Examples
--------
>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "rocks.csv"
>>> _ = path.write_text("name,rock_type,f_mat,e0_min,alpha\\nA,granite,1.2,17,0.88\\n")
>>> [r.name for r in read_rocks_csv(path)]
['A']
>>> _ = path.write_text("name,rock_type,f_mat,e0_min,alpha\\nA,granite,1.2,seventeen,0.88\\n")
>>> read_rocks_csv(path)
Traceback (most recent call last):
...
vsikit.errors.InputError: ...rocks.csv, row 2, field 'e0_min': not a number: 'seventeen'
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vsikit.breakage import DEFAULT_BETA
from vsikit.breakage.convention import DEFAULT_CONVENTION
from vsikit.errors import InputError
from vsikit.materials.models import RECORD_FIELDS
from vsikit.materials.record import RockRecord
from vsikit.readers import read_text
from vsikit.safe_csv import parse_number, plain_cell
from vsikit.vsi.energy_id import implied_source

if TYPE_CHECKING:
    from vsikit.materials.database import MaterialDatabase

REQUIRED = ("name", "rock_type", "f_mat", "e0_min", "alpha")
OPTIONAL = ("site", "location", "top_size_mm", "feed_source", "beta1", "beta2", "beta3",
            "beta4", "provenance", "data_source", "fit_rms_pct", "notes", "energy_convention",
            "energy_source", "flags", *RECORD_FIELDS)
#: Cells holding a JSON object (the breakage model's fields but its name).
_JSON = RECORD_FIELDS[1:]
#: Column order of an export.
EXPORT_COLUMNS = ("id", *REQUIRED, *OPTIONAL, "created_at")
_NUMBERS = ("f_mat", "e0_min", "alpha", "top_size_mm", "beta1", "beta2", "beta3", "beta4",
            "fit_rms_pct")


def _number(text: str, field: str, where: dict[str, Any]) -> float | None:
    t = text.strip()
    decimal_comma = bool(where.get("decimal_comma"))
    where = {k: v for k, v in where.items() if k in ("file", "row")}
    if t == "":
        if field in REQUIRED:
            raise InputError("missing value", field=field, **where)
        return None
    try:
        v = parse_number(t, decimal_comma=decimal_comma)
    except ValueError:
        raise InputError(f"not a number: {t!r}", field=field, **where) from None
    if not math.isfinite(v):
        raise InputError(f"must be a finite number, got {t!r}", field=field, **where)
    return v


def _when(text: str, where: dict[str, Any]) -> datetime | None:
    t = text.strip()
    if not t:
        return None
    try:
        when = datetime.fromisoformat(t)
    except ValueError:
        raise InputError(f"not an ISO 8601 time: {t!r}", field="created_at", **where) from None
    utc: datetime | None
    try:
        utc = when.astimezone(UTC) if when.tzinfo is not None else when.replace(tzinfo=UTC)
    except OverflowError:  # 0001-01-01T00:00+14:00 is before the calendar in UTC
        utc = None
    if utc is None or not 1900 <= utc.year <= 9000:
        raise InputError(f"{t!r} is outside the years 1900 to 9000 (UTC)", field="created_at",
                         **where)
    return utc


def _record(row: dict[str, str], where: dict[str, Any], *,
            decimal_comma: bool = False) -> RockRecord:
    nums = {k: _number(row[k], k, {**where, "decimal_comma": decimal_comma})
            for k in _NUMBERS if k in row}
    beta = list(DEFAULT_BETA)
    for i in range(4):
        v = nums.get(f"beta{i + 1}")
        if v is not None:
            beta[i] = v
    kw: dict[str, Any] = {k: row[k] for k in ("name", "rock_type", "site", "location",
                                             "feed_source", "data_source", "notes") if k in row}
    for key in ("provenance", "energy_convention", "energy_source", "flags", "progeny_model"):
        if row.get(key, "").strip():
            kw[key] = row[key]
    for key in _JSON:
        if row.get(key, "").strip():
            try:
                value = json.loads(row[key])
            except ValueError:
                value = None
            if not isinstance(value, dict):
                raise InputError(f"must be a JSON object, got {row[key]!r}", field=key, **where)
            kw[key] = value
    if "energy_source" not in kw:  # an older file, or an empty cell: what the row implies
        kw["energy_source"] = implied_source(kw.get("provenance", "calibrated"),
                                             kw.get("energy_convention", DEFAULT_CONVENTION),
                                             kw.get("notes", "")).text
    kw.update({k: nums.get(k) for k in ("f_mat", "e0_min", "alpha", "top_size_mm",
                                        "fit_rms_pct")})
    kw["beta"] = (beta[0], beta[1], beta[2], beta[3])
    try:
        return RockRecord(**kw, created_at=_when(row.get("created_at", ""), where))
    except InputError as exc:
        field = "beta1..beta4" if exc.field == "beta" else exc.field
        raise InputError(exc.message, field=field, **where) from None


def read_rocks_csv(path: str | Path) -> list[RockRecord]:
    """Read and check every row; the first bad one raises an error naming row and field."""
    return [rec for _, rec in _read_rows(Path(path))]


def _read_rows(p: Path) -> list[tuple[int, RockRecord]]:
    """(spreadsheet row number, record) of every non-blank data row."""
    text = read_text(p, what="materials CSV file")
    first = text.split("\n", 1)[0]
    if not first.strip():
        raise InputError("empty file; expected a header row", file=str(p), row=1)
    delimiter = ";" if ";" in first and "," not in first else ","
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    header = [h.strip() for h in next(reader)]
    known = set(EXPORT_COLUMNS)
    for i, h in enumerate(header):
        if h in header[:i]:
            raise InputError(f"the column repeats (columns {header.index(h) + 1} and {i + 1}); "
                             "give each column once", file=str(p), row=1, field=h)
    for h in header:
        if h not in known:
            raise InputError(f"unknown column; expected some of {', '.join(EXPORT_COLUMNS)}",
                             file=str(p), row=1, field=h)
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise InputError(f"missing column(s) {', '.join(missing)}", file=str(p), row=1,
                         field=missing[0])
    out = []
    names: dict[str, int] = {}
    for n, cells in enumerate(reader, start=2):
        if not any(c.strip() for c in cells):
            continue
        where: dict[str, Any] = {"file": str(p), "row": n}
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} values for {len(header)} columns", **where)
        cells = [plain_cell(c) for c in cells]
        rec = _record(dict(zip(header, cells, strict=True)), where,
                      decimal_comma=delimiter == ";")
        if rec.name in names:
            raise InputError(f"name {rec.name!r} repeats row {names[rec.name]}", field="name",
                             **where)
        names[rec.name] = n
        out.append((n, rec))
    return out


def read_import_rows(path: str | Path) -> list[tuple[int, RockRecord]]:
    """(row number, record) of every data row of ``path``, each checked; a file without
    data rows is an :class:`~vsikit.errors.InputError`. Nothing touches a database, so a
    front end can refuse a bad file before it opens (or creates) one."""
    p = Path(path)
    rows = _read_rows(p)
    if not rows:
        raise InputError("no data rows", file=str(p), row=2)
    return rows


def import_rocks_csv(db: MaterialDatabase, path: str | Path, *, replace: bool = False,
                     rows: list[tuple[int, RockRecord]] | None = None) -> list[int]:
    """Import every row of ``path`` in one transaction (all or nothing); return the new ids.

    A bad value, a repeated name or a name already in the database (unless ``replace``)
    raises :class:`~vsikit.errors.InputError` naming the file, row and field, and imports
    nothing. ``rows`` are those :func:`read_import_rows` read already.
    """
    from vsikit.materials.database import RecordRejected

    p = Path(path)
    if rows is None:
        rows = read_import_rows(p)
    try:
        return db.add_many([rec for _, rec in rows], replace=replace)
    except RecordRejected as exc:
        raise InputError(exc.message, file=str(p), row=rows[exc.index][0],
                         field=exc.field) from None


def _export_cells(rec: RockRecord) -> list[Any]:
    d = rec.as_dict()
    b = d.pop("beta")
    d.update({f"beta{i + 1}": b[i] for i in range(4)}, flags=";".join(d["flags"]))
    d.update({k: json.dumps(d[k]) for k in _JSON if d[k] is not None})
    return ["" if d[c] is None else (repr(d[c]) if isinstance(d[c], float) else d[c])
            for c in EXPORT_COLUMNS]


def rocks_csv_text(records: Iterable[RockRecord]) -> str:
    """The CSV text of an export (columns :data:`EXPORT_COLUMNS`).

    Text that a spreadsheet would run as a formula is written with a leading apostrophe
    (:func:`vsikit.safe_csv.safe_cell`), and so is text that starts with an apostrophe
    before such a formula; an import takes off exactly that one apostrophe, so an export
    imports back to the same records.

    >>> rec = RockRecord(name="'=A1 granite", rock_type="granite", f_mat=1.2, e0_min=17,
    ...                  alpha=0.88)
    >>> rocks_csv_text([rec]).splitlines()[1].split(",")[1]
    "''=A1 granite"
    """
    from vsikit.safe_csv import safe_rows

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerows(safe_rows([EXPORT_COLUMNS, *(_export_cells(r) for r in records)]))
    return buf.getvalue()


def write_rocks_csv(records: Iterable[RockRecord], path: str | Path) -> Path:
    """Write :func:`rocks_csv_text` to ``path`` atomically (:mod:`vsikit.outputs`)."""
    from vsikit.outputs import Outputs

    with Outputs() as outs:
        target = outs.file("CSV_PATH", path)
        assert target is not None
        outs.check()
        outs.write(target, rocks_csv_text(records))
        outs.commit()
    return Path(path)
