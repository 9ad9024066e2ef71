//! What every command does with `[axes]`: every value checked by its parameter's rule
//! before any work; `lobes` and `orbits` fix a one-value axis and refuse several
//! values by name; a grid with no valid point is refused, for `frontier` as for `run`.

use crate::common::*;

fn write(d: &std::path::Path, name: &str, text: &str) {
    std::fs::write(d.join(name), text).unwrap();
}

fn refused(o: &std::process::Output, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "{}{}", stdout(o), stderr(o));
    let e = stderr(o);
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e}");
    }
}

#[test]
fn every_axis_value_is_checked_by_its_parameters_rule_for_every_command() {
    let d = scratch("axes_rules");
    let spec = r#"
name = "l"
[axes]
kappa = [0.01, 0.1]
gamma = [0.5]
[lobes]
omega0 = [12.0]
w0 = { from = 10e3, to = 100e3 }
[stability]
"#;
    write(&d, "l.toml", spec);
    for cmd in ["check", "lobes", "run"] {
        let o = run_in(&d, &[cmd, "l.toml"]);
        refused(&o, &["`axes.gamma` value 0.5", "must be > 1"]);
    }
    // A range is checked at every value it makes, not only its ends.
    let spec = "name = \"b\"\n[axes]\nblades = { from = 2, to = 5, steps = 3 }\n[stability]\n";
    write(&d, "b.toml", spec);
    refused(
        &run_in(&d, &["check", "b.toml"]),
        &["`axes.blades` value 3.5", "whole number"],
    );
    assert!(!d.join("results").exists());
}

#[test]
fn lobes_and_orbits_fix_a_one_value_axis_and_refuse_several() {
    let d = scratch("axes_lobes_orbits");
    let orbits = |axes: &str| {
        format!(
            "name = \"k\"\n{axes}\n[orbits]\nomega0 = [12.0]\nw0 = {{ from = 10e3, to = 300e3 }}\nmax_points = 3\n"
        )
    };
    // kappa = 0.1 moves the Hopf point at 12 rad/s far above the default kappa's.
    write(&d, "axis.toml", &orbits("[axes]\nkappa = [0.1]"));
    write(&d, "model.toml", &orbits("[model]\nkappa = 0.1"));
    write(&d, "default.toml", &orbits(""));
    let hopf = |name: &str| {
        let o = run_in(
            &d,
            &["orbits", name, "-q", "-o", &format!("{name}.parquet")],
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let s = stdout(&o);
        let at = s.find("Hopf W0* ").expect("a branch") + "Hopf W0* ".len();
        s[at..].split(' ').next().unwrap().to_string()
    };
    let (axis, model, default) = (hopf("axis.toml"), hopf("model.toml"), hopf("default.toml"));
    assert_eq!(axis, model, "an axis of one value is that value");
    assert_ne!(axis, default, "kappa = 0.1 is not ignored");
    let w: f64 = axis.parse().unwrap();
    assert!(w > 90e3, "{w}");
    // Several values: refused by name.
    write(&d, "two.toml", &orbits("[axes]\nkappa = [0.05, 0.1]"));
    refused(
        &run_in(&d, &["orbits", "two.toml", "-q"]),
        &[
            "`axes.kappa` has 2 values",
            "`drillsweep orbits`",
            "--set kappa=VALUE",
        ],
    );
    let lobes = "name = \"l\"\n[axes]\nkappa = [0.01, 0.1]\n[lobes]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\n";
    write(&d, "lobes.toml", lobes);
    refused(
        &run_in(&d, &["lobes", "lobes.toml", "-q"]),
        &["`axes.kappa` has 2 values", "`drillsweep lobes`"],
    );
    // The grid of `run` is not theirs: said, not ignored silently.
    let both = "name = \"m\"\n[axes]\nw0 = [3e4, 4e4]\nomega0 = [9.0]\n[stability]\n[lobes]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\ncriticality = \"none\"\n";
    write(&d, "both.toml", both);
    let o = run_in(&d, &["lobes", "both.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("note: axes.w0, axes.omega0 are the grid of `drillsweep run`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_grid_without_a_valid_point_is_refused_before_any_work() {
    let d = scratch("axes_no_valid_point");
    // W0 below F_f = 7000 N at every point: a joint rule, only known per point.
    let spec = |cmd_tables: &str| {
        format!("name = \"f\"\n[axes]\nw0 = [3e3, 5e3]\nomega0 = [4.0]\n{cmd_tables}")
    };
    write(
        &d,
        "f.toml",
        &spec("[simulation]\nhorizon = 1.0\n[frontier]\ntolerance = 50\n"),
    );
    for cmd in ["frontier", "run", "check"] {
        let args: &[&str] = if cmd == "check" {
            &[cmd, "f.toml"]
        } else {
            &[cmd, "f.toml", "-q"]
        };
        let o = run_in(&d, args);
        refused(
            &o,
            &[
                "none of the 2 grid points has valid parameters",
                "point 0 (`axes.w0` = 3000, `axes.omega0` = 4)",
                "F_f",
            ],
        );
    }
    // Omega0 so large that no steady state can be computed.
    write(&d, "o.toml", "name = \"o\"\n[axes]\nw0 = [3e4, 4e4]\nomega0 = [1e300]\n[simulation]\nhorizon = 1.0\n[frontier]\ntolerance = 50\n");
    refused(
        &run_in(&d, &["frontier", "o.toml", "-q"]),
        &["none of the 2 grid points"],
    );
    assert!(!d.join("results").exists(), "nothing is written");
    // A frontier with valid points reports them as `run` does.
    write(
        &d,
        "ok.toml",
        &spec("[simulation]\nhorizon = 1.0\n[frontier]\ntolerance = 50\n")
            .replace("[3e3, 5e3]", "[5e3, 3e4, 4e4]"),
    );
    let o = run_in(&d, &["frontier", "ok.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("from 3 grid points (2 ok, 1 invalid_params, 0 failed)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn a_horizon_too_short_to_mean_anything_is_refused() {
    let d = scratch("axes_horizon");
    write(&d, "h.toml", "name = \"h\"\n[axes]\nw0 = [3e4, 4e4]\n[simulation]\nhorizon = 5e-324\n[frontier]\ntolerance = 50\n");
    refused(
        &run_in(&d, &["frontier", "h.toml"]),
        &["`simulation.horizon` = 4.94066e-324 must be in [1e-6, 1e5]"],
    );
    let o = run_in(&d, &["simulate", "--horizon", "1e308"]);
    refused(&o, &["--horizon \"1e308\": must be in [1e-6, 1e5]"]);
}

#[test]
fn plotting_an_empty_frontier_says_it_is_empty() {
    let d = scratch("axes_empty_frontier");
    // Every run has the same outcome: no bracket, no frontier point.
    write(&d, "e.toml", "name = \"e\"\n[axes]\nw0 = [3e4, 3.1e4]\nomega0 = [9.0, 9.5]\nmodes = [8]\n[simulation]\nhorizon = 0.5\n[frontier]\ntolerance = 50\n");
    let o = run_in(&d, &["frontier", "e.toml", "-q", "-o", "e.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("0 frontier points"), "{}", stdout(&o));
    let m = run_in(&d, &["run", "e.toml", "-q", "-o", "m.parquet"]);
    assert!(m.status.success(), "{}", stderr(&m));
    let o = run_in(
        &d,
        &[
            "plot",
            "m.parquet",
            "--frontier",
            "e.parquet",
            "-o",
            "c.svg",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("no column"), "{}", stderr(&o));
    let o = run_in(&d, &["plot", "e.parquet", "-o", "f.svg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stderr(&o).contains("no column"), "{}", stderr(&o));
    assert!(stderr(&o).contains("no rows"), "{}", stderr(&o));
}
