"""placement.parquet is written one row group at a time (placement.table.write_table, for the
design run's peak memory): the same columns, values and metadata as the whole table at once."""

import numpy as np
import pyarrow.parquet as pq

import placement.table as T
from placement.config import parse_config
from placement.run import run_placement
from placement.synthetic import synthetic_modal_data


def test_place_table_in_row_groups_equals_the_whole_table(tmp_path, monkeypatch):
    md = synthetic_modal_data(n_modes=4, nx=10, ny=4, seed=3)
    cfg = parse_config({"theta_step_deg": 15.0, "figures": False, "vtu": False}, source="test")
    res = run_placement(md, cfg, workers=1)
    n = int(np.prod(res.candidates.shape))
    monkeypatch.setattr(T, "ROW_GROUP", 97)  # not a divisor of n: a short last group
    path = T.write_table(res, tmp_path / "p.parquet")
    whole = T.candidate_table(res)
    got = pq.read_table(path)
    assert pq.read_metadata(path).num_row_groups == -(-n // 97) > 2
    assert got.schema.metadata == whole.schema.metadata
    assert got.column_names == whole.column_names and got.num_rows == n
    a, b = T.read_table(path), T.read_table(_whole(whole, tmp_path))
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def _whole(table, tmp_path):
    p = tmp_path / "whole.parquet"
    pq.write_table(table, p)
    return p
