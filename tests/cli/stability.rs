//! End-to-end tests of `drillsweep stability`.

use crate::common::*;

#[test]
fn stability_json_has_the_contract_fields() {
    let o = bin()
        .args([
            "stability",
            "--w0",
            "30000",
            "--omega0",
            "9.425",
            "--modes",
            "16",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for k in [
        "params",
        "modes",
        "steady",
        "stable",
        "n_unstable",
        "spectral_abscissa",
        "rightmost",
        "eigenvalues",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["modes"], 16);
    assert_eq!(v["params"]["w0"], 30000.0);
    assert_eq!(v["params"]["xi"], 0.02);
    assert_eq!(v["params"].as_object().unwrap().len(), 16);
    for k in ["d0", "v0", "phi_s", "tau0"] {
        assert!(v["steady"][k].is_f64(), "steady.{k}");
    }
    assert!((v["steady"]["d0"].as_f64().unwrap() - 0.0114574).abs() < 5e-8);
    assert_eq!(v["stable"], true);
    assert_eq!(v["n_unstable"], 0);
    let rm = &v["rightmost"];
    assert!((rm["re"].as_f64().unwrap() - -0.051701).abs() < 5e-7);
    assert!((rm["im"].as_f64().unwrap() - 2.185860).abs() < 5e-7);
    assert_eq!(rm["kind"], "torsional");
    assert!(rm["error"].as_f64().unwrap() < 1e-6);
    let eig = v["eigenvalues"].as_array().unwrap();
    assert_eq!(eig.len(), 20);
    assert_eq!(eig[0]["re"], rm["re"]);
    for e in eig {
        for k in ["re", "im", "verified", "error", "kind"] {
            assert!(e.get(k).is_some(), "eigenvalue field {k}");
        }
    }
    assert!(eig
        .iter()
        .any(|e| e["verified"] == false && e["kind"] == "surface"));
}

#[test]
fn stability_set_overrides_and_table() {
    let o = bin()
        .args([
            "stability",
            "--w0",
            "30000",
            "--omega0",
            "4",
            "--set",
            "xi=0.05",
            "--set",
            "kappa=0.04",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let t = stdout(&o);
    assert!(t.contains("UNSTABLE"), "{t}");
    assert!(t.contains("verified") && t.contains("spurious"));
    let j = bin()
        .args(["stability", "--omega0", "4", "--set", "xi=0.05", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&stdout(&j)).unwrap();
    assert_eq!(v["params"]["xi"], 0.05);
}

#[test]
fn stability_bad_input_exits_2_with_one_line() {
    let cases: &[&[&str]] = &[
        &["stability", "--w0", "5000"],
        &["stability", "--set", "nope=1"],
        &["stability", "--set", "xi"],
        &["stability", "--set", "xi=abc"],
        &["stability", "--set", "blades=2.5"],
        &["stability", "--modes", "0"],
        &["stability", "--omega0", "-1"],
        &["stability", "--w0", "nan"],
        &["stability", "--frobnicate"],
        &["stability", "--tolerance", "-1"],
    ];
    for args in cases {
        let o = bin().args(*args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
        assert!(e.starts_with("drillsweep: "), "{e}");
        assert!(!e.contains("panicked") && !e.contains("backtrace"), "{e}");
        assert!(o.stdout.is_empty());
    }
    let o = bin().args(["stability", "--w0", "5000"]).output().unwrap();
    let e = stderr(&o);
    assert!(
        e.contains("`w0` = 5000") && e.contains("F_f") && e.contains("7000"),
        "{e}"
    );
}

#[test]
fn a_closed_stdout_is_a_success_with_nothing_on_stderr() {
    // `drillsweep stability ... | head -1` with a reader that is gone before the
    // report is written: the write fails with EPIPE every time, not by a race.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    for args in [
        &[
            "stability",
            "--w0",
            "30000",
            "--omega0",
            "0.5",
            "--modes",
            "4",
        ][..],
        &[
            "stability",
            "--w0",
            "30000",
            "--omega0",
            "0.5",
            "--modes",
            "4",
            "--json",
        ],
    ] {
        let o = bin()
            .args(args)
            .stdout(writer.try_clone().unwrap())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(o.stderr.is_empty(), "{args:?}: {}", stderr(&o));
    }
    // And through a real shell pipe: the first line arrives, drillsweep succeeds.
    let bin = env!("CARGO_BIN_EXE_drillsweep");
    let o = std::process::Command::new("bash")
        .args([
            "-c",
            &format!(
                "set -o pipefail; '{bin}' stability --w0 30000 --omega0 0.5 --modes 4 | head -1"
            ),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 1, "{}", stdout(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
}
