//! `drillsweep lobes` and `drillsweep frontier` end-to-end.

use crate::common::*;
use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn read(path: &std::path::Path) -> Vec<arrow_array::RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    assert!(b.schema().metadata().contains_key("drillsweep.spec"));
    b.build().unwrap().collect::<Result<_, _>>().unwrap()
}

#[test]
fn lobes_writes_hopf_and_double_hopf_rows() {
    let d = scratch("lobes");
    let spec = r#"
name = "lobes-test"
[lobes]
omega0 = [8.7218, 8.8195, 20.549]
w0 = { from = 10e3, to = 100e3 }
modes = 16
scan = 60
[output]
path = "lobes.parquet"
"#;
    std::fs::write(d.join("l.toml"), spec).unwrap();
    // `scan` is a key of older specs: accepted, and said to have no effect.
    let note = "`lobes.scan` = 60 has no effect: the lobes are traced exactly";
    let c = run_in(&d, &["check", "l.toml"]);
    assert!(
        c.status.success() && stdout(&c).contains(note),
        "{}",
        stdout(&c)
    );
    let o = run_in(&d, &["lobes", "l.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(note), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 double Hopf"), "{}", stdout(&o));
    let b = &read(&d.join("lobes.parquet"))[0];
    for c in ["omega0", "w0", "omega", "kind", "direction", "residual"] {
        assert!(b.column_by_name(c).is_some(), "{c}");
    }
    let kind = b.column_by_name("kind").unwrap().as_string::<i32>();
    let dir = b.column_by_name("direction").unwrap().as_string::<i32>();
    let om0 = b
        .column_by_name("omega0")
        .unwrap()
        .as_primitive::<Float64Type>();
    let w0 = b
        .column_by_name("w0")
        .unwrap()
        .as_primitive::<Float64Type>();
    let res = b
        .column_by_name("residual")
        .unwrap()
        .as_primitive::<Float64Type>();
    let mut dh = 0;
    for i in 0..b.num_rows() {
        assert!(res.value(i) < 1e-9);
        if kind.value(i) == "double_hopf" {
            dh += 1;
            assert!(om0.value(i) > 8.7218 && om0.value(i) < 8.8195);
        }
        if om0.value(i) == 20.549 {
            assert_eq!(dir.value(i), "destabilising");
            assert!((w0.value(i) - 45345.0).abs() < 10.0, "{}", w0.value(i));
        }
    }
    assert_eq!(dh, 1);
    // Rows are ordered by omega0.
    assert!((1..b.num_rows()).all(|i| om0.value(i) >= om0.value(i - 1)));

    let bad = "name = \"x\"\n[lobes]\nomega0 = [1]\nw0 = { from = 5e4, to = 1e4 }\n";
    std::fs::write(d.join("bad.toml"), bad).unwrap();
    let o = run_in(&d, &["lobes", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("lobes.w0"), "{}", stderr(&o));
}

#[test]
fn frontier_brackets_outcome_changes_to_the_tolerance() {
    let d = scratch("frontier");
    let spec = r#"
name = "frontier-test"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 4 }
omega0 = [2.0, 6.0]
modes = [8]
[simulation]
horizon = 10.0
perturbation = { dv = 0.01 }
[frontier]
tolerance = 200.0
[output]
path = "f.parquet"
"#;
    std::fs::write(d.join("f.toml"), spec).unwrap();
    let o = run_in(&d, &["frontier", "f.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let batches = read(&d.join("f.parquet"));
    let b = &batches[0];
    for c in [
        "omega0",
        "w0_low",
        "w0_high",
        "outcome_low",
        "outcome_high",
        "modes",
    ] {
        assert!(b.column_by_name(c).is_some(), "{c}");
    }
    let lo = b
        .column_by_name("w0_low")
        .unwrap()
        .as_primitive::<Float64Type>();
    let hi = b
        .column_by_name("w0_high")
        .unwrap()
        .as_primitive::<Float64Type>();
    let ol = b.column_by_name("outcome_low").unwrap().as_string::<i32>();
    let oh = b.column_by_name("outcome_high").unwrap().as_string::<i32>();
    let om0 = b
        .column_by_name("omega0")
        .unwrap()
        .as_primitive::<Float64Type>();
    assert!(
        b.num_rows() >= 1,
        "this grid has an outcome change along W0"
    );
    for i in 0..b.num_rows() {
        assert!(hi.value(i) - lo.value(i) <= 200.0 && hi.value(i) > lo.value(i));
        assert_ne!(ol.value(i), oh.value(i));
        // Re-simulating the bracket ends gives the recorded outcomes.
        for (w, want) in [(lo.value(i), ol.value(i)), (hi.value(i), oh.value(i))] {
            let o = bin()
                .args([
                    "simulate",
                    "--modes",
                    "8",
                    "--dv",
                    "0.01",
                    "--horizon",
                    "10",
                    "--json",
                ])
                .args([
                    "--w0",
                    &w.to_string(),
                    "--omega0",
                    &om0.value(i).to_string(),
                ])
                .output()
                .unwrap();
            let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
            assert_eq!(v["outcome"], want, "at W0 = {w}");
        }
    }
}

/// At Omega0 = 2 rad/s (N = 16, dv = 0.01 m/s) the bit sticks first below about
/// W0 = 50491.5 N and bounces first above it; near it the bit speed dips below zero for
/// well under a millisecond, so a located frontier needs events that cannot be missed.
/// `frontier` brackets that W0 to its 5 N tolerance.
#[test]
fn frontier_at_low_omega0_brackets_the_stick_dip_edge() {
    let d = scratch("frontier_omega0_2");
    let spec = r#"
name = "frontier-omega0-2"
[axes]
w0 = { from = 50000.0, to = 51000.0, steps = 3 }
omega0 = [2.0]
modes = [16]
[simulation]
horizon = 3.0
perturbation = { dv = 0.01 }
[frontier]
tolerance = 5.0
[output]
path = "f.parquet"
"#;
    std::fs::write(d.join("f.toml"), spec).unwrap();
    let o = run_in(&d, &["frontier", "f.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = &read(&d.join("f.parquet"))[0];
    assert_eq!(b.num_rows(), 1);
    let col = |c: &str| {
        b.column_by_name(c)
            .unwrap()
            .as_primitive::<Float64Type>()
            .value(0)
    };
    let (lo, hi) = (col("w0_low"), col("w0_high"));
    let ol = b
        .column_by_name("outcome_low")
        .unwrap()
        .as_string::<i32>()
        .value(0);
    let oh = b
        .column_by_name("outcome_high")
        .unwrap()
        .as_string::<i32>()
        .value(0);
    assert_eq!((ol, oh), ("stick_first", "bounce_first"));
    assert!(hi - lo <= 5.0 && hi > lo, "[{lo}, {hi}]");
    assert!(lo <= 50491.5 + 5.0 && hi >= 50491.5 - 5.0, "[{lo}, {hi}]");
}
