"""Fast ascii point rows for PCD and PLY: one C-level format call to write, numpy's C parser
to read (both far faster than a Python loop over rows)."""

from __future__ import annotations

import io
import warnings

import numpy as np

from grasptool.errors import InputError


def format_rows(columns: list[np.ndarray], integer: set[int] = frozenset()) -> bytes:
    """Rows of space-separated values: '%.9g' (exact for float32) or '%d' for `integer` columns."""
    if not columns or len(columns[0]) == 0:
        return b""
    table = np.column_stack([np.asarray(c, dtype=np.float64) for c in columns])
    row = " ".join("%d" if i in integer else "%.9g" for i in range(table.shape[1])) + "\n"
    return ((row * table.shape[0]) % tuple(table.ravel().tolist())).encode("ascii")


def parse_rows(path, body: bytes, nrows: int, ncols: int, what: str) -> np.ndarray:
    """The first `nrows` rows of `ncols` numbers in `body` as float64 (nrows, ncols)."""
    if nrows == 0:
        return np.zeros((0, ncols))
    if not body.strip():
        raise InputError(f"{path}: truncated ascii {what}: header declares {nrows} points, the file has no data")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # blank lines are skipped; numpy warns about how it counts them
            table = np.loadtxt(io.BytesIO(body), dtype=np.float64, ndmin=2, max_rows=nrows, comments=None)
    except ValueError as exc:
        detail = str(exc).splitlines()[0].split(";")[0]
        raise InputError(f"{path}: truncated or malformed ascii {what} data ({detail})") from None
    if table.shape[0] < nrows:
        raise InputError(f"{path}: truncated ascii {what}: header declares {nrows} points, the file holds {table.shape[0]} rows")
    if table.shape[1] != ncols:
        raise InputError(f"{path}: ascii {what} rows hold {table.shape[1]} values, the header declares {ncols}")
    return table
