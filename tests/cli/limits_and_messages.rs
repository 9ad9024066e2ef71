//! Settings whose range follows from what they cost, and messages that say what is
//! wrong in the user's words: short numbers, no echo of huge values, the flag that
//! caused it, the parameters that make a verdict impossible.

use crate::common::*;

fn refused(o: &std::process::Output, needles: &[&str]) -> String {
    assert_eq!(o.status.code(), Some(2), "{}{}", stdout(o), stderr(o));
    let e = stderr(o);
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e}");
    }
    e
}

fn write(d: &std::path::Path, name: &str, text: &str) {
    std::fs::write(d.join(name), text).unwrap();
}

#[test]
fn a_lobes_resolution_that_would_exhaust_memory_is_refused_at_once() {
    let d = scratch("limits_resolution");
    for r in ["4e-9", "1e-300", "5e-5"] {
        let spec = format!(
            "name = \"r\"\n[lobes]\nomega0 = {{ from = 0.3, to = 40.0, steps = 4 }}\nw0 = {{ from = 10e3, to = 100e3 }}\nresolution = {r}\n"
        );
        write(&d, "r.toml", &spec);
        let t = std::time::Instant::now();
        for cmd in ["check", "lobes"] {
            refused(
                &run_in(&d, &[cmd, "r.toml"]),
                &["`lobes.resolution`", "must be in [1e-4, 0.1]"],
            );
        }
        assert!(t.elapsed().as_secs() < 10);
    }
    // A resolution inside the range, with a window whose lobes are too many.
    let spec = "name = \"r\"\n[lobes]\nomega0 = [0.001, 40.0]\nw0 = { from = 10e3, to = 100e3 }\nresolution = 1e-4\n";
    write(&d, "many.toml", spec);
    refused(
        &run_in(&d, &["lobes", "many.toml"]),
        &[
            "lobes can enter the window",
            "raise the resolution or the lowest Omega0",
        ],
    );
    assert!(!d.join("results").exists());
}

#[test]
fn check_estimates_the_criticality_the_orbits_budget_and_the_step_budget() {
    let d = scratch("limits_check");
    let est = |name: &str, command: &str| -> f64 {
        let o = run_in(&d, &["check", name, "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        j["commands"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["command"] == command)
            .unwrap()["core_seconds"]
            .as_f64()
            .unwrap()
    };
    let lobes = |c: &str| {
        format!("name = \"l\"\n[lobes]\nomega0 = {{ from = 0.3, to = 40.0, steps = 40 }}\nw0 = {{ from = 10e3, to = 100e3 }}\ncriticality = \"{c}\"\n")
    };
    write(&d, "all.toml", &lobes("all"));
    write(&d, "none.toml", &lobes("none"));
    assert!(est("all.toml", "lobes") > 4.0 * est("none.toml", "lobes"));
    let orbits = |extra: &str| {
        format!("name = \"o\"\n[orbits]\nomega0 = [12.0, 20.0]\nw0 = {{ from = 10e3, to = 100e3 }}\n{extra}")
    };
    write(
        &d,
        "stop.toml",
        &orbits("stop_after = \"fold_and_touch\"\n"),
    );
    write(&d, "full.toml", &orbits(""));
    assert!(est("full.toml", "orbits") > 4.0 * est("stop.toml", "orbits"));
    // A long horizon is bounded by the step budget of each run.
    write(
        &d,
        "long.toml",
        "name = \"h\"\n[axes]\nw0 = [3e4]\n[simulation]\nhorizon = 1e5\nmax_steps = 1000\n",
    );
    assert!(est("long.toml", "run") < 1.0);
    let o = run_in(&d, &["check", "long.toml"]);
    assert!(!stdout(&o).contains("e30"), "{}", stdout(&o));
}

#[test]
fn numbers_in_messages_are_short_and_huge_values_are_not_echoed() {
    let d = scratch("limits_messages");
    let big: Vec<String> = (0..200_000).map(|i| format!("\"v{i}\"")).collect();
    write(
        &d,
        "big.toml",
        &format!(
            "name = \"b\"\n[axes]\nw0 = [{}]\n[stability]\n",
            big.join(", ")
        ),
    );
    let e = refused(&run_in(&d, &["check", "big.toml"]), &["`axes.w0`"]);
    assert!(e.len() < 1000, "{} bytes on stderr", e.len());
    write(&d, "deep.toml", "name = \"b\"\n[model]\nxi = [[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21]]\n[stability]\n");
    let e = refused(
        &run_in(&d, &["check", "deep.toml"]),
        &["`model.xi`", "must be a number"],
    );
    assert!(e.contains("... ("), "{e}");
    let e = refused(&run_in(&d, &["stability", "--w0", "1e308"]), &["1e308"]);
    assert!(!e.contains("00000000000"), "{e}");
}

#[test]
fn a_failed_start_blames_the_flag_that_caused_it() {
    let o = bin()
        .args(["simulate", "--eigenvector", "1e300"])
        .output()
        .unwrap();
    let e = refused(&o, &["--eigenvector \"1e300\""]);
    assert!(!e.contains("--dw"), "{e}");
    assert!(e.len() < 300, "{e}");
    let o = bin().args(["simulate", "--dw", "-20"]).output().unwrap();
    refused(&o, &["--dw \"-20\"", "initial bit speed"]);
}

#[test]
fn a_verdict_made_impossible_by_extreme_parameters_names_them() {
    let o = bin()
        .args(["stability", "--omega0", "1e-100", "--json"])
        .output()
        .unwrap();
    // The steady state exists; the verdict does not, and the message says why.
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = j["message"].as_str().unwrap();
    assert!(
        m.contains("omega0 = 1e-100 rad/s") && m.contains("tau0"),
        "{m}"
    );
    assert!(!m.contains("to round-off"), "{m}");
    let o = bin()
        .args(["stability", "--set", "blades=1e20"])
        .output()
        .unwrap();
    refused(&o, &["`blades` = 1e20", "1..=1000"]);
}

#[test]
fn lobes_without_criticality_say_it_was_not_computed() {
    let d = scratch("limits_no_criticality");
    write(&d, "n.toml", "name = \"n\"\n[lobes]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\ncriticality = \"none\"\n");
    let o = run_in(&d, &["lobes", "n.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(
        s.contains("criticality not computed") && !s.contains("subcritical"),
        "{s}"
    );
}

#[test]
fn check_of_a_lobes_or_orbits_spec_shows_no_grid_or_shards() {
    let d = scratch("limits_check_lobes");
    for spec in ["nw2013-boundary.toml", "nw2013-orbits.toml"] {
        let o = run_in(
            &d,
            &["check", root().join("sweeps").join(spec).to_str().unwrap()],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let s = stdout(&o);
        assert!(
            !s.contains("grid ") && !s.contains("--shard"),
            "{spec}: {s}"
        );
        assert!(s.contains("writes results/"), "{spec}: {s}");
    }
}

#[test]
fn slurm_refuses_a_spec_without_anything_for_run_before_writing() {
    let d = scratch("limits_slurm");
    let o = run_in(
        &d,
        &[
            "slurm",
            root().join("sweeps/nw2013-boundary.toml").to_str().unwrap(),
            "--shards",
            "2",
        ],
    );
    refused(&o, &["nothing for `drillsweep run` to compute"]);
    assert!(
        std::fs::read_dir(&d).unwrap().next().is_none(),
        "nothing written"
    );
}

#[test]
fn slurm_scripts_carry_the_rig_and_set_of_the_run() {
    let d = scratch("limits_slurm_rig");
    std::fs::write(d.join("rig.toml"), "[model]\nkt = 900\n").unwrap();
    let o = run_in(
        &d,
        &[
            "slurm",
            root().join("sweeps/ci-small.toml").to_str().unwrap(),
            "--shards",
            "2",
            "--rig",
            "rig.toml",
            "--set",
            "xi=0.05",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let script = std::fs::read_to_string(d.join("results/ci-small+rig+xi=0.05.slurm.sh")).unwrap();
    let rig = d.join("rig.toml");
    assert!(
        script.contains(&format!("--rig {} --set xi=0.05 --shard", rig.display())),
        "{script}"
    );
}

#[test]
fn a_missing_merge_input_is_bad_input() {
    let d = scratch("limits_merge");
    let o = run_in(&d, &["merge", "nothere"]);
    refused(&o, &["nothere"]);
}
