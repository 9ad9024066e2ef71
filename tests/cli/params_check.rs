//! End-to-end tests of `drillsweep params` (the parameter table) and `drillsweep check`
//! (a spec's validation and plan, with nothing computed or written).

use crate::common::*;

#[test]
fn params_lists_every_parameter_with_default_unit_and_rule() {
    let d = scratch("params");
    let o = run_in(&d, &["params", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rows = v.as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "ka", "mass", "kt", "inertia", "a", "l", "eps", "sigma", "mu", "zeta", "xi", "kappa",
            "blades", "gamma", "w0", "omega0", "modes"
        ]
    );
    let row = |n: &str| rows.iter().find(|r| r["name"] == n).unwrap();
    assert_eq!(row("xi")["default"], 0.02);
    assert_eq!(row("w0")["unit"], "N");
    assert_eq!(row("omega0")["unit"], "rad/s");
    assert_eq!(row("gamma")["rule"], "finite and > 1");
    assert!(row("w0")["rule"].as_str().unwrap().contains("7000 N"));
    assert!(row("modes")["set_by"]
        .as_str()
        .unwrap()
        .contains("not --set"));
    let t = run_in(&d, &["params"]);
    assert!(t.status.success());
    let text = stdout(&t);
    assert_eq!(text.lines().count(), 18, "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("kappa") && l.contains("0.03")),
        "{text}"
    );
}

const SPEC: &str = r#"
name = "plan"
[model]
xi = 0.02
[axes]
w0 = { from = 10e3, to = 100e3, steps = 10 }
omega0 = [4.0, 9.425, 31.4]
modes = [8, 16]
[stability]
[simulation]
horizon = 10.0
max_steps = 50000
[frontier]
tolerance = 100.0
[output]
path = "out/plan.parquet"
row_group = 7
"#;

#[test]
fn check_prints_the_plan_and_writes_nothing() {
    let d = scratch("check-plan");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    let o = run_in(&d, &["check", "s.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["points"], 60);
    assert_eq!(v["modes"], serde_json::json!([8, 16]));
    assert_eq!(v["axes"][0]["name"], "w0");
    assert_eq!(v["axes"][0]["values"], 10);
    assert_eq!(v["axes"][1]["max"], 31.4);
    assert_eq!(v["simulation"]["max_steps"], 50000);
    assert_eq!(v["stability"]["method"], "galerkin");
    assert_eq!(v["output"], "out/plan.parquet");
    assert_eq!(v["chunks"], 9);
    let commands: Vec<&str> = v["commands"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["command"].as_str().unwrap())
        .collect();
    assert_eq!(commands, ["run", "frontier"]);
    let run = &v["commands"][0];
    assert_eq!(run["units"], 60);
    assert!(run["core_seconds"].as_f64().unwrap() > 0.0);
    // Nothing computed, nothing written.
    assert!(!d.join("out").exists());
    let t = run_in(&d, &["check", "s.toml"]);
    assert!(t.status.success());
    let text = stdout(&t);
    assert!(
        text.contains("60 points") && text.contains("estimated"),
        "{text}"
    );
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
}

#[test]
fn check_refuses_an_invalid_spec_with_exit_2() {
    let d = scratch("check-bad");
    std::fs::write(
        d.join("bad.toml"),
        SPEC.replace("max_steps = 50000", "max_steps = 0"),
    )
    .unwrap();
    let o = run_in(&d, &["check", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`simulation.max_steps` = 0"),
        "{}",
        stderr(&o)
    );
    // A [frontier] table needs a w0 axis of 2 values: check says so, as frontier does.
    std::fs::write(
        d.join("one.toml"),
        SPEC.replace("w0 = { from = 10e3, to = 100e3, steps = 10 }", "w0 = [3e4]"),
    )
    .unwrap();
    let o = run_in(&d, &["check", "one.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("at least 2 values"), "{}", stderr(&o));
    let o = run_in(&d, &["check", "missing.toml"]);
    assert_ne!(o.status.code(), Some(0));
}

#[test]
fn check_serves_every_shipped_spec() {
    for spec in [
        "bounce-frontier",
        "bounce-vs-stick",
        "bounce-vs-stick-convergence",
        "ci-small",
        "convergence",
        "nw2013-boundary",
        "nw2013-lobes",
        "regimes",
    ] {
        let path = root().join(format!("sweeps/{spec}.toml"));
        let o = bin()
            .arg("check")
            .arg(&path)
            .arg("--json")
            .output()
            .unwrap();
        assert!(o.status.success(), "{spec}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert!(!v["commands"].as_array().unwrap().is_empty(), "{spec}");
    }
}
