//! One rig, every command: `--rig rig.toml` (a `[model]` table and `modes`) with
//! `--set` on top, for every command that computes; its hash in every output.

use crate::common::*;
use std::path::Path;

const RIG: &str = "name = \"stiff\"\nmodes = 8\n[model]\nka = 1e6\nkappa = 0.05\n";

fn json(d: &Path, args: &[&str]) -> serde_json::Value {
    let o = run_in(d, args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn the_shipped_rigs_are_valid_and_the_nw2013_rig_is_the_defaults() {
    let d = scratch("rigs_shipped");
    let rigs = root().join("sweeps/rigs");
    let mut n = 0;
    for e in std::fs::read_dir(&rigs).unwrap() {
        let p = e.unwrap().path();
        let r = json(&d, &["params", "--rig", p.to_str().unwrap(), "--json"]);
        assert!(
            r["derived"].is_object() || r["derived"].is_array(),
            "{p:?}: {r}"
        );
        // Its source is named in a comment.
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("# "), "{p:?} names no source");
        n += 1;
    }
    assert!(n >= 2, "at least two rigs are shipped");
    // The NW2013 rig gives the verdict of the defaults (with its xi = 0.02, the default).
    let nw = rigs.join("nw2013.toml");
    let a = json(&d, &["stability", "--json"]);
    let b = json(&d, &["stability", "--rig", nw.to_str().unwrap(), "--json"]);
    assert_eq!(a["params"], b["params"]);
    assert_eq!(a["rightmost"], b["rightmost"]);
}

#[test]
fn params_shows_the_effective_values_their_source_and_the_derived_quantities() {
    let d = scratch("rigs_params");
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    let r = json(
        &d,
        &["params", "--rig", "rig.toml", "--set", "xi=0.05", "--json"],
    );
    let by = |name: &str| {
        r["params"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .cloned()
            .unwrap()
    };
    assert_eq!(by("ka")["value"], 1e6);
    assert_eq!(by("ka")["source"], "rig");
    assert_eq!(by("xi")["source"], "--set");
    assert_eq!(by("mass")["source"], "default");
    assert_eq!(r["modes"], 8);
    assert!(r["rig_hash"].as_str().unwrap().len() == 16);
    let derived = r["derived"].as_array().unwrap();
    let d0 = derived.iter().find(|q| q["name"] == "d0").unwrap();
    // d0 = (W0 - F_f) / (zeta a eps + C_a Omega0 / 2pi), with C_a = 2 xi sqrt(K_a M).
    let c_a = 2.0 * 0.05 * (1e6f64 * 30667.0).sqrt();
    let want = (30e3 - 7000.0) / (0.4 * 0.1 * 50e6 + c_a * 9.425 / std::f64::consts::TAU);
    assert!((d0["value"].as_f64().unwrap() - want).abs() < 1e-12 * want);
    // Without a rig or --set: the table of defaults, as before.
    let plain = json(&d, &["params", "--json"]);
    assert!(plain.is_array());
}

#[test]
fn a_bad_rig_is_refused_naming_the_file_the_field_and_the_rule() {
    let d = scratch("rigs_bad");
    std::fs::write(d.join("bad.toml"), "[model]\ngamma = 0.5\n").unwrap();
    for args in [
        vec!["stability", "--rig", "bad.toml"],
        vec!["run", "--rig", "bad.toml", "-q"],
        vec!["params", "--rig", "bad.toml"],
    ] {
        let o = run_in(&d, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = stderr(&o);
        assert!(
            e.contains("bad.toml (rig): line 2, column 9: `model.gamma`") && e.contains("> 1"),
            "{args:?}: {e}"
        );
    }
    assert!(!d.join("results").exists(), "nothing is written");
    let o = run_in(&d, &["stability", "--rig", "missing.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("missing.toml"), "{}", stderr(&o));
}

#[test]
fn every_command_takes_the_rig_and_set_and_records_them() {
    let d = scratch("rigs_every");
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    std::fs::write(d.join("s.toml"), EVERY_COMMAND).unwrap();
    let flags = ["--rig", "rig.toml", "--set", "xi=0.05"];
    let mut outputs = Vec::new();
    for cmd in ["run", "frontier", "lobes", "orbits"] {
        let mut args = vec![cmd, "s.toml", "-q"];
        args.extend(flags);
        let o = run_in(&d, &args);
        assert!(o.status.success(), "{cmd}: {}", stderr(&o));
        let line = stdout(&o);
        let path = line.split(':').next().unwrap().to_string();
        // Each command its own file, named after the rig and the --set.
        assert!(path.contains("+stiff+xi=0.05"), "{cmd}: {path}");
        outputs.push(d.join(path));
    }
    let traj = d.join("t.parquet");
    let mut args = vec![
        "simulate",
        "--horizon",
        "1",
        "--trajectory",
        traj.to_str().unwrap(),
    ];
    args.extend(flags);
    let o = run_in(&d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    outputs.push(traj);
    let rig_hash = json(&d, &["params", "--rig", "rig.toml", "--json"])["rig_hash"].clone();
    for p in &outputs {
        let m = footer(p);
        assert_eq!(
            m.get("drillsweep.rig_hash").map(String::as_str),
            rig_hash.as_str(),
            "{p:?}"
        );
        assert_eq!(
            m.get("drillsweep.rig").map(String::as_str),
            Some(RIG),
            "{p:?}"
        );
        let o: serde_json::Value =
            serde_json::from_str(m.get("drillsweep.overrides").unwrap()).unwrap();
        assert_eq!(o["set"], serde_json::json!([["xi", 0.05]]), "{p:?}");
        let params: serde_json::Value =
            serde_json::from_str(m.get("drillsweep.params").unwrap()).unwrap();
        assert_eq!(
            (params["ka"].as_f64(), params["xi"].as_f64()),
            (Some(1e6), Some(0.05)),
            "{p:?}"
        );
    }
    // The rig's N is the N of the run, and of the lobes and orbits files.
    let m = footer(&outputs[0]);
    assert!(m["drillsweep.spec"].contains("# override: modes = 8 (rig)"));
    let o = run_in(&d, &["stability", "--rig", "rig.toml", "--json"]);
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["modes"], 8);
    // The rig changes the physics: the verdict at a point where the two differ.
    let plain = json(
        &d,
        &["stability", "--w0", "60000", "--omega0", "12", "--json"],
    );
    let rigged = json(
        &d,
        &[
            "stability",
            "--w0",
            "60000",
            "--omega0",
            "12",
            "--rig",
            "rig.toml",
            "--json",
        ],
    );
    assert_ne!(plain["rightmost"], rigged["rightmost"]);
}

#[test]
fn the_rig_cannot_change_what_a_spec_sweeps() {
    let d = scratch("rigs_swept");
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    let spec = "name = \"c\"\n[axes]\nw0 = [3e4]\nomega0 = [9.0]\nmodes = [8, 16]\n[stability]\n";
    std::fs::write(d.join("c.toml"), spec).unwrap();
    let o = run_in(&d, &["run", "c.toml", "--rig", "rig.toml", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`axes.modes` sweeps 2 values of N, but the rig fixes `modes = 8`"),
        "{}",
        stderr(&o)
    );
    let spec = "name = \"c\"\n[axes]\nkappa = [0.03, 0.05]\n[stability]\n";
    std::fs::write(d.join("k.toml"), spec).unwrap();
    let o = run_in(&d, &["run", "k.toml", "--rig", "rig.toml", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o)
            .contains("`kappa = 0.05` of rig \"stiff\" is of a swept parameter (`axes.kappa`)"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("results").exists());
}
