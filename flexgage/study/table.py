"""The study table: ``study.parquet`` (pyarrow) and ``study.csv``, one row per variant.

Column types come from the values: booleans, integers, floats (float64, NaN-free: a missing
value is null) and text; lists (a grid over an array key) are written as JSON text. Floats
are written to the CSV in their shortest round-trip form (``repr``), so both files are
byte-identical whenever the numbers are, whatever executor computed them.

>>> rows = [{"variant": 0, "a": 1.5, "s": "ok"}, {"variant": 1, "a": None, "s": "failed"}]
>>> print(csv_text(rows, ["variant", "a", "s"]), end="")
variant,a,s
0,1.5,ok
1,,failed
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

__all__ = ["column_type", "csv_text", "write_parquet", "read_table"]


def _norm(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (list, dict)):
        return json.dumps(v, sort_keys=True)
    return v


def column_type(values: list[Any]) -> str:
    """``bool``, ``int``, ``float`` or ``str`` for the non-null values of a column."""
    vals = [v for v in (_norm(x) for x in values) if v is not None]
    if vals and all(isinstance(v, bool) for v in vals):
        return "bool"
    if vals and all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        return "int"
    if vals and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return "float"
    return "str" if vals else "float"


def _cell(v: Any, kind: str) -> str:
    v = _norm(v)
    if v is None:
        return ""
    if kind == "bool":
        return "true" if v else "false"
    if kind == "float":
        return repr(float(v))
    return str(v)


def csv_text(rows: list[dict[str, Any]], cols: list[str]) -> str:
    """The CSV of ``rows`` with columns ``cols`` (empty cell: no value)."""
    kinds = {c: column_type([r.get(c) for r in rows]) for c in cols}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c), kinds[c]) for c in cols])
    return buf.getvalue()


def write_parquet(rows: list[dict[str, Any]], cols: list[str], path: Path) -> None:
    """Write ``rows`` as a Parquet file (zstd, no pandas metadata)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(), "str": pa.string()}
    arrays, fields = [], []
    for c in cols:
        vals = [_norm(r.get(c)) for r in rows]
        kind = column_type(vals)
        if kind == "float":
            vals = [None if v is None else float(v) for v in vals]
        elif kind == "str":
            vals = [None if v is None else str(v) for v in vals]
        arrays.append(pa.array(vals, type=types[kind]))
        fields.append(pa.field(c, types[kind]))
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields))
    pq.write_table(table, path, compression="zstd")


def read_table(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``study.parquet`` (for tests and follow-up studies)."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()
