//! The Parquet files are read by pyarrow (and DuckDB) as they are.
//!
//! Needs `python3` with `pyarrow`. Where they are missing the test says so and passes,
//! unless `DRILLSWEEP_REQUIRE_PYARROW=1` (set by `.ci/run`, which installs them), so
//! CI can never pass it without really reading the file.

use crate::common::*;
use std::process::Command;

#[test]
fn pyarrow_reads_the_sweep_file() {
    if !python_can_import("pyarrow") {
        return;
    }
    let d = scratch("pyarrow");
    let o = run_in(&d, &["run", "-q", "-o", "map.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let script = root().join("tests/check_parquet.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(d.join("map.parquet"))
        .arg("3634")
        .args([
            "point_id",
            "w0",
            "omega0",
            "modes",
            "status",
            "stable",
            "spectral_abscissa",
            "rightmost_kind",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    eprintln!("{}", stdout(&o));
}
