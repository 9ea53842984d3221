"""Read and write PSDs as CSV (``sieve_mm,passing_pct``) and from Excel sheets."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from vsikit.errors import InputError
from vsikit.psd.distribution import PSD
from vsikit.psd.grid import SizeGrid
from vsikit.psd.resample import validate_passing

SIEVE_COLUMN = "sieve_mm"
PASSING_COLUMN = "passing_pct"


def _parse_table(rows: list[list[str]], source: str) -> tuple[np.ndarray, np.ndarray]:
    if not rows:
        raise InputError("file is empty; expected a header 'sieve_mm,passing_pct'", file=source)
    header = [h.strip().lower() for h in rows[0]]
    if SIEVE_COLUMN not in header or PASSING_COLUMN not in header:
        raise InputError(
            f"missing header: expected columns '{SIEVE_COLUMN}' and '{PASSING_COLUMN}', "
            f"found {rows[0]!r}", file=source, row=1)
    i_s, i_p = header.index(SIEVE_COLUMN), header.index(PASSING_COLUMN)
    sieves, passing = [], []
    for line_no, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        vals = []
        for idx, name in ((i_s, SIEVE_COLUMN), (i_p, PASSING_COLUMN)):
            text = row[idx].strip() if idx < len(row) else ""
            try:
                vals.append(float(text) if text else float("nan"))
            except ValueError:
                raise InputError(f"not a number: {text!r}", file=source, row=line_no,
                                 field=name) from None
        sieves.append(vals[0])
        passing.append(vals[1])
    if len(sieves) < 2:
        raise InputError("a PSD needs at least two sieve rows", file=source)
    s, p = validate_passing(sieves, passing, source=source, first_row=2)
    return s, p


def read_passing_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read and validate a ``sieve_mm,passing_pct`` CSV; return (sieves mm, passing %)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("file not found", file=str(path))
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.reader(fh))
    return _parse_table(rows, str(path))


def read_psd_csv(
    path: str | Path, grid: SizeGrid | Sequence[float] | None = None, *,
    mass_flow_tph: float | None = None,
) -> PSD:
    """Read a PSD from a CSV of cumulative % passing and resample it onto ``grid``.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp(); f = os.path.join(d, "feed.csv")
    >>> _ = open(f, "w").write("sieve_mm,passing_pct\\n1,10\\n4,50\\n16,100\\n")
    >>> round(read_psd_csv(f).p50_mm, 2)
    4.0
    """
    s, p = read_passing_csv(path)
    return PSD.from_passing(s, p, grid, mass_flow_tph=mass_flow_tph, name=Path(path).stem,
                            source=str(path))


def read_psd_excel(
    path: str | Path, sheet: str | int = 0, grid: SizeGrid | Sequence[float] | None = None,
) -> PSD:
    """Read a PSD from an Excel sheet with the same two columns as the CSV format."""
    path = Path(path)
    if not path.is_file():
        raise InputError("file not found", file=str(path))
    frame = pd.read_excel(path, sheet_name=sheet, header=None, dtype=str)
    rows = [["" if (isinstance(v, float) or v is None) else str(v) for v in r]
            for r in frame.itertuples(index=False, name=None)]
    source = f"{path} [sheet {sheet}]"
    s, p = _parse_table(rows, source)
    return PSD.from_passing(s, p, grid, name=path.stem, source=source)


def read_psd(path: str | Path, grid: SizeGrid | Sequence[float] | None = None) -> PSD:
    """Read a PSD from ``.csv`` or ``.xlsx``/``.xls`` by the file's extension."""
    suffix = Path(path).suffix.lower()
    if suffix in (".xlsx", ".xlsm", ".xls"):
        return read_psd_excel(path, grid=grid)
    return read_psd_csv(path, grid)


def write_psd_csv(psd: PSD, path: str | Path) -> Path:
    """Write a PSD's cumulative % passing at its grid sieves as CSV."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([SIEVE_COLUMN, PASSING_COLUMN])
        for s, p in psd.to_table():
            w.writerow([f"{s:g}", f"{p:.6f}"])
    return path
