//! Issue 3, end to end: `drillsweep simulate --json` at the reference point, the
//! trajectory Parquet file read back with the parquet crate, and bad flags.

use arrow_array::{Array, Float64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::PathBuf;
use std::process::{Command, Output};

fn drillsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drillsweep"))
        .args(args)
        .output()
        .expect("runs the binary")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("drillsweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The first-event study of the reference point: the run ends at its first stick.
const REFERENCE: [&str; 11] = [
    "simulate",
    "--w0",
    "30000",
    "--omega0",
    "4",
    "--modes",
    "16",
    "--dv",
    "0.01",
    "--until",
    "first_stick",
];

#[test]
fn simulate_json_at_the_reference_point() {
    // The default method (dop853) and the others give the reference times.
    for method in [None, Some("dop853"), Some("dopri5"), Some("expo")] {
        reference_point_json(method);
    }
}

fn reference_point_json(method: Option<&str>) {
    let mut args = REFERENCE.to_vec();
    args.extend(["--rtol", "1e-10", "--json"]);
    if let Some(m) = method {
        args.extend(["--method", m]);
    }
    let o = drillsweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().count(), 1, "one JSON object: {text}");
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(j["outcome"], "bounce_first");
    assert_eq!(j["termination"], "stick");
    assert_eq!(j["method"], method.unwrap_or("dop853"));
    assert_eq!(j["modes"], 16);
    assert_eq!(j["params"]["w0"], 30000.0);
    let fb = j["first_bounce"].as_f64().unwrap();
    let fs = j["first_stick"].as_f64().unwrap();
    assert!((fb - 0.858143).abs() <= 1e-6, "{fb}");
    assert!((fs - 1.153636).abs() <= 1e-6, "{fs}");
    let ev = j["events"].as_array().unwrap();
    let kinds: Vec<&str> = ev.iter().map(|e| e["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["bounce", "recontact", "stick"]);
    assert!((ev[1]["t"].as_f64().unwrap() - 1.066475).abs() <= 1e-6);
    assert_eq!(ev[0]["t"].as_f64(), Some(fb));
    let s = &j["stats"];
    assert_eq!(s["events"], 3);
    assert!(s["accepted"].as_u64().unwrap() > 100);
    if method == Some("expo") {
        // Exponential steps up to the slow rotation before the stick, dop853 after.
        assert!(s["expo_steps"].as_u64().unwrap() > 50, "{s}");
        assert!(s["clock_switches"].as_u64().unwrap() >= 1, "{s}");
        assert!(s["newton_iterations"].as_u64().unwrap() > s["expo_steps"].as_u64().unwrap());
    } else {
        assert!(s["rhs_calls"].as_u64().unwrap() > 6 * s["accepted"].as_u64().unwrap());
        assert_eq!(s["expo_steps"], 0);
    }
    assert!(s["rejected"].is_u64());
    assert_eq!(j["t_end"].as_f64(), Some(fs));
    // A stable point: nothing happens within the horizon; first times are null.
    let o = drillsweep(&[
        "simulate",
        "--w0",
        "30000",
        "--omega0",
        "9.425",
        "--dv",
        "0.001",
        "--horizon",
        "5",
        "--json",
    ]);
    assert!(o.status.success());
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["outcome"], "none");
    assert_eq!(j["termination"], "reached_horizon");
    assert!(j["first_bounce"].is_null() && j["first_stick"].is_null());
    assert_eq!(j["events"].as_array().unwrap().len(), 0);
    // Settling: steady, with the rate at which it still decays.
    assert_eq!(j["regime"], "steady");
    assert!(j["decay_rate"].as_f64().is_some_and(|r| r > 0.0), "{j}");
}

#[test]
fn simulate_writes_a_trajectory_that_reads_back() {
    let d = scratch("trajectory");
    let path = d.join("out.parquet");
    let mut args = REFERENCE.to_vec();
    let p = path.to_str().unwrap();
    args.extend(["--json", "--trajectory", p, "--sample-dt", "0.01"]);
    let o = drillsweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let samples = j["samples"].as_u64().unwrap() as usize;
    let t_stick = j["first_stick"].as_f64().unwrap();
    let t_bounce = j["first_bounce"].as_f64().unwrap();
    let t_recontact = j["events"][1]["t"].as_f64().unwrap();
    assert_eq!(samples, (t_stick / 0.01).floor() as usize + 1);
    // Only the file itself is left (the temporary sibling was renamed).
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("out.parquet")]);

    let file = std::fs::File::open(&path).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let kv = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap();
    let meta = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
    let params: serde_json::Value =
        serde_json::from_str(&meta("drillsweep.params").unwrap()).unwrap();
    assert_eq!(params["omega0"], 4.0);
    assert_eq!(meta("drillsweep.modes").as_deref(), Some("16"));
    assert_eq!(meta("drillsweep.method").as_deref(), Some("dop853"));
    assert_eq!(meta("param.w0").as_deref(), Some("30000"));
    let schema = builder.schema().clone();
    let mut expected = vec!["t".to_string()];
    expected.extend(["x", "v", "theta", "w", "a1"].map(String::from));
    expected.extend((1..16).map(|k| format!("b{k}")));
    expected.extend(["phase", "chip", "bit_speed"].map(String::from));
    let got: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    assert_eq!(got, expected);

    let (mut t, mut x, mut a1, mut chip, mut phase, mut w, mut bs) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for batch in builder.build().unwrap() {
        let b = batch.unwrap();
        let col = |name: &str| {
            b.column_by_name(name)
                .unwrap()
                .as_any()
                .downcast_ref::<Float64Array>()
                .unwrap()
                .values()
                .to_vec()
        };
        t.extend(col("t"));
        x.extend(col("x"));
        a1.extend(col("a1"));
        chip.extend(col("chip"));
        w.extend(col("w"));
        bs.extend(col("bit_speed"));
        let ph = b
            .column_by_name("phase")
            .unwrap()
            .as_any()
            .downcast_ref::<StringArray>()
            .unwrap();
        assert_eq!(ph.null_count(), 0);
        phase.extend((0..ph.len()).map(|i| ph.value(i).to_string()));
    }
    assert_eq!(t.len(), samples);
    let steady = &j["steady"];
    let c0 = steady["d0"].as_f64().unwrap() / 6.0;
    // (serde_json's default float parsing may differ from the f64 by an ulp.)
    assert!(
        x[0] == 0.0 && (a1[0] - c0).abs() <= 4.0 * f64::EPSILON * c0,
        "{} {c0}",
        a1[0]
    );
    for k in 0..samples {
        assert_eq!(t[k], k as f64 * 0.01);
        assert_eq!(chip[k], (a1[k] + x[k]).max(0.0));
        assert_eq!(bs[k], 4.0 + w[k]);
        let inside = t[k] > t_bounce && t[k] <= t_recontact;
        assert_eq!(
            phase[k],
            if inside { "interrupted" } else { "cutting" },
            "t = {}",
            t[k]
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn simulate_bad_flags_exit_2_with_one_line() {
    let cases: [&[&str]; 9] = [
        &[
            "simulate",
            "--w0",
            "30000",
            "--eigenvector",
            "1e-4",
            "--dv",
            "0.01",
        ],
        &["simulate", "--w0", "30000", "--rtol", "0"],
        // Negative numbers reach validation with or without `=`.
        &["simulate", "--w0", "30000", "--horizon", "-1"],
        &["simulate", "--w0", "30000", "--sample-dt", "0.1"],
        &["simulate", "--w0", "30000", "--dw", "-20"],
        &["simulate", "--w0", "1000"],
        &["simulate", "--w0", "30000", "--method", "rk45"],
        &["simulate", "--w0", "-30000"],
        &["simulate", "--w0", "30000", "--rtol", "-1e-8"],
    ];
    let expect = [
        "--eigenvector",
        "rtol",
        "horizon",
        "--trajectory",
        "bit speed",
        "w0",
        "dopri5",
        "w0",
        "rtol",
    ];
    for (args, word) in cases.iter().zip(expect) {
        let o = drillsweep(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(word), "{args:?}: {err}");
        assert!(o.stdout.is_empty());
    }
    // The eigenvector start itself works and reports its amplitude.
    let o = drillsweep(&[
        "simulate",
        "--w0",
        "30000",
        "--omega0",
        "4",
        "--eigenvector",
        "1e-4",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["perturbation"]["kind"], "eigenvector");
    assert_eq!(j["perturbation"]["eigenvector"], 1e-4);
    assert!(j["outcome"] == "bounce_first" || j["outcome"] == "stick_first");
    // A negative amplitude starts on the other side of the steady state: a valid start
    // with its own sign in the report, and the run differs from the positive one.
    let o = drillsweep(&[
        "simulate",
        "--w0",
        "30000",
        "--omega0",
        "4",
        "--eigenvector",
        "-1e-4",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let k: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(k["perturbation"]["eigenvector"], -1e-4);
    assert_ne!(k["events"], j["events"]);
}

/// Negative values in scientific notation (`--dv -1e-3`) are values, not flags; a flag
/// where a number belongs is an invalid number.
#[test]
fn negative_numbers_in_scientific_notation_are_values() {
    let o = drillsweep(&[
        "simulate",
        "--w0",
        "30000",
        "--horizon",
        "1",
        "--dv",
        "-1e-3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["perturbation"]["dv"].as_f64(), Some(-1e-3));
    let o = drillsweep(&["simulate", "--w0", "30000", "--dv", "--json"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("'--json'") && err.contains("--dv"), "{err}");
}

/// `simulate ARGS --json` as a first-event run (`--until first_stick`).
fn simulate_json(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["simulate", "--until", "first_stick"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = drillsweep(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// At 50490 N and 2 rad/s the bit speed dips to about -8.2e-6 rad/s for 0.29 ms near
/// t = 1.418 s, inside one step: a stick, located, at every rtol; the bit never bounces
/// before it.
#[test]
fn simulate_finds_a_shallow_stick_dip_at_every_rtol() {
    for rtol in ["1e-8", "1e-9", "1e-10", "1e-11"] {
        let j = simulate_json(&[
            "--w0",
            "50490",
            "--omega0",
            "2",
            "--modes",
            "16",
            "--dv",
            "0.01",
            "--horizon",
            "3",
            "--rtol",
            rtol,
        ]);
        assert_eq!(j["outcome"], "stick_first", "rtol {rtol}");
        assert!(j["first_bounce"].is_null(), "rtol {rtol}");
        let t = j["first_stick"].as_f64().unwrap();
        assert!((t - 1.418).abs() < 1e-3, "rtol {rtol}: stick at {t}");
        assert_eq!(j["events"].as_array().unwrap().len(), 1);
    }
}

/// A long run with 21 bounce and re-contact events: at rtol 1e-11 the first re-contact
/// is within 1e-10 s of the rtol-1e-13 reference, and the later events converge too
/// (each within 1e-8 s at rtol 1e-11, and closer at rtol 1e-12).
#[test]
fn simulate_event_times_follow_rtol_over_many_bounces() {
    let run = |rtol: &str| {
        let j = simulate_json(&[
            "--w0",
            "54715.41035427868",
            "--omega0",
            "5.746428258264961",
            "--modes",
            "16",
            "--dv",
            "0.05",
            "--dw",
            "0.03585479822098192",
            "--horizon",
            "60",
            "--rtol",
            rtol,
        ]);
        let ev = j["events"].as_array().unwrap().clone();
        ev.iter()
            .map(|e| {
                (
                    e["kind"].as_str().unwrap().to_string(),
                    e["t"].as_f64().unwrap(),
                )
            })
            .collect::<Vec<_>>()
    };
    let reference = run("1e-13");
    assert!(reference.len() >= 21, "{reference:?}");
    assert_eq!(reference[1].0, "recontact");
    let err = |ev: &[(String, f64)]| -> Vec<f64> {
        assert_eq!(ev.len(), reference.len());
        ev.iter()
            .zip(&reference)
            .map(|(a, b)| {
                assert_eq!(a.0, b.0);
                (a.1 - b.1).abs()
            })
            .collect()
    };
    let (e11, e12) = (err(&run("1e-11")), err(&run("1e-12")));
    assert!(e11[1] <= 1e-10, "first re-contact {:.2e} s off", e11[1]);
    let worst = |e: &[f64]| e.iter().cloned().fold(0.0, f64::max);
    assert!(worst(&e11) <= 1e-8, "{e11:?}");
    assert!(worst(&e12) < worst(&e11) / 3.0, "{e11:?} {e12:?}");
}

#[test]
fn simulate_stops_at_its_step_limit() {
    let o = drillsweep(&[
        "simulate",
        "--w0",
        "20000",
        "--omega0",
        "31.416",
        "--dv",
        "0.01",
        "--max-steps",
        "10",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["termination"], "max_steps", "{v}");
    for bad in ["0", "-5"] {
        let o = drillsweep(&["simulate", "--max-steps", bad]);
        assert_eq!(o.status.code(), Some(2));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("--max-steps"), "{e}");
    }
}
