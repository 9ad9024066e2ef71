//! `drillsweep plot` of what is not a full (Omega0, W0) map: a 1-D sweep as a line chart,
//! a plane picked with `--x`, `--y` and `--where`, and a trajectory file.

use crate::common::*;
use crate::plot::{make, no_tmp_files, ok, png_size, svg};
use std::path::Path;

const LINE: &str = r#"
name = "line"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 7 }
omega0 = [6.0]
modes = [8]
[stability]
tolerance = 1e-9
[simulation]
horizon = 5.0
perturbation = { dv = 0.01 }
[output]
path = "line.parquet"
"#;

const CUBE: &str = r#"
name = "cube"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 4 }
omega0 = [4.0, 8.0, 12.0]
kappa = [0.02, 0.05]
modes = [8]
[stability]
tolerance = 1e-9
[output]
path = "cube.parquet"
"#;

/// The texts of an SVG chart (plotters writes each on the line after its tag).
fn texts(s: &str) -> Vec<String> {
    let lines: Vec<&str> = s.lines().collect();
    lines
        .windows(2)
        .filter(|w| w[0].trim_start().starts_with("<text"))
        .map(|w| {
            w[1].trim()
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&amp;", "&")
        })
        .collect()
}

fn fails(d: &Path, args: &[&str], needles: &[&str]) {
    let o = run_in(d, args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: one line: {e}");
    for n in needles {
        assert!(e.contains(n), "{args:?}: {e:?} lacks {n:?}");
    }
}

#[test]
fn one_axis_sweep_is_drawn_as_a_line_of_its_points() {
    let d = scratch("plot_line");
    make(&d, "line.toml", LINE, &["run"]);
    let out = ok(&d, &["plot", "line.parquet", "-o", "abscissa.svg"]);
    assert!(out.contains("Spectral abscissa: line"), "{out}");
    let t = texts(&svg(&d.join("abscissa.svg")));
    for want in [
        "W0, weight on bit (kN)",
        "7 points",
        "unstable (> 0)",
        "stable (<= 0)",
    ] {
        assert!(
            t.iter().any(|x| x == want),
            "abscissa.svg lacks {want:?}: {t:?}"
        );
    }
    // One dot per point, nothing drawn as map cells.
    let s = svg(&d.join("abscissa.svg"));
    let dots = s.matches("<circle").count();
    assert_eq!(dots, 7 + 2 * 2, "7 points and 2 outlined legend dots");

    let out = ok(
        &d,
        &["plot", "line.parquet", "--kind", "events", "-o", "ev.png"],
    );
    assert!(out.contains("First event: line"), "{out}");
    assert_eq!(png_size(&d.join("ev.png")), (900, 600));
    ok(
        &d,
        &["plot", "line.parquet", "--kind", "events", "-o", "ev.svg"],
    );
    let t = texts(&svg(&d.join("ev.svg")));
    assert!(t.iter().any(|x| x == "7 points"), "{t:?}");
    assert!(t
        .iter()
        .any(|x| x == "stick_first" || x == "bounce_first" || x == "none"));
    no_tmp_files(&d);
}

#[test]
fn any_swept_plane_is_picked_with_x_y_and_where() {
    let d = scratch("plot_where");
    make(&d, "cube.toml", CUBE, &["run"]);
    // A third swept axis must be fixed: the message names it and its values.
    fails(
        &d,
        &["plot", "cube.parquet", "-o", "c.svg"],
        &["--where", "kappa", "0.02, 0.05"],
    );
    assert!(!d.join("c.svg").exists());
    let out = ok(
        &d,
        &[
            "plot",
            "cube.parquet",
            "--where",
            "kappa=0.05",
            "-o",
            "c.svg",
        ],
    );
    assert!(out.contains("kappa = 0.05"), "{out}");
    // (kappa, W0) at Omega0 = 8: a map with kappa across.
    let out = ok(
        &d,
        &[
            "plot",
            "cube.parquet",
            "--x",
            "kappa",
            "--where",
            "omega0=8",
            "-o",
            "kw.svg",
        ],
    );
    assert!(out.contains("Stability map: cube"), "{out}");
    let t = texts(&svg(&d.join("kw.svg")));
    assert!(t.iter().any(|x| x.starts_with("kappa")), "{t:?}");
    // Fixing the default y axis too leaves a line along kappa.
    let out = ok(
        &d,
        &[
            "plot",
            "cube.parquet",
            "--x",
            "kappa",
            "--where",
            "omega0=8",
            "--where",
            "w0=40000",
            "-o",
            "k.svg",
        ],
    );
    assert!(out.contains("Spectral abscissa: cube"), "{out}");
    assert!(out.contains("omega0 = 8, w0 = 40000"), "{out}");
    let t = texts(&svg(&d.join("k.svg")));
    assert!(t.iter().any(|x| x == "2 points"), "{t:?}");
    // A value the file does not hold, an axis fixed twice over, a name that is no column.
    fails(
        &d,
        &[
            "plot",
            "cube.parquet",
            "--where",
            "kappa=0.03",
            "-o",
            "x.svg",
        ],
        &["--where", "kappa=0.03", "0.02, 0.05 only"],
    );
    fails(
        &d,
        &[
            "plot",
            "cube.parquet",
            "--where",
            "kappa=0.02",
            "--where",
            "w0=40000",
            "--y",
            "w0",
            "-o",
            "x.svg",
        ],
        &["--where", "w0=40000", "axis of the chart"],
    );
    fails(
        &d,
        &["plot", "cube.parquet", "--x", "sigma", "-o", "x.svg"],
        &["--x", "sigma", "not a parameter column", "kappa"],
    );
    fails(
        &d,
        &["plot", "cube.parquet", "--where", "kappa", "-o", "x.svg"],
        &["--where", "NAME=VALUE"],
    );
    assert!(!d.join("x.svg").exists());
    no_tmp_files(&d);
}

#[test]
fn trajectory_file_is_charted_with_its_phases_and_events() {
    let d = scratch("plot_trajectory");
    let o = run_in(
        &d,
        &[
            "simulate",
            "--w0",
            "50000",
            "--omega0",
            "4",
            "--modes",
            "8",
            "--dv",
            "0.01",
            "--horizon",
            "3",
            "--trajectory",
            "t.parquet",
            "--sample-dt",
            "1e-3",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = ok(&d, &["plot", "t.parquet"]);
    assert!(out.contains("trajectory chart"), "{out}");
    assert!(
        out.contains("Trajectory: W0 50 kN, Omega0 4 rad/s, N = 8, bounce_first"),
        "{out}"
    );
    let t = texts(&svg(&d.join("t.svg")));
    for want in [
        "bit speed Omega0 + w (rad/s)",
        "axial velocity V0 + v (m/s)",
        "chip per blade (mm)",
        "t (s)",
        "interrupted (bounce)",
        "stick",
        "3001 samples",
    ] {
        assert!(t.iter().any(|x| x == want), "t.svg lacks {want:?}: {t:?}");
    }
    // The run goes on through stick-slip to its horizon: every kind of event is marked
    // with its count.
    for kind in ["bounce (", "recontact (", "stick (", "slip ("] {
        assert!(
            t.iter().any(|x| x.starts_with(kind)),
            "t.svg lacks {kind:?}: {t:?}"
        );
    }
    // A trajectory has no map: the map options are refused, naming the option.
    fails(
        &d,
        &["plot", "t.parquet", "--kind", "stability", "-o", "x.svg"],
        &["--kind", "stability"],
    );
    assert!(!d.join("x.svg").exists());
}

#[test]
fn an_input_file_that_is_not_there_is_bad_input() {
    let d = scratch("plot_missing");
    fails(
        &d,
        &["plot", "nope.parquet"],
        &["nope.parquet", "No such file"],
    );
    fails(
        &d,
        &["compare", "nope.parquet", "nope2.parquet"],
        &["nope.parquet", "No such file"],
    );
    fails(&d, &["run", "nope.toml"], &["nope.toml", "No such file"]);
    fails(&d, &["run", "."], &["Is a directory"]);
}

const LONG_RUNS: &str = r#"
name = "long"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 5 }
omega0 = [2.0, 6.0, 15.0, 30.0]
modes = [8]
[stability]
tolerance = 1e-9
[simulation]
horizon = 10.0
perturbation = { dv = 0.01 }
[output]
path = "long.parquet"
"#;

#[test]
fn regime_and_severity_maps_of_runs_through_stick_slip() {
    let d = scratch("plot_regimes");
    make(&d, "long.toml", LONG_RUNS, &["run"]);
    let out = ok(
        &d,
        &["plot", "long.parquet", "--kind", "regimes", "-o", "r.svg"],
    );
    assert!(
        out.contains("regime map") && out.contains("Regime: long"),
        "{out}"
    );
    let t = texts(&svg(&d.join("r.svg")));
    assert!(t.iter().any(|x| x == "regime"), "{t:?}");
    assert!(t.iter().any(|x| x == "20 grid points"), "{t:?}");
    // Stick-slip with bounce at 2 rad/s, the stability boundary of the file on top.
    assert!(
        t.iter().any(|x| x.starts_with("stick_slip_and_bounce (")),
        "{t:?}"
    );
    assert!(t.iter().any(|x| x == "stability boundary (grid)"), "{t:?}");
    let out = ok(
        &d,
        &["plot", "long.parquet", "--kind", "severity", "-o", "s.png"],
    );
    assert!(out.contains("severity map"), "{out}");
    assert_eq!(png_size(&d.join("s.png")), (900, 600));
    ok(
        &d,
        &["plot", "long.parquet", "--kind", "severity", "-o", "s.svg"],
    );
    let t = texts(&svg(&d.join("s.svg")));
    assert!(t.iter().any(|x| x == "stick-slip severity"), "{t:?}");
    assert!(t.iter().any(|x| x.starts_with("0 to 0.01 (")), "{t:?}");
    // A first-event file has no regimes; a file without the columns is refused.
    let first = LONG_RUNS
        .replace(
            "perturbation = { dv = 0.01 }",
            "perturbation = { dv = 0.01 }\nuntil = \"first_stick\"",
        )
        .replace("long.parquet", "first.parquet");
    make(&d, "first.toml", &first, &["run"]);
    fails(
        &d,
        &["plot", "first.parquet", "--kind", "regimes", "-o", "x.svg"],
        &["--kind", "regimes", "until = \"horizon\""],
    );
    assert!(!d.join("x.svg").exists());
    no_tmp_files(&d);
}
