"""The candidate table of a placement run: every candidate in Parquet, the best per element in CSV.

A 1-degree map of the bundled suspension has 1.2 million candidates (elements x surfaces x
angles); as text that is ~100 MB.  So the full table is written once in a binary columnar
form and the CSV holds what an engineer reads:

* ``placement.parquet`` -- one row per candidate (surface, element, angle: the order of
  :attr:`PlacementResult.maps`), columns ``element, region, surface, theta_deg``, every
  criterion and ``validity``; float64 values exactly as computed (byte-stream-split + zstd,
  lossless).  Read with ``pyarrow.parquet.read_table`` or ``pandas.read_parquet``; the
  file's metadata names the ranking criterion, the units and the row order.
* ``placement.csv`` -- the best candidate of every element (over surfaces and angles, by
  the ranking criterion), best first, with its ``rank``; a first comment line (``#``) names
  the full table's file.
* ``placement_full.csv`` (on request) -- every candidate as text, the columns of the table.

Every file is written atomically (temporary sibling, then rename) and reproducibly (the
same result gives the same bytes).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from fem.files import atomic_write

from .config import CRITERIA
from .run import PlacementResult

__all__ = ["TABLE", "BEST_CSV", "FULL_CSV", "columns", "candidate_table", "write_table", "write_best_csv", "write_full_csv", "read_table"]

#: File names of the three outputs.
TABLE, BEST_CSV, FULL_CSV = "placement.parquet", "placement.csv", "placement_full.csv"

_UNITS = {"lqg_exact": "m^2", "lqg_approx": "m^2", "lqg_discrete": "m^2", "theta_deg": "deg"}


def columns(res: PlacementResult) -> list[str]:
    """Column names: ``element, region, surface, theta_deg``, the criteria (the usual three
    first, then the others in configuration order), ``validity``."""
    cols = ["element", "region", "surface", "theta_deg"]
    req = ["lqg_exact", "lqg_approx", "obs_min_eig"]
    cols += [c for c in req if c in res.maps] + [c for c in res.maps if c not in req]
    return cols + ["validity"]


def candidate_table(res: PlacementResult, rows: tuple | None = None):
    """A ``pyarrow.Table`` of the candidates (all of them, or the flat indices ``rows``)."""
    import pyarrow as pa

    c = res.candidates
    S, E, T = c.shape
    flat = np.arange(S * E * T) if rows is None else np.asarray(rows, dtype=np.int64)
    s, e, t = np.unravel_index(flat, (S, E, T))
    regions, region_code = np.unique(np.asarray(c.region, dtype=str), return_inverse=True)
    data = {
        "element": pa.array(np.asarray(c.element_id, dtype=np.int64)[e]),
        "region": pa.DictionaryArray.from_arrays(pa.array(region_code.reshape(-1)[e].astype(np.int32)), pa.array(regions.tolist())),
        "surface": pa.DictionaryArray.from_arrays(pa.array(s.astype(np.int32)), pa.array(list(c.surfaces))),
        "theta_deg": pa.array(np.asarray(c.theta_deg, dtype=float)[t]),
    }
    for name in columns(res)[4:]:
        m = res.validity if name == "validity" else res.maps[name]
        data[name] = pa.array(np.ascontiguousarray(m).reshape(-1)[flat])
    return pa.table(data).replace_schema_metadata(_meta(res, list(data), rows is None))


def _meta(res: PlacementResult, names: list[str], full: bool) -> dict[str, str]:
    """The schema metadata of a candidate table with columns ``names`` (``full``: every
    candidate in C order, else rows in rank order)."""
    return {
        "flexgage": "placement candidate table 1",
        "rank_by": res.rank_by,
        "row_order": "surface, element, theta (C order of surfaces x elements x angles)" if full else "rank",
        "units": json.dumps({k: _UNITS.get(k, "see placement.json criteria_meaning") for k in names if k not in ("element", "region", "surface")}),
        "criteria_meaning": json.dumps({k: CRITERIA[k][1] for k in res.maps}),
        "surfaces": json.dumps(list(res.candidates.surfaces)),
    }


#: Rows per row group of ``placement.parquet``: the table is built and written one row group
#: at a time (the whole table at once was the design run's peak memory: +~60 MB).
ROW_GROUP = 1 << 17


def write_table(res: PlacementResult, path: str | Path) -> Path:
    """``placement.parquet``: every candidate, lossless float64 (byte-stream-split + zstd), in
    row groups of :data:`ROW_GROUP` rows, each built when it is written."""
    import pyarrow.parquet as pq

    floats = columns(res)[3:]
    n = int(np.prod(res.candidates.shape))

    def write(tmp):
        writer = None
        try:
            for a in range(0, max(n, 1), ROW_GROUP):
                part = candidate_table(res, np.arange(a, min(n, a + ROW_GROUP)))
                part = part.replace_schema_metadata(_meta(res, part.column_names, True))
                if writer is None:
                    writer = pq.ParquetWriter(tmp, part.schema, compression="zstd", compression_level=3,
                                              use_dictionary=["region", "surface"], use_byte_stream_split=floats)
                writer.write_table(part, row_group_size=ROW_GROUP)
        finally:
            if writer is not None:
                writer.close()

    return atomic_write(path, write)


def read_table(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a ``placement.parquet`` as numpy arrays (strings for region/surface)."""
    import pyarrow.parquet as pq

    t = pq.read_table(path)
    out = {}
    for name in t.column_names:
        col = t.column(name).combine_chunks()
        if hasattr(col, "dictionary"):
            out[name] = np.asarray(col.dictionary.to_pylist(), dtype=str)[col.indices.to_numpy()]
        else:
            out[name] = col.to_numpy()
    return out


def _write_csv(table, path: Path, comment: str | None) -> Path:
    import pyarrow.csv as pcsv

    opts = pcsv.WriteOptions(quoting_style="needed")

    def write(tmp):
        with open(tmp, "wb") as f:
            if comment:
                f.write(comment.encode())
            pcsv.write_csv(table, f, write_options=opts)

    return atomic_write(path, write)


def write_best_csv(res: PlacementResult, path: str | Path, table_name: str = TABLE) -> Path:
    """``placement.csv``: the best candidate of every element, best first, with its rank."""
    import pyarrow as pa

    best, s, t = res.per_element_best()
    order = np.argsort(best, kind="stable") if CRITERIA[res.rank_by][0] == "min" else np.argsort(-best, kind="stable")
    S, E, T = res.candidates.shape
    flat = np.ravel_multi_index((s[order], order, t[order]), (S, E, T))
    table = candidate_table(res, flat)
    table = table.add_column(0, "rank", pa.array(np.arange(1, E + 1, dtype=np.int64)))
    comment = (f"# best candidate of each of the {E} elements (over surfaces and angles) by {res.rank_by}, "
               f"best first; every one of the {S * E * T} candidates: {table_name}\n")
    return _write_csv(table, Path(path), comment)


def write_full_csv(res: PlacementResult, path: str | Path) -> Path:
    """``placement_full.csv``: every candidate as text (the columns of the table)."""
    return _write_csv(candidate_table(res), Path(path), None)
