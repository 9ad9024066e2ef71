//! End-to-end tests of `drillsweep compare`: equal files agree (exit 0), a changed
//! verdict or a number beyond tolerance fails the gate (exit 1) with a table, and files
//! that cannot be compared are bad input (exit 2).

use crate::common::*;
use std::path::Path;

const SPEC: &str = r#"
name = "gate"
[axes]
w0 = [20e3, 30e3]
omega0 = [4.0, 9.425, 31.416]
modes = [8]
[stability]
[simulation]
horizon = 2.0
[output]
path = "a.parquet"
"#;

fn run(d: &Path, spec: &str, out: &str, extra: &[&str]) {
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let mut args = vec!["run", "s.toml", "-q", "-o", out];
    args.extend(extra);
    let o = run_in(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn compare_passes_equal_runs_and_fails_changed_ones() {
    let d = scratch("compare-gate");
    run(&d, SPEC, "a.parquet", &[]);
    run(&d, SPEC, "b.parquet", &["--threads", "1"]);
    let o = run_in(&d, &["compare", "a.parquet", "b.parquet"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("they agree"), "{}", stdout(&o));

    // Less axial damping moves every number and flips verdicts.
    run(&d, SPEC, "c.parquet", &["--set", "xi=0.005"]);
    let o = run_in(&d, &["compare", "a.parquet", "c.parquet", "--json"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let changed: Vec<&str> = v["changes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["column"].as_str().unwrap())
        .collect();
    assert!(changed.contains(&"spectral_abscissa"), "{changed:?}");
    assert!(!changed.contains(&"w0"), "{changed:?}");
    let sa = v["changes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["column"] == "spectral_abscissa")
        .unwrap();
    assert_eq!(sa["kind"], "number");
    assert!(sa["worst_row"].as_str().unwrap().starts_with("point_id "));
    assert_ne!(sa["a"], sa["b"]);
    // The table names the column, the count and both values.
    let o = run_in(&d, &["compare", "a.parquet", "c.parquet"]);
    assert_eq!(o.status.code(), Some(1));
    let t = stdout(&o);
    assert!(
        t.contains("spectral_abscissa") && t.contains("changed"),
        "{t}"
    );
    assert!(stderr(&o).contains("differ"), "{}", stderr(&o));
    // A tolerance wide enough for every number still sees the verdicts.
    let o = run_in(
        &d,
        &[
            "compare",
            "a.parquet",
            "c.parquet",
            "--rtol",
            "1e9",
            "--json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for c in v["changes"].as_array().unwrap() {
        assert_eq!(c["kind"], "exact", "{c}");
    }
}

#[test]
fn compare_refuses_files_it_cannot_compare() {
    let d = scratch("compare-refuse");
    run(&d, SPEC, "a.parquet", &[]);
    let o = run_in(&d, &["compare", "a.parquet", "missing.parquet"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("missing.parquet"), "{}", stderr(&o));
    // Another grid: the same ids are other points.
    run(
        &d,
        &SPEC.replace("w0 = [20e3, 30e3]", "w0 = [20e3, 40e3]"),
        "g.parquet",
        &[],
    );
    let o = run_in(&d, &["compare", "a.parquet", "g.parquet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("different grids") && stderr(&o).contains("`w0`"),
        "{}",
        stderr(&o)
    );
    // Other columns: stability only.
    run(
        &d,
        &SPEC.replace("[simulation]\nhorizon = 2.0\n", ""),
        "s.parquet",
        &[],
    );
    let o = run_in(&d, &["compare", "a.parquet", "s.parquet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("only in A: [outcome"), "{}", stderr(&o));
    let o = run_in(&d, &["compare", "a.parquet", "a.parquet", "--rtol", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--rtol"), "{}", stderr(&o));
}

#[test]
fn compare_matches_lobes_files_in_row_order() {
    let d = scratch("compare-lobes");
    let spec = "name = \"l\"\n[lobes]\nomega0 = { from = 5.0, to = 20.0, steps = 4 }\nw0 = { from = 1e4, to = 1e5 }\n[output]\npath = \"l.parquet\"\n";
    std::fs::write(d.join("l.toml"), spec).unwrap();
    for out in ["l1.parquet", "l2.parquet"] {
        let o = run_in(&d, &["lobes", "l.toml", "-q", "-o", out]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = run_in(&d, &["compare", "l1.parquet", "l2.parquet"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("row order"), "{}", stdout(&o));
}
