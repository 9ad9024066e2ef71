"""Reads a drillsweep Parquet file with pyarrow (and DuckDB when installed) and checks
the schema contract. Usage: python3 tests/check_parquet.py FILE ROWS [COLUMN ...]

With --dataset, DIR is a directory of shard files (part-K-of-N.parquet) that must read
as one dataset: pyarrow.dataset and DuckDB's read_parquet('DIR/*.parquet') each see
every point exactly once. Usage: python3 tests/check_parquet.py --dataset DIR ROWS [COLUMN ...]"""
import sys

import pyarrow.parquet as pq

if sys.argv[1:2] == ["--dataset"]:
    import pyarrow.dataset as ds

    path, rows, columns = sys.argv[2], int(sys.argv[3]), sys.argv[4:]
    dataset = ds.dataset(path, format="parquet")
    assert len(dataset.files) >= 1, dataset.files
    table = dataset.to_table()
    assert table.num_rows == rows, (table.num_rows, rows)
    meta = dataset.schema.metadata or {}
    for key in (b"drillsweep.spec", b"drillsweep.spec_hash", b"drillsweep.shard"):
        assert key in meta, (key, list(meta))
    for c in columns:
        assert c in table.column_names, (c, table.column_names)
    ids = sorted(table.column("point_id").to_pylist())
    assert ids == list(range(rows)), ids
    try:
        import duckdb
    except ImportError:
        duckdb = None
    if duckdb is not None:
        n, distinct, lo, hi = duckdb.sql(
            f"select count(*), count(distinct point_id), min(point_id), max(point_id) "
            f"from read_parquet('{path}/*.parquet')"
        ).fetchall()[0]
        assert (n, distinct, lo, hi) == (rows, rows, 0, rows - 1), (n, distinct, lo, hi)
    files = len(dataset.files)
    print(f"pyarrow.dataset {'and duckdb ' if duckdb else ''}read {path} ({files} files) as one dataset: {rows} rows OK")
    sys.exit(0)

path, rows, columns = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
table = pq.read_table(path)
assert table.num_rows == rows, (table.num_rows, rows)
meta = table.schema.metadata or {}
for key in (b"drillsweep.spec", b"drillsweep.params", b"drillsweep.version"):
    assert key in meta, (key, list(meta))
for c in columns:
    assert c in table.column_names, (c, table.column_names)
kv = pq.ParquetFile(path).metadata.metadata
assert b"drillsweep.spec" in kv
ids = table.column("point_id").to_pylist()
assert ids == sorted(ids)
try:
    import duckdb
except ImportError:
    duckdb = None
if duckdb is not None:
    n = duckdb.sql(f"select count(*) from read_parquet('{path}')").fetchall()[0][0]
    assert n == rows, (n, rows)
print(f"pyarrow {'and duckdb ' if duckdb else ''}read {path}: {rows} rows OK")
