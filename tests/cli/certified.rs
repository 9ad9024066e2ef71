//! Certified stability verdicts end to end: `drillsweep stability` at the points where
//! the Galerkin verdict used to be wrong, an uncertified point, `--method exact`, the
//! `n_unstable_exact` and `certified` columns of `run`, exact-mode runs identical for
//! any thread count and sharding, and the lobe file's new columns.

use crate::common::*;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt32Type};
use arrow_array::Array;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn json(args: &[&str]) -> serde_json::Value {
    let o = bin().args(args).arg("--json").output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

fn batches(path: &std::path::Path) -> Vec<arrow_array::RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

const ISSUE_POINTS: [(&[&str], u64, f64, f64); 3] = [
    (
        &["--w0", "30000", "--omega0", "0.5", "--modes", "4"],
        16,
        0.99652,
        20.0880,
    ),
    (
        &[
            "--w0", "8000", "--omega0", "0.15", "--modes", "16", "--set", "blades=3",
        ],
        74,
        0.21422,
        14.7028,
    ),
    (
        &[
            "--w0",
            "56570.031137557475",
            "--omega0",
            "0.5673328584082428",
            "--modes",
            "16",
        ],
        14,
        f64::NAN,
        f64::NAN,
    ),
];

#[test]
fn stability_is_unstable_with_the_exact_count_where_galerkin_missed_roots() {
    for (args, n, re, im) in ISSUE_POINTS {
        let mut a = vec!["stability"];
        a.extend_from_slice(args);
        let v = json(&a);
        assert_eq!(v["status"], "converged", "{args:?}");
        assert_eq!(v["method"], "galerkin");
        assert_eq!(v["stable"], false, "{args:?}");
        assert_eq!(v["n_unstable"], n, "{args:?}");
        assert_eq!(v["n_unstable_exact"], n, "{args:?}");
        assert_eq!(v["certified"], true);
        assert!(v["message"].is_null());
        if re.is_finite() {
            let rm = &v["rightmost"];
            assert!((rm["re"].as_f64().unwrap() - re).abs() < 5e-6, "{rm}");
            assert!((rm["im"].as_f64().unwrap() - im).abs() < 5e-5, "{rm}");
        }
        // Every counted root is listed with Re > tolerance, verified.
        let listed = v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["verified"] == true && e["re"].as_f64().unwrap() > 1e-9)
            .count() as u64;
        assert_eq!(listed, n);
        let o = bin().args(&a).output().unwrap();
        let t = stdout(&o);
        assert!(
            t.contains("verdict: UNSTABLE") && t.contains("certified by the exact count"),
            "{t}"
        );
    }
}

#[test]
fn exact_method_gives_the_same_verdict_at_any_number_of_modes() {
    for (args, n, _, _) in ISSUE_POINTS {
        let mut a = vec!["stability", "--method", "exact"];
        a.extend_from_slice(args);
        let mut v = json(&a);
        assert_eq!(v["method"], "exact");
        assert_eq!(v["n_unstable"], n);
        assert_eq!(v["n_spurious"], 0);
        assert!(v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .all(|e| e["source"] == "exact" && e["galerkin_re"].is_null()));
        let mut b = a.clone();
        let i = b.iter().position(|x| *x == "--modes").unwrap();
        b[i + 1] = "64";
        let mut w = json(&b);
        // Only the reported N differs.
        v["modes"] = 0.into();
        w["modes"] = 0.into();
        assert_eq!(v, w, "{args:?}");
    }
    let o = bin()
        .args(["stability", "--method", "qr"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--method"), "{}", stderr(&o));
}

#[test]
fn a_root_on_the_tolerance_line_gives_no_verdict_and_says_why() {
    // A Hopf point of the exact diagram has a pair on the imaginary axis to
    // round-off: with --tolerance 0 the count cannot decide.
    let d = scratch("certified_uncertified");
    let spec = "name = \"one\"\n[lobes]\nomega0 = [20.549]\nw0 = { from = 10e3, to = 100e3 }\n[output]\npath = \"l.parquet\"\n";
    std::fs::write(d.join("l.toml"), spec).unwrap();
    let o = run_in(&d, &["lobes", "l.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = &batches(&d.join("l.parquet"))[0];
    assert_eq!(b.num_rows(), 1, "one Hopf point at 20.549 rad/s");
    let w0 = b
        .column_by_name("w0")
        .unwrap()
        .as_primitive::<Float64Type>()
        .value(0);
    let w0 = format!("{w0:?}");
    let v = json(&[
        "stability",
        "--w0",
        &w0,
        "--omega0",
        "20.549",
        "--tolerance",
        "0",
    ]);
    assert_eq!(v["status"], "uncertified", "{v}");
    assert!(v["stable"].is_null() && v["n_unstable"].is_null());
    assert_eq!(v["certified"], false);
    let m = v["message"].as_str().unwrap();
    assert!(m.contains("round-off"), "{m}");
    // With the default tolerance the same point is decided: unstable by a hair or
    // stable, never both.
    let v = json(&["stability", "--w0", &w0, "--omega0", "20.549"]);
    assert_eq!(v["status"], "converged", "{v}");
}

const LOW_SPEED: &str = r#"
name = "low"
[axes]
w0 = [30000]
omega0 = [0.5, 9.425]
modes = [4]
[stability]
[output]
path = "low.parquet"
"#;

#[test]
fn run_writes_the_exact_count_and_the_certificate() {
    let d = scratch("certified_run");
    std::fs::write(d.join("s.toml"), LOW_SPEED).unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = &batches(&d.join("low.parquet"))[0];
    let n = b
        .column_by_name("n_unstable")
        .unwrap()
        .as_primitive::<UInt32Type>();
    let x = b
        .column_by_name("n_unstable_exact")
        .unwrap()
        .as_primitive::<UInt32Type>();
    let c = b.column_by_name("certified").unwrap().as_boolean();
    let st = b.column_by_name("stable").unwrap().as_boolean();
    assert_eq!((n.value(0), n.value(1)), (16, 0));
    assert_eq!((x.value(0), x.value(1)), (16, 0));
    assert!(c.value(0) && c.value(1));
    assert!(!st.value(0) && st.value(1));
    assert_eq!(c.null_count(), 0);
}

const EXACT_MAP: &str = r#"
name = "exact-map"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 7 }
omega0 = { from = 0.2, to = 40.0, steps = 9, spacing = "log" }
modes = [8]
[stability]
method = "exact"
[output]
path = "out/exact.parquet"
row_group = 10
"#;

#[test]
fn exact_runs_are_identical_for_any_threads_and_shards() {
    let d = scratch("certified_exact_runs");
    std::fs::write(d.join("s.toml"), EXACT_MAP).unwrap();
    for (args, out) in [
        (vec!["--threads", "1"], "one.parquet"),
        (vec!["--threads", "2"], "two.parquet"),
    ] {
        let mut a = vec!["run", "s.toml", "-q", "-o", out];
        a.extend(args);
        let o = run_in(&d, &a);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for k in ["0/2", "1/2"] {
        let o = run_in(&d, &["run", "s.toml", "-q", "--shard", k]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = run_in(&d, &["merge", "out/exact", "-o", "merged.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let one = std::fs::read(d.join("one.parquet")).unwrap();
    assert_eq!(one, std::fs::read(d.join("two.parquet")).unwrap());
    let b = batches(&d.join("one.parquet"));
    let rows: usize = b.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 63);
    for b in &b {
        let c = b.column_by_name("certified").unwrap().as_boolean();
        assert!((0..b.num_rows()).all(|i| c.value(i)));
        let sp = b
            .column_by_name("n_spurious")
            .unwrap()
            .as_primitive::<UInt32Type>();
        assert!((0..b.num_rows()).all(|i| sp.value(i) == 0));
    }
    // The merged shards hold the same rows as the single run (the shard metadata
    // differs, the data does not).
    let m = batches(&d.join("merged.parquet"));
    assert_eq!(
        format!(
            "{:?}",
            m.iter().map(|b| b.columns().to_vec()).collect::<Vec<_>>()
        ),
        format!(
            "{:?}",
            b.iter().map(|b| b.columns().to_vec()).collect::<Vec<_>>()
        )
    );
}

#[test]
fn the_lobes_file_has_lobes_pieces_and_the_boundary() {
    let d = scratch("certified_lobes");
    let o = run_in(
        &d,
        &[
            "lobes",
            root().join("sweeps/nw2013-boundary.toml").to_str().unwrap(),
            "-q",
            "-o",
            "b.parquet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("lobes") && out.contains("on the stability boundary"),
        "{out}"
    );
    let bs = batches(&d.join("b.parquet"));
    let mut lobes = std::collections::BTreeSet::new();
    let (mut on, mut off, mut dh) = (0, 0, 0);
    for b in &bs {
        for c in [
            "omega0",
            "w0",
            "omega",
            "omega2",
            "kind",
            "direction",
            "residual",
            "iterations",
            "modes",
            "lobe",
            "lobe2",
            "piece",
            "on_boundary",
        ] {
            assert!(b.column_by_name(c).is_some(), "{c}");
        }
        let lobe = b
            .column_by_name("lobe")
            .unwrap()
            .as_primitive::<UInt32Type>();
        let ob = b.column_by_name("on_boundary").unwrap().as_boolean();
        let kind = b.column_by_name("kind").unwrap().as_string::<i32>();
        for i in 0..b.num_rows() {
            assert!(!lobe.is_null(i) && !ob.is_null(i));
            lobes.insert(lobe.value(i));
            if kind.value(i) == "double_hopf" {
                dh += 1;
            } else if ob.value(i) {
                on += 1;
            } else {
                off += 1;
            }
        }
    }
    assert!(
        lobes.len() >= 15 && dh >= 5 && on > 100 && off > on,
        "{} lobes, {on} on, {off} off, {dh} double Hopf",
        lobes.len()
    );
}
