"""Event-table files of a run folder: part files, merging, truncation, reading.

While a run goes on, each parser session writes ``events/part-NNNNN.parquet``; a finished
run merges them into ``events.parquet``. :func:`read_events` reads whatever is there.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from vsikit.dem.events import EVENT_SCHEMA


def truncate_parts(run_dir: str | Path, last_step: int) -> None:
    """Drop events after ``last_step`` from the part files (before resuming from it)."""
    for part in sorted((Path(run_dir) / "events").glob("part-*.parquet")):
        table = pq.read_table(part)
        keep = table.filter(pc.less_equal(table["step"], last_step))
        pq.write_table(keep, part)


def merge_parts(run_dir: str | Path) -> Path:
    """Stream every part into ``events.parquet`` (row group by row group) and delete them."""
    run_dir = Path(run_dir)
    parts = sorted((run_dir / "events").glob("part-*.parquet"))
    out = run_dir / "events.parquet"
    tmp = run_dir / "events.parquet.tmp"
    with pq.ParquetWriter(tmp, EVENT_SCHEMA) as writer:
        if out.exists():
            for batch in pq.ParquetFile(out).iter_batches():
                writer.write_batch(batch)
        for part in parts:
            for batch in pq.ParquetFile(part).iter_batches():
                writer.write_batch(batch)
    tmp.replace(out)
    for part in parts:
        part.unlink()
    return out


def read_events(run_dir: str | Path) -> pd.DataFrame:
    """The event table of a run folder (merged table and any unmerged parts)."""
    run_dir = Path(run_dir)
    tables = []
    if (run_dir / "events.parquet").exists():
        tables.append(pq.read_table(run_dir / "events.parquet"))
    tables += [pq.read_table(p) for p in sorted((run_dir / "events").glob("part-*.parquet"))]
    if not tables:
        return EVENT_SCHEMA.empty_table().to_pandas()
    return pa.concat_tables(tables).to_pandas()
