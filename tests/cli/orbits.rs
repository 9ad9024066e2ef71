//! `drillsweep orbits` end to end: the branches of a small `[orbits]` spec with their
//! special points and bistable ranges, the file's columns, the bifurcation diagram and
//! the bistable overlay on a stability map, the criticality columns of `lobes`, and bad
//! `[orbits]` settings refused with the key, the value and the rule before any work.

use crate::common::*;
use crate::plot::png_size;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt32Type};
use arrow_array::{Array, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;

const ORBITS: &str = r#"
name = "orbits-e2e"
[model]
xi = 0.02
[orbits]
omega0 = [12.0, 20.0]     # rad/s
w0 = { from = 40e3, to = 80e3 }
modes = 8
stop_after = "fold_and_touch"
[output]
path = "orbits.parquet"
"#;

const LOBES: &str = r#"
name = "orbits-e2e-lobes"
[model]
xi = 0.02
[lobes]
omega0 = { from = 8.0, to = 30.0, steps = 12 }
w0 = { from = 10e3, to = 100e3 }
modes = 8
[output]
path = "lobes.parquet"
"#;

const MAP: &str = r#"
name = "orbits-e2e-map"
[model]
xi = 0.02
[axes]
w0 = { from = 30e3, to = 70e3, steps = 9 }
omega0 = { from = 8.0, to = 30.0, steps = 8 }
modes = [8]
[stability]
[output]
path = "map.parquet"
"#;

fn batch(path: &Path) -> RecordBatch {
    let f = std::fs::File::open(path).unwrap();
    let mut all: Vec<RecordBatch> = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(all.len(), 1);
    all.remove(0)
}

fn f64s(b: &RecordBatch, c: &str) -> Vec<Option<f64>> {
    let a = b[c].as_primitive::<Float64Type>();
    (0..a.len())
        .map(|i| a.is_valid(i).then(|| a.value(i)))
        .collect()
}

fn strs(b: &RecordBatch, c: &str) -> Vec<Option<String>> {
    let a = b[c].as_string::<i32>();
    (0..a.len())
        .map(|i| a.is_valid(i).then(|| a.value(i).to_string()))
        .collect()
}

fn write(d: &Path, name: &str, text: &str) {
    std::fs::write(d.join(name), text).unwrap();
}

fn run_ok(d: &Path, args: &[&str]) -> String {
    let o = run_in(d, args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

#[test]
fn orbits_writes_each_branch_from_hopf_through_its_fold_and_stick_touch_into_stick_slip() {
    let d = scratch("orbits-branches");
    write(&d, "o.toml", ORBITS);
    let plan = run_ok(&d, &["check", "o.toml"]);
    assert!(
        plan.contains(
            "orbits    2 Omega0 values, W0 window 40000..80000 N, N = 8, Hopf points: boundary, at most 500 rows per branch, through grazing and stick, stop after: fold_and_touch"
        ),
        "{plan}"
    );
    assert!(plan.contains("orbits    estimated"), "{plan}");
    let out = run_ok(&d, &["orbits", "o.toml", "-q"]);
    assert!(out.contains("orbits on 2 branches at N = 8"), "{out}");
    assert!(
        out.contains("Omega0 12 rad/s, Hopf W0* 57627.4 N: stick touch first"),
        "{out}"
    );
    // Both ends of the range are the Galerkin ODE's, and say so; the exact Hopf point
    // is named apart.
    let line = out
        .lines()
        .find(|l| l.contains("bistable at Omega0 12 rad/s: W0 5712"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.contains(" N at N = 8 (fold - Hopf of the Galerkin ODE; exact Hopf 57627.4 N)"),
        "{line}"
    );
    let hopf: f64 = line
        .split(" - ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(
        hopf != 57627.4 && (hopf - 57627.4).abs() < 500.0,
        "the range ends at the Galerkin Hopf point, not the exact one: {line}"
    );
    let b = batch(&d.join("orbits.parquet"));
    for c in [
        "omega0",
        "w0",
        "period",
        "amp_x",
        "amp_w",
        "min_chip",
        "min_speed",
        "floquet_max",
        "stable",
        "n_unstable",
        "special",
        "phases",
        "residual",
        "trivial_error",
        "branch",
        "point",
        "modes",
        "hopf_w0",
        "hopf_omega",
        "hopf_kind",
        "criticality",
        "l1_w",
        "k_w",
        "end",
        "newton_iterations",
        "steps",
        "hopf_on_boundary",
        "stick_fraction",
        "interrupted_fraction",
    ] {
        assert!(b.column_by_name(c).is_some(), "column {c}");
    }
    let special = strs(&b, "special");
    let branch = b["branch"].as_primitive::<UInt32Type>();
    let (res, triv) = (f64s(&b, "residual"), f64s(&b, "trivial_error"));
    for br in 0..2u32 {
        let rows: Vec<usize> = (0..b.num_rows())
            .filter(|&i| branch.value(i) == br)
            .collect();
        let kinds: Vec<&str> = rows
            .iter()
            .map(|&i| special[i].as_deref().unwrap())
            .collect();
        assert_eq!(kinds[0], "hopf");
        // The stop rule: the orbit after the touch, which sticks once per period.
        assert_eq!(kinds[kinds.len() - 2..], ["stick_touch", "none"]);
        let (phases, stick) = (strs(&b, "phases"), f64s(&b, "stick_fraction"));
        let last = *rows.last().unwrap();
        assert_eq!(phases[last].as_deref(), Some("cutting,stick"));
        assert!(stick[last].unwrap() > 0.0);
        assert!(rows[..rows.len() - 1]
            .iter()
            .all(|&i| phases[i].as_deref() == Some("cutting") && stick[i] == Some(0.0)));
        assert_eq!(
            kinds.iter().filter(|k| **k == "fold").count(),
            1,
            "{kinds:?}"
        );
        for &i in &rows {
            assert!(
                res[i].unwrap() < 1e-10 && triv[i].unwrap() < 1e-8,
                "row {i}"
            );
        }
        let ends = strs(&b, "end");
        assert!(rows.iter().all(|&i| ends[i].as_deref() == Some("stopped")));
    }
    assert!(strs(&b, "criticality")
        .iter()
        .all(|c| c.as_deref() == Some("subcritical")));
    // Near each Hopf point the amplitude follows the branch's own k_w (within 2 % up to
    // 20 N from it), at both Omega0.
    let (w0, amp, k_w) = (f64s(&b, "w0"), f64s(&b, "amp_w"), f64s(&b, "k_w"));
    for br in 0..2u32 {
        let rows: Vec<usize> = (0..b.num_rows())
            .filter(|&i| branch.value(i) == br)
            .collect();
        let w_hopf = w0[rows[0]].unwrap();
        let near: Vec<usize> = rows[1..]
            .iter()
            .copied()
            .filter(|&i| (w0[i].unwrap() - w_hopf).abs() <= 20.0)
            .collect();
        assert!(
            near.len() >= 5,
            "branch {br}: {} orbits within 20 N",
            near.len()
        );
        for i in near {
            let (a, k) = (amp[i].unwrap(), k_w[i].unwrap());
            let ratio = a * a / (w0[i].unwrap() - w_hopf);
            assert!(
                (ratio - k).abs() <= 0.02 * k.abs(),
                "branch {br}: {ratio} vs {k}"
            );
        }
    }
    // Without going through the switches each branch ends at its touch, which is the
    // same orbit.
    write(
        &d,
        "smooth.toml",
        &ORBITS.replace("stop_after", "through_switches = false\nstop_after"),
    );
    run_ok(&d, &["orbits", "smooth.toml", "-q", "-o", "smooth.parquet"]);
    let sm = batch(&d.join("smooth.parquet"));
    let sm_special = strs(&sm, "special");
    assert_eq!(sm.num_rows(), b.num_rows() - 2);
    assert!(strs(&sm, "end")
        .iter()
        .all(|e| e.as_deref() == Some("stick_touch")));
    let touch_w0 = |b: &RecordBatch, s: &[Option<String>]| -> Vec<f64> {
        let w = f64s(b, "w0");
        (0..b.num_rows())
            .filter(|&i| s[i].as_deref() == Some("stick_touch"))
            .map(|i| w[i].unwrap())
            .collect()
    };
    assert_eq!(touch_w0(&sm, &sm_special), touch_w0(&b, &special));
    // Two threads and one write the same rows.
    let again = run_ok(
        &d,
        &[
            "orbits",
            "o.toml",
            "-q",
            "--threads",
            "1",
            "-o",
            "one.parquet",
        ],
    );
    assert!(again.contains("one.parquet"));
    assert_eq!(batch(&d.join("one.parquet")), b);
}

#[test]
fn bifurcation_diagram_and_bistable_overlay_are_drawn() {
    let d = scratch("orbits-plot");
    write(&d, "o.toml", ORBITS);
    write(&d, "map.toml", MAP);
    write(&d, "lobes.toml", LOBES);
    run_ok(&d, &["orbits", "o.toml", "-q"]);
    run_ok(&d, &["run", "map.toml", "-q"]);
    run_ok(&d, &["lobes", "lobes.toml", "-q"]);

    let out = run_ok(&d, &["plot", "orbits.parquet"]);
    assert!(
        out.contains("bifurcation diagram (picked from the columns)"),
        "{out}"
    );
    let svg = std::fs::read_to_string(d.join("orbits.svg")).unwrap();
    for text in [
        "Periodic orbits: amp_w against W0",
        "W0, weight on bit (kN)",
        "stable orbits",
        "unstable orbits",
        "Hopf point",
        "fold",
        "stick touch",
        "Omega0 = 12 rad/s",
    ] {
        assert!(svg.contains(text), "{text} missing");
    }
    run_ok(
        &d,
        &[
            "plot",
            "orbits.parquet",
            "--y",
            "period",
            "-o",
            "period.png",
        ],
    );
    assert!(png_size(&d.join("period.png")) == (900, 600));

    let out = run_ok(
        &d,
        &[
            "plot",
            "map.parquet",
            "--orbits",
            "orbits.parquet",
            "-o",
            "map.svg",
        ],
    );
    assert!(out.contains("stability map"), "{out}");
    let svg = std::fs::read_to_string(d.join("map.svg")).unwrap();
    assert!(svg.contains("bistable (2 Omega0)") && svg.contains("fold of cycles"));
    run_ok(
        &d,
        &[
            "plot",
            "lobes.parquet",
            "--orbits",
            "orbits.parquet",
            "-o",
            "lobes.svg",
        ],
    );
    assert!(std::fs::read_to_string(d.join("lobes.svg"))
        .unwrap()
        .contains("bistable"));

    for (args, needle) in [
        (
            vec!["plot", "orbits.parquet", "--y", "speed"],
            "--y \"speed\": must be one of amp_w",
        ),
        (
            vec!["plot", "orbits.parquet", "--x", "omega0"],
            "--x \"omega0\"",
        ),
        (
            vec![
                "plot",
                "orbits.parquet",
                "--orbits",
                "orbits.parquet",
                "-o",
                "x.svg",
            ],
            "--orbits \"orbits.parquet\": is for the stability map",
        ),
        (
            vec![
                "plot",
                "map.parquet",
                "--orbits",
                "map.parquet",
                "-o",
                "x.svg",
            ],
            "is not a `drillsweep orbits` file",
        ),
    ] {
        let o = run_in(&d, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(needle), "{args:?}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    }
    assert!(!d.join("x.svg").exists());
}

#[test]
fn lobes_rows_carry_the_criticality_of_each_hopf_point() {
    let d = scratch("orbits-lobes-criticality");
    write(&d, "lobes.toml", LOBES);
    let out = run_ok(&d, &["lobes", "lobes.toml", "-q"]);
    assert!(out.contains("subcritical"), "{out}");
    let b = batch(&d.join("lobes.parquet"));
    let (status, crit) = (strs(&b, "criticality_status"), strs(&b, "criticality"));
    let (kind, l1, k_w) = (strs(&b, "kind"), f64s(&b, "l1"), f64s(&b, "k_w"));
    let on = b["on_boundary"].as_boolean();
    let mut torsional_boundary = 0;
    for i in 0..b.num_rows() {
        match kind[i].as_deref() {
            Some("double_hopf") => assert!(status[i].is_none() && crit[i].is_none()),
            _ if status[i].as_deref() == Some("converged") => {
                assert!(l1[i].unwrap().is_finite() && k_w[i].unwrap().is_finite());
                let sign = if l1[i].unwrap() > 0.0 {
                    "subcritical"
                } else {
                    "supercritical"
                };
                assert_eq!(crit[i].as_deref(), Some(sign));
            }
            _ => assert!(l1[i].is_none() && crit[i].is_none() && k_w[i].is_none()),
        }
        if kind[i].as_deref() == Some("torsional")
            && on.is_valid(i)
            && on.value(i)
            && f64s(&b, "omega0")[i].unwrap() >= 12.0
        {
            torsional_boundary += 1;
            assert_eq!(crit[i].as_deref(), Some("subcritical"), "row {i}");
        }
    }
    assert!(torsional_boundary > 5);

    // `criticality = "boundary"` keeps the boundary's rows and skips the others;
    // "none" skips all; anything else is refused.
    for (scope, keep_off_boundary, keep_on) in [("boundary", false, true), ("none", false, false)] {
        let spec = LOBES.replace(
            "modes = 8",
            &format!("modes = 8\ncriticality = \"{scope}\""),
        );
        write(&d, "scoped.toml", &spec);
        run_ok(&d, &["lobes", "scoped.toml", "-q", "-o", "scoped.parquet"]);
        let s = batch(&d.join("scoped.parquet"));
        let st = strs(&s, "criticality_status");
        let on = s["on_boundary"].as_boolean();
        let kinds = strs(&s, "kind");
        for i in 0..s.num_rows() {
            if kinds[i].as_deref() == Some("double_hopf") {
                continue;
            }
            let boundary = on.is_valid(i) && on.value(i);
            let keep = if boundary { keep_on } else { keep_off_boundary };
            assert_eq!(st[i].is_some(), keep, "{scope}: row {i}");
        }
    }
    write(
        &d,
        "bad.toml",
        &LOBES.replace("modes = 8", "modes = 8\ncriticality = \"most\""),
    );
    let o = run_in(&d, &["lobes", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`lobes.criticality` = \"most\": use \"all\""),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_orbits_settings_are_refused_before_any_work() {
    let d = scratch("orbits-bad");
    for (edit, needle) in [
        (
            ("modes = 8", "modes = 8\nparameter = \"blades\""),
            "`orbits.parameter` = \"blades\": the parameter continued must be a continuous model parameter (parameter `blades` is a whole number",
        ),
        (
            ("modes = 8", "modes = 8\nparameter = \"kappa\""),
            "`orbits.w0` = { from = 40000, to = 80000 } is the window of a branch in w0; a branch in `kappa` has its window in `orbits.window`",
        ),
        (
            ("modes = 8", "modes = 8\nwindow = { from = 1, to = 2 }"),
            "`orbits.window` = { from = 1, to = 2 } is the window of a parameter other than w0",
        ),
        (
            ("modes = 8", "modes = 8\nscan = 50"),
            "`orbits.scan` = 50 is for a branch in a parameter other than w0",
        ),
        (
            ("modes = 8", "modes = 8\nmax_step = -1.0"),
            "`orbits.max_step` = -1 must be finite and > 0",
        ),
        (
            ("modes = 8", "modes = 8\nhopf = \"some\""),
            "`orbits.hopf` = \"some\": use \"boundary\"",
        ),
        (
            ("modes = 8", "modes = 8\nstart_amplitude = 0.9"),
            "`orbits.start_amplitude` = 0.9 must be in (0, 0.5)",
        ),
        (
            ("omega0 = [12.0, 20.0]", "omega0 = [12.0, -2.0]"),
            "`orbits.omega0` value -2 must be finite and > 0",
        ),
        (
            (
                "w0 = { from = 40e3, to = 80e3 }",
                "w0 = { from = 80e3, to = 40e3 }",
            ),
            "`orbits.w0`",
        ),
        (
            ("modes = 8", "modes = 8\nsteps = 4"),
            "unknown field `steps`",
        ),
        (
            ("stop_after = \"fold_and_touch\"", "stop_after = \"fold\""),
            "`orbits.stop_after` = \"fold\": use \"none\"",
        ),
    ] {
        write(&d, "bad.toml", &ORBITS.replace(edit.0, edit.1));
        let o = run_in(&d, &["orbits", "bad.toml", "-q"]);
        assert_eq!(o.status.code(), Some(2), "{edit:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{edit:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("bad.toml"), "{}", stderr(&o));
        assert!(!d.join("orbits.parquet").exists());
    }
    // Off the boundary (`hopf = "all"` at 8 rad/s, where two more roots are unstable)
    // a subcritical branch with a fold bounds no bistable range.
    let off = ORBITS
        .replace("omega0 = [12.0, 20.0]", "omega0 = [8.0]")
        .replace("modes = 8", "modes = 8\nhopf = \"all\"");
    write(&d, "off.toml", &off);
    let out = run_ok(&d, &["orbits", "off.toml", "-q", "-o", "off.parquet"]);
    assert!(
        out.contains("1 branches") && !out.contains("bistable"),
        "{out}"
    );
    let b = batch(&d.join("off.parquet"));
    let on = b["hopf_on_boundary"].as_boolean();
    assert!((0..b.num_rows()).all(|i| on.is_valid(i) && !on.value(i)));
    assert!(strs(&b, "special")
        .iter()
        .any(|s| s.as_deref() == Some("fold")));
    run_ok(&d, &["plot", "off.parquet", "-o", "off.svg"]);
    write(&d, "lobes.toml", LOBES);
    let o = run_in(&d, &["orbits", "lobes.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no [orbits] table"), "{}", stderr(&o));
}

const KT: &str = r#"
name = "orbits-e2e-kt"
[model]
w0 = 50e3
[orbits]
omega0 = [12.0]
parameter = "kt"
window = { from = 300.0, to = 1500.0 }
modes = 8
stop_after = "fold_and_touch"
[output]
path = "kt.parquet"
"#;

/// A branch in `kt`: the rows carry the parameter and its value at the W0 of
/// `[model]`; its Hopf point is where the certified verdict changes and lies on the
/// closed-form lobe of that `kt` (`lobes --set kt=...`), and the file draws as a
/// diagram against kt.
#[test]
fn a_branch_in_kt_starts_where_the_certified_verdict_changes_and_on_the_lobes_of_that_kt() {
    let d = scratch("orbits-kt");
    write(&d, "kt.toml", KT);
    let plan = run_ok(&d, &["check", "kt.toml"]);
    assert!(
        plan.contains("kt window 300..1500 N m/rad at W0 = 50000 N"),
        "{plan}"
    );
    let out = run_ok(&d, &["orbits", "kt.toml", "-q"]);
    assert!(
        out.contains("Omega0 12 rad/s, W0 50000 N, Hopf kt* 634.429 N m/rad"),
        "{out}"
    );
    assert!(
        out.contains("bistable at Omega0 12 rad/s, W0 50000 N: kt "),
        "{out}"
    );
    let b = batch(&d.join("kt.parquet"));
    assert!(strs(&b, "parameter")
        .iter()
        .all(|p| p.as_deref() == Some("kt")));
    assert!(f64s(&b, "w0").iter().all(|w| *w == Some(50e3)));
    let (value, special) = (f64s(&b, "value"), strs(&b, "special"));
    let kt = f64s(&b, "hopf_value")[0].unwrap();
    assert_eq!(special[0].as_deref(), Some("hopf"));
    // The Galerkin Hopf point (N = 8) is within the truncation error of the exact one.
    assert!(
        (value[0].unwrap() - kt).abs() <= 1e-4 * kt,
        "{:?} vs {kt}",
        value[0]
    );
    assert!(special.iter().any(|s| s.as_deref() == Some("fold")));
    // The certified verdict changes across kt*: stiffer is stable.
    for (factor, stable) in [(1.0 - 1e-4, false), (1.0 + 1e-4, true)] {
        let set = format!("kt={:.17e}", kt * factor);
        let json = run_ok(
            &d,
            &[
                "stability",
                "--w0",
                "50000",
                "--omega0",
                "12",
                "--set",
                &set,
                "--json",
            ],
        );
        assert!(
            json.contains(&format!("\"stable\":{stable}")),
            "{factor}: {json}"
        );
        assert!(json.contains("\"certified\":true"), "{json}");
    }
    // The closed-form lobes of that kt pass through (12 rad/s, 50 kN).
    write(
        &d,
        "lobes.toml",
        "name = \"kt-lobes\"\n[lobes]\nomega0 = [12.0]\nw0 = { from = 20e3, to = 120e3 }\ncriticality = \"none\"\n[output]\npath = \"kt-lobes.parquet\"\n",
    );
    let set = format!("kt={kt:.17e}");
    run_ok(
        &d,
        &[
            "lobes",
            "lobes.toml",
            "-q",
            "--set",
            &set,
            "-o",
            "kt-lobes.parquet",
        ],
    );
    let l = batch(&d.join("kt-lobes.parquet"));
    let (om, w0) = (f64s(&l, "omega0"), f64s(&l, "w0"));
    let hit = (0..l.num_rows())
        .any(|i| om[i] == Some(12.0) && (w0[i].unwrap() - 50e3).abs() <= 1e-9 * 50e3);
    assert!(hit, "{w0:?}");
    let png = run_ok(&d, &["plot", "kt.parquet", "-o", "kt.png"]);
    assert!(png.contains("amp_w against kt"), "{png}");
    run_ok(&d, &["plot", "kt.parquet", "--x", "kt", "-o", "kt2.png"]);
    let o = run_in(&d, &["plot", "kt.parquet", "--x", "w0", "-o", "kt3.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("has its continued parameter (`kt`) on its x axis"),
        "{}",
        stderr(&o)
    );
    let o = run_in(
        &d,
        &[
            "plot",
            "kt-lobes.parquet",
            "--orbits",
            "kt.parquet",
            "-o",
            "x.png",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a parameter other than W0"),
        "{}",
        stderr(&o)
    );
}

/// A branch in Omega0 takes no Omega0 list; its Hopf points lie on the closed-form
/// lobes through the W0 of `[model]` (`lobes` at that Omega0 has a Hopf point there).
#[test]
fn a_branch_in_omega0_starts_on_the_closed_form_lobes_through_the_model_w0() {
    let d = scratch("orbits-omega0");
    let spec = KT
        .replace("omega0 = [12.0]\n", "")
        .replace("parameter = \"kt\"", "parameter = \"omega0\"")
        .replace(
            "window = { from = 300.0, to = 1500.0 }",
            "window = { from = 8.0, to = 20.0 }",
        )
        .replace("kt.parquet", "om.parquet");
    write(&d, "om.toml", &spec);
    let plan = run_ok(&d, &["check", "om.toml"]);
    assert!(
        plan.contains("orbits    omega0 window 8..20 rad/s at W0 = 50000 N"),
        "{plan}"
    );
    let out = run_ok(&d, &["orbits", "om.toml", "-q"]);
    assert!(out.contains("  W0 50000 N, Hopf omega0* "), "{out}");
    let b = batch(&d.join("om.parquet"));
    let (value, om) = (f64s(&b, "value"), f64s(&b, "omega0"));
    assert!((0..b.num_rows()).all(|i| value[i] == om[i]));
    let mut hopf: Vec<f64> = f64s(&b, "hopf_value").into_iter().flatten().collect();
    hopf.dedup();
    assert!(!hopf.is_empty());
    for h in hopf {
        let lobes = format!(
            "name = \"om-lobes\"\n[lobes]\nomega0 = [{h:.17e}]\nw0 = {{ from = 20e3, to = 120e3 }}\ncriticality = \"none\"\n[output]\npath = \"om-lobes.parquet\"\n"
        );
        write(&d, "lobes.toml", &lobes);
        run_ok(&d, &["lobes", "lobes.toml", "-q", "--force"]);
        let l = batch(&d.join("om-lobes.parquet"));
        let w0 = f64s(&l, "w0");
        assert!(
            w0.iter().any(|w| (w.unwrap() - 50e3).abs() <= 1e-9 * 50e3),
            "{h}: {w0:?}"
        );
    }
}
