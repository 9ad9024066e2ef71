//! What every file says about how it was made: the same key-value metadata in the
//! Parquet footer and in the Arrow schema (what `pyarrow.parquet.read_table(...)
//! .schema.metadata` shows), for every kind of file, with its kind, version and the
//! settings that made it.

use crate::common::*;
use std::process::Command;

/// Writes one file of every kind in `d`; returns their paths and kinds.
fn every_kind(d: &std::path::Path) -> Vec<(String, &'static str)> {
    std::fs::write(d.join("k.toml"), EVERY_COMMAND).unwrap();
    let mut out = Vec::new();
    for (cmd, kind) in [
        ("run", "sweep"),
        ("frontier", "frontier"),
        ("lobes", "lobes"),
        ("orbits", "orbits"),
    ] {
        let file = format!("{cmd}.parquet");
        let o = run_in(d, &[cmd, "k.toml", "-q", "-o", &file]);
        assert!(o.status.success(), "{cmd}: {}", stderr(&o));
        out.push((file, kind));
    }
    let o = run_in(
        d,
        &[
            "run",
            "k.toml",
            "-q",
            "--shard",
            "0/2",
            "-o",
            "shards/part-0-of-2.parquet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(
        d,
        &[
            "run",
            "k.toml",
            "-q",
            "--shard",
            "1/2",
            "-o",
            "shards/part-1-of-2.parquet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(d, &["merge", "shards", "-o", "merged.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    out.push(("merged.parquet".into(), "sweep"));
    let o = run_in(
        d,
        &[
            "simulate",
            "--horizon",
            "0.5",
            "--until",
            "first_stick",
            "--window",
            "0.25",
            "--max-steps",
            "100000",
            "--trajectory",
            "t.parquet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    out.push(("t.parquet".into(), "trajectory"));
    out
}

#[test]
fn every_file_carries_its_metadata_in_the_footer_and_the_arrow_schema() {
    if !python_can_import("pyarrow") {
        return;
    }
    let d = scratch("provenance_pyarrow");
    for (file, kind) in every_kind(&d) {
        let script = format!(
            r#"
import json, sys, pyarrow.parquet as pq
path = {path:?}
schema = pq.read_table(path).schema.metadata or {{}}
footer = pq.ParquetFile(path).metadata.metadata or {{}}
footer = {{k: v for k, v in footer.items() if k != b"ARROW:schema"}}
assert schema, "no Arrow schema metadata"
assert schema == footer, sorted(set(schema) ^ set(footer))
assert schema[b"drillsweep.kind"] == {kind:?}.encode(), schema[b"drillsweep.kind"]
assert schema[b"drillsweep.version"], "no version"
print("ok", len(schema))
"#,
            path = d.join(&file).display().to_string()
        );
        let o = Command::new("python3")
            .args(["-c", &script])
            .output()
            .unwrap();
        assert!(o.status.success(), "{file}: {}{}", stdout(&o), stderr(&o));
    }
}

#[test]
fn a_trajectory_records_its_run_settings_and_version() {
    let d = scratch("provenance_trajectory");
    let files = every_kind(&d);
    let (t, _) = files.last().unwrap();
    let kv = footer(&d.join(t));
    for (key, want) in [
        ("drillsweep.until", "first_stick"),
        ("drillsweep.window", "0.25"),
        ("drillsweep.max_steps", "100000"),
        ("drillsweep.kind", "trajectory"),
        ("drillsweep.version", env!("CARGO_PKG_VERSION")),
    ] {
        assert_eq!(kv.get(key).map(String::as_str), Some(want), "{key}");
    }
}
