//! Outputs of different kinds, or of a spec changed by `--set` or a rig, never
//! overwrite each other silently: each command has its own default path, and a file
//! another kind or study wrote is replaced only with `--force`.

use crate::common::*;

/// `sweeps/bounce-frontier.toml` on a grid small enough for a test.
fn small_frontier_spec(d: &std::path::Path) {
    let text = std::fs::read_to_string(root().join("sweeps/bounce-frontier.toml"))
        .unwrap()
        .replace("steps = 19 }", "steps = 3 }")
        .replace("steps = 40 }", "steps = 2 }")
        .replace("modes  = [64]", "modes  = [8]")
        .replace("horizon = 100.0", "horizon = 5.0")
        .replace("method = \"expo\"", "method = \"dop853\"");
    std::fs::write(d.join("bf.toml"), text).unwrap();
}

#[test]
fn run_and_frontier_of_one_spec_write_different_files() {
    let d = scratch("overwrite_kinds");
    small_frontier_spec(&d);
    let f = run_in(&d, &["frontier", "bf.toml", "-q"]);
    assert!(f.status.success(), "{}", stderr(&f));
    let r = run_in(&d, &["run", "bf.toml", "-q"]);
    assert!(r.status.success(), "{}", stderr(&r));
    // Each its own file, as the spec names them.
    assert!(
        stdout(&f).starts_with("results/bounce-frontier.parquet:"),
        "{}",
        stdout(&f)
    );
    assert!(
        stdout(&r).starts_with("results/bounce-frontier-map.parquet:"),
        "{}",
        stdout(&r)
    );
    assert!(d.join("results/bounce-frontier.parquet").exists());
    assert!(d.join("results/bounce-frontier-map.parquet").exists());
    // Without the `run` key, the map of a frontier spec has its own default file.
    let plain = std::fs::read_to_string(d.join("bf.toml"))
        .unwrap()
        .replace("run = \"results/bounce-frontier-map.parquet\"", "");
    std::fs::write(d.join("plain.toml"), plain).unwrap();
    let r = run_in(&d, &["run", "plain.toml", "-q"]);
    assert!(
        stdout(&r).starts_with("results/bounce-frontier-run.parquet:"),
        "{}{}",
        stdout(&r),
        stderr(&r)
    );
    // A `path` that names the frontier file of another spec: refused.
    let other = std::fs::read_to_string(d.join("plain.toml"))
        .unwrap()
        .replace("name = \"bounce-frontier\"", "name = \"other\"");
    std::fs::write(d.join("other.toml"), other).unwrap();
    let f = run_in(&d, &["frontier", "other.toml", "-q"]);
    assert_eq!(f.status.code(), Some(2), "{}", stderr(&f));
    assert!(stderr(&f).contains("results/bounce-frontier.parquet: holds a `drillsweep frontier` file of spec \"bounce-frontier\""), "{}", stderr(&f));
    // Run again: a file of the same kind and study is replaced.
    let again = run_in(&d, &["frontier", "bf.toml", "-q"]);
    assert!(again.status.success(), "{}", stderr(&again));
}

#[test]
fn a_file_of_another_kind_or_study_is_replaced_only_with_force() {
    let d = scratch("overwrite_refused");
    small_frontier_spec(&d);
    let f = run_in(&d, &["frontier", "bf.toml", "-q", "-o", "x.parquet"]);
    assert!(f.status.success(), "{}", stderr(&f));
    let before = std::fs::read(d.join("x.parquet")).unwrap();
    // Another kind.
    let o = run_in(&d, &["run", "bf.toml", "-q", "-o", "x.parquet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("x.parquet: holds a `drillsweep frontier` file of spec \"bounce-frontier\"")
            && e.contains("this run writes a `drillsweep run` map")
            && e.contains("--force"),
        "{e}"
    );
    // The same kind, another study (a --set).
    let o = run_in(
        &d,
        &[
            "frontier",
            "bf.toml",
            "-q",
            "-o",
            "x.parquet",
            "--set",
            "ka=1e6",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("with model.ka = 1000000.0"),
        "{}",
        stderr(&o)
    );
    // A trajectory is a kind of its own.
    let o = run_in(
        &d,
        &["simulate", "--horizon", "0.1", "--trajectory", "x.parquet"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("this run writes a `drillsweep simulate` trajectory"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(d.join("x.parquet")).unwrap(),
        before,
        "untouched"
    );
    // A file that is not drillsweep's.
    std::fs::write(d.join("notes.parquet"), "my notes").unwrap();
    let o = run_in(&d, &["run", "bf.toml", "-q", "-o", "notes.parquet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("is not a drillsweep output"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(d.join("notes.parquet")).unwrap(), b"my notes");
    // Nothing else was left by the refusals.
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["bf.toml", "notes.parquet", "x.parquet"]);
    // Asked to: replaced.
    let o = run_in(&d, &["run", "bf.toml", "-q", "-o", "x.parquet", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(std::fs::read(d.join("x.parquet")).unwrap(), before);
}

#[test]
fn a_run_changed_by_set_or_a_rig_has_its_own_default_file() {
    let d = scratch("overwrite_set");
    let plain = run_in(&d, &["run", "-q"]);
    assert!(plain.status.success(), "{}", stderr(&plain));
    let map = std::fs::read(d.join("results/nw2013-lobes.parquet")).unwrap();
    let set = run_in(&d, &["run", "-q", "--set", "ka=1e6"]);
    assert!(set.status.success(), "{}", stderr(&set));
    assert!(
        stdout(&set).starts_with("results/nw2013-lobes+ka=1e6.parquet:"),
        "{}",
        stdout(&set)
    );
    std::fs::write(d.join("deep.toml"), "[model]\nkt = 900\n").unwrap();
    let rig = run_in(&d, &["run", "-q", "--rig", "deep.toml"]);
    assert!(rig.status.success(), "{}", stderr(&rig));
    assert!(
        stdout(&rig).starts_with("results/nw2013-lobes+deep.parquet:"),
        "{}",
        stdout(&rig)
    );
    assert_eq!(
        std::fs::read(d.join("results/nw2013-lobes.parquet")).unwrap(),
        map,
        "the plain map is untouched"
    );
}

#[test]
fn two_commands_of_a_spec_that_would_share_a_file_are_refused() {
    let d = scratch("overwrite_shared");
    let spec = "name = \"s\"\n[stability]\n[lobes]\nomega0 = [5.0]\nw0 = { from = 1e4, to = 1e5 }\n[output]\npath = \"a.parquet\"\nlobes = \"a.parquet\"\n";
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let o = run_in(&d, &["check", "s.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`drillsweep run` and `drillsweep lobes` would both write a.parquet"),
        "{}",
        stderr(&o)
    );
}
