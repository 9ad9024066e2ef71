//! Bad input end-to-end: every command refuses it before any work, with exit status 2
//! and a message that names the field, the value and the rule (and no Rust type
//! names, Debug text or 300-digit numbers); files carry what their metadata says.

use crate::common::*;
use std::path::Path;

/// Writes `spec` as `name` in `d` and runs `args` there.
fn with_spec(d: &Path, name: &str, spec: &str, args: &[&str]) -> std::process::Output {
    std::fs::write(d.join(name), spec).unwrap();
    run_in(d, args)
}

/// Asserts exit status 2 and that stderr holds every needle; returns stderr.
fn refused(o: &std::process::Output, needles: &[&str]) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e}");
    }
    for internal in ["Some(", "Raw", "i64", "struct ", "panicked"] {
        assert!(!e.contains(internal), "{internal:?} in {e}");
    }
    e
}

const RUN: &str = "name = \"m\"\n[model]\nBAD\n[axes]\nw0 = [2e4, 3e4]\nomega0 = [4.0]\n[stability]\n[output]\npath = \"out.parquet\"\n";
const LOBES: &str = "name = \"m\"\n[model]\nBAD\n[lobes]\nomega0 = [2.0, 4.0]\nw0 = { from = 1e4, to = 1e5 }\n[output]\npath = \"out.parquet\"\n";
const FRONTIER: &str = "name = \"m\"\n[model]\nBAD\n[axes]\nw0 = [2e4, 3e4]\nomega0 = [4.0]\n[simulation]\nhorizon = 1.0\n[frontier]\ntolerance = 100.0\n[output]\npath = \"out.parquet\"\n";

#[test]
fn an_invalid_model_value_is_a_spec_error_for_every_command() {
    let d = scratch("model_values");
    for (bad, rule) in [
        ("sigma = nan", "`sigma` = NaN must be finite"),
        ("xi = -5", "`xi` = -5 must be > 0"),
        ("inertia = nan", "`inertia` = NaN must be finite"),
        ("kt = nan", "`kt` = NaN must be finite"),
    ] {
        let key = bad.split(' ').next().unwrap();
        for (cmd, spec) in [("run", RUN), ("lobes", LOBES), ("frontier", FRONTIER)] {
            let o = with_spec(
                &d,
                "s.toml",
                &spec.replace("BAD", bad),
                &[cmd, "s.toml", "-q"],
            );
            let e = refused(&o, &["line 3, column", &format!("`model.{key}`"), rule]);
            assert!(!d.join("out.parquet").exists(), "{cmd} {bad}: {e}");
        }
    }
}

#[test]
fn a_point_made_invalid_by_its_axis_values_is_still_a_row() {
    let d = scratch("axis_invalid_row");
    // w0 = 5000 N is below F_f = 7000 N at that point only.
    let spec = RUN
        .replace("BAD", "xi = 0.02")
        .replace("[2e4, 3e4]", "[5e3, 3e4]");
    let o = with_spec(&d, "s.toml", &spec, &["run", "s.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 invalid_params"), "{}", stdout(&o));
    // The same value fixed in [model] cannot give any valid point: a spec error.
    let spec = RUN
        .replace("BAD", "w0 = 5e3")
        .replace("w0 = [2e4, 3e4]\n", "");
    let o = with_spec(&d, "s.toml", &spec, &["run", "s.toml", "-q"]);
    refused(&o, &["line 3, column 6: `model.w0`", "F_f", "every point"]);
}

#[test]
fn a_parameter_given_twice_is_refused_naming_both() {
    let o = bin()
        .args(["stability", "--w0", "30000", "--set", "w0=40000"])
        .output()
        .unwrap();
    refused(&o, &["--w0 \"30000\"", "--set w0=40000"]);
    let d = scratch("model_and_axis");
    let spec = RUN.replace("BAD", "w0 = 3e4");
    let o = with_spec(&d, "s.toml", &spec, &["run", "s.toml", "-q"]);
    refused(&o, &["line 3", "`model.w0` and `axes.w0`"]);
}

#[test]
fn a_huge_grid_is_refused_before_any_axis_is_made() {
    let d = scratch("huge_grid");
    for (axes, count) in [
        (
            "w0 = { from = 10e3, to = 100e3, steps = 4294967296 }\n",
            "has 4294967296 points",
        ),
        (
            "w0 = { from = 10e3, to = 100e3, steps = 1000000000 }\n",
            "has 1000000000 points",
        ),
        (
            "w0 = { from = 10e3, to = 100e3, steps = 10000000000 }\nomega0 = { from = 1.0, to = 2.0, steps = 10000000000 }\n",
            "has 1e20 points",
        ),
    ] {
        let spec = format!("name = \"g\"\n[axes]\n{axes}[stability]\n");
        let o = with_spec(&d, "g.toml", &spec, &["run", "g.toml", "-q"]);
        refused(&o, &[count, "more than the limit of 100000000 points"]);
    }
}

#[test]
fn absurd_values_are_refused_by_their_derived_quantities() {
    for (flag, needles) in [
        ("--w0", ["derived quantity `d0` = 4.98", "w0 = 1e308"]),
        ("--omega0", ["derived quantity `", "omega0 = 1e308"]),
    ] {
        for cmd in ["stability", "simulate"] {
            let o = bin().args([cmd, flag, "1e308"]).output().unwrap();
            let e = refused(&o, &needles);
            assert!(e.len() < 600, "{e}");
            assert!(!e.contains("00000000000"), "{e}");
        }
    }
}

#[test]
fn missing_arguments_are_named_and_misspellings_get_a_suggestion() {
    for (args, needle) in [
        (&["lobes"][..], "not provided: <SPEC>"),
        (&["frontier"][..], "not provided: <SPEC>"),
        (&["merge"][..], "not provided: <DIR>"),
        (&["plot"][..], "not provided: <FILE>"),
        (&["slurm", "s.toml"][..], "not provided: --shards <N>"),
        (&["run", "--thread", "2"][..], "'--threads'"),
        (&["simulat"][..], "'simulate'"),
    ] {
        let o = bin().args(args).output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.starts_with("drillsweep: "), "{e}");
        assert!(e.contains(needle), "{args:?}: {needle:?} not in {e}");
    }
}

#[test]
fn a_spec_that_is_not_utf8_exits_2_with_its_position() {
    let d = scratch("not_utf8");
    std::fs::write(d.join("s.toml"), b"name = \"t\"\n# caf\xe9\n[stability]\n").unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q"]);
    refused(&o, &["s.toml: line 2, column 6", "not UTF-8", "byte 16"]);
}

#[test]
fn messages_use_the_users_words() {
    let d = scratch("messages");
    for (spec, needles) in [
        (
            "name = \"t\"\n[simulation]\nperturbation = 5\n",
            &["`simulation.perturbation`", "expected a table"][..],
        ),
        (
            "name = \"t\"\n[stability]\n[output]\nrow_group = 1.5\n",
            &["`output.row_group`", "expected a whole number"][..],
        ),
        (
            "name = \"t\"\n[lobes]\nomega0 = [1.0]\nw0 = { from = 100000.0 }\n",
            &["`lobes.w0` = { from = 100000, to = (missing) }"][..],
        ),
        (
            "name = \"t\"\n[axes]\nw0 = { from = 1e300, to = 2e300, steps = 1 }\n[stability]\n",
            &["(got 1e300 and 2e300)"][..],
        ),
    ] {
        let o = with_spec(&d, "s.toml", spec, &["run", "s.toml", "-q"]);
        refused(&o, needles);
    }
    let o = run_in(
        &root(),
        &["run", "sweeps/ci-small.toml", "--shard", "0/2/3", "-q"],
    );
    refused(&o, &["--shard \"0/2/3\"", "expected K/N"]);
}

#[test]
fn a_shard_or_thread_count_that_cannot_help_is_refused() {
    let d = scratch("shard_threads");
    let spec = root().join("sweeps/ci-small.toml");
    let spec = spec.to_str().unwrap();
    let o = run_in(
        &d,
        &["run", spec, "--shard", "0/25", "-o", "x.parquet", "-q"],
    );
    refused(&o, &["--shard \"0/25\"", "the grid's 24 points"]);
    let o = run_in(
        &d,
        &["run", spec, "--threads", "100000", "-o", "x.parquet", "-q"],
    );
    refused(&o, &["--threads \"100000\"", "must be at most"]);
    assert!(!d.join("x.parquet").exists());
}

#[test]
fn lobes_files_count_their_omega0_values_and_frontiers_are_in_omega0_order() {
    use arrow_array::cast::AsArray;
    use arrow_array::types::Float64Type;
    let d = scratch("files_metadata");
    let spec = LOBES.replace("BAD", "xi = 0.02").replace(
        "omega0 = [2.0, 4.0]",
        "omega0 = { from = 1.0, to = 40.0, steps = 7 }",
    );
    let o = with_spec(&d, "l.toml", &spec, &["lobes", "l.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = std::fs::File::open(d.join("out.parquet")).unwrap();
    let r = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let points = r.schema().metadata().get("drillsweep.points").cloned();
    assert_eq!(points.as_deref(), Some("7"));

    let spec = "name = \"f\"\n[axes]\nw0 = { from = 10e3, to = 100e3, steps = 6 }\nomega0 = [2.0, 6.0, 12.0]\nmodes = [8]\n[simulation]\nhorizon = 10.0\nperturbation = { dv = 0.01 }\n[frontier]\ntolerance = 500.0\n[output]\npath = \"f.parquet\"\n";
    let o = with_spec(&d, "f.toml", spec, &["frontier", "f.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = std::fs::File::open(d.join("f.parquet")).unwrap();
    let r = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let om: Vec<f64> = r
        .flat_map(|b| {
            let b = b.unwrap();
            let c = b
                .column_by_name("omega0")
                .unwrap()
                .as_primitive::<Float64Type>();
            c.values().to_vec()
        })
        .collect();
    assert!(om.windows(2).all(|w| w[0] <= w[1]), "{om:?}");
}

#[test]
fn json_outputs_carry_the_parquet_names_beside_their_own() {
    let o = bin()
        .args(["stability", "--modes", "8", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["stability_status"], v["status"]);
    assert_eq!(v["status"], "converged");
    let o = bin()
        .args([
            "simulate",
            "--modes",
            "8",
            "--dv",
            "0.01",
            "--horizon",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(v["steps"].as_u64().unwrap() > 0);
    assert_eq!(v["steps"], v["stats"]["accepted"]);
    assert_eq!(v["rejected_steps"], v["stats"]["rejected"]);
    assert_eq!(v["rhs_calls"], v["stats"]["rhs_calls"]);
    assert_eq!(
        v["n_events"].as_u64().unwrap() as usize,
        v["events"].as_array().unwrap().len()
    );
}

#[test]
fn where_a_run_stops_and_its_window_are_checked_in_flags_and_specs() {
    let d = scratch("until_window");
    let sim = ["simulate", "--w0", "30000", "--omega0", "4"];
    let flags: &[(&[&str], &[&str])] = &[
        (
            &["--until", "forever"],
            &["--until", "forever", "first_stick"],
        ),
        (&["--window", "0"], &["--window", "\"0\"", "(0, 1]"]),
        (&["--window", "1.5"], &["--window", "\"1.5\"", "(0, 1]"]),
    ];
    for (extra, needles) in flags {
        let mut args = sim.to_vec();
        args.extend_from_slice(extra);
        refused(&run_in(&d, &args), needles);
    }
    let spec = |line: &str| {
        format!("name = \"u\"\n[axes]\nw0 = [3e4]\nomega0 = [4.0]\n[simulation]\nhorizon = 1.0\n{line}\n[output]\npath = \"u.parquet\"\n")
    };
    let o = with_spec(&d, "u.toml", &spec("until = \"never\""), &["run", "u.toml"]);
    refused(
        &o,
        &[
            "u.toml",
            "line 7",
            "simulation.until",
            "\"never\"",
            "horizon",
        ],
    );
    let o = with_spec(&d, "w.toml", &spec("window = -1"), &["run", "w.toml"]);
    refused(
        &o,
        &["w.toml", "line 7", "simulation.window", "-1", "(0, 1]"],
    );
    assert!(!d.join("u.parquet").exists());
}
