"""Reading the engine's dump files (local contact dumps and atom dumps).

A dump file holds one snapshot: ``ITEM: TIMESTEP``, a count, the box, then ``ITEM: ENTRIES``
(local dumps) or ``ITEM: ATOMS`` (atom dumps) with one row of numbers per contact or atom.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray


def read_dump(path: str | Path) -> tuple[int, NDArray[np.float64]]:
    """Step and rows ``(n, ncol)`` of one dump file (local or atoms).

    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "wall.10")
    >>> _ = open(p, "w").write("ITEM: TIMESTEP\\n10\\nITEM: NUMBER OF ENTRIES\\n1\\n"
    ...     "ITEM: BOX BOUNDS ff ff ff\\n0 1\\n0 1\\n0 1\\nITEM: ENTRIES a b\\n1.5 2\\n")
    >>> step, rows = read_dump(p)
    >>> step, rows.tolist()
    (10, [[1.5, 2.0]])
    """
    with open(path, "rb") as fh:
        step, ncol, data = split_dump(fh.read())
    return step, parse_rows(data, ncol)


def split_dump(raw: bytes) -> tuple[int, int, bytes]:
    """Step, number of columns and the data block of one dump file's bytes."""
    mark = raw.find(b"ITEM: ENTRIES")
    if mark < 0:
        mark = raw.find(b"ITEM: ATOMS")
    step = int(raw.split(b"\n", 2)[1])
    eol = raw.find(b"\n", mark)
    ncol = len(raw[mark:eol].split()) - 2
    data = raw[eol + 1:]
    return step, ncol, data if data.strip() else b""


def parse_rows(data: bytes, ncol: int) -> NDArray[np.float64]:
    """Rows ``(n, ncol)`` of whitespace-separated numbers (C parser for large blocks)."""
    if ncol <= 0 or not data:
        return np.empty((0, max(ncol, 1)))
    if len(data) < 20_000:  # small blocks: numpy has far less overhead per call
        return np.array(data.split(), dtype=np.float64).reshape(-1, ncol)
    frame = pd.read_csv(io.BytesIO(data), sep=" ", header=None, usecols=range(ncol),
                        dtype=np.float64, engine="c")
    return frame.to_numpy()
