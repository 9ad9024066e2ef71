"""Reads a drillsweep Parquet file with pyarrow (and DuckDB when installed) and checks
the schema contract. Usage: python3 tests/check_parquet.py FILE ROWS [COLUMN ...]"""
import sys

import pyarrow.parquet as pq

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
