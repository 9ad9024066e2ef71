//! A seeded mutator over every shipped spec: each mutant (a value replaced by a hostile
//! one, a key removed, an unknown key added, a table made a scalar) is checked and, when
//! valid and small, run, under a memory and a time limit. The only outcomes allowed:
//! exit 0 with a valid output, or exit 2 with one line that names the field; and
//! nothing left behind but the output. CI runs the fixed seed (300 mutants and more);
//! `DRILLSWEEP_FUZZ_SEED` and `DRILLSWEEP_FUZZ_MUTANTS` explore further locally (a
//! failing mutant is then kept below as a fixed case).
#![cfg(unix)]

use crate::common::*;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use toml::{Table, Value};

/// xorshift64*.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Values a user (or a fuzzer) might put anywhere.
fn hostile(rng: &mut Rng) -> Value {
    let pool: Vec<Value> = vec![
        Value::Integer(0),
        Value::Integer(-1),
        Value::Integer(1),
        Value::Integer(2),
        Value::Integer(i64::MAX),
        Value::Integer(1_000_000_000),
        Value::Float(0.5),
        Value::Float(-0.02),
        Value::Float(1e-300),
        Value::Float(5e-324),
        Value::Float(4e-9),
        Value::Float(1e300),
        Value::Float(1e308),
        Value::Float(-1e308),
        Value::Float(f64::NAN),
        Value::Float(f64::INFINITY),
        Value::Float(f64::NEG_INFINITY),
        Value::String(String::new()),
        Value::String("all".into()),
        Value::String("none".into()),
        Value::String("x".repeat(300)),
        Value::Boolean(true),
        Value::Array(Vec::new()),
        Value::Array(vec![Value::Float(1e300), Value::Integer(-1)]),
        Value::Array((0..2000).map(|i| Value::Float(1e4 + i as f64)).collect()),
        Value::Table(Table::new()),
    ];
    pool[rng.below(pool.len())].clone()
}

/// Every path to a leaf or table of `t` (`["axes", "w0", "steps"]`).
fn paths(t: &Table, prefix: &[String], out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        let mut p = prefix.to_vec();
        p.push(k.clone());
        out.push(p.clone());
        if let Value::Table(inner) = v {
            paths(inner, &p, out);
        }
    }
}

fn at<'a>(t: &'a mut Table, path: &[String]) -> Option<&'a mut Table> {
    let mut t = t;
    for k in path {
        t = t.get_mut(k)?.as_table_mut()?;
    }
    Some(t)
}

/// One mutation of `spec`.
fn mutate(spec: &Table, rng: &mut Rng) -> Table {
    let mut s = spec.clone();
    let mut all = Vec::new();
    paths(&s, &[], &mut all);
    let path = all[rng.below(all.len())].clone();
    let (key, parent) = path.split_last().unwrap();
    let table = at(&mut s, parent).unwrap();
    match rng.below(10) {
        0 => {
            table.remove(key);
        }
        1 => {
            table.insert("colour".into(), Value::Integer(1));
        }
        _ => {
            table.insert(key.clone(), hostile(rng));
        }
    }
    s
}

/// A shipped spec on a coarse grid (so that a valid mutant runs in a moment).
fn coarse(text: &str) -> Table {
    let mut spec: Table = toml::from_str(text).unwrap();
    if let Some(Value::Table(axes)) = spec.get_mut("axes") {
        for (k, v) in axes.iter_mut() {
            match v {
                Value::Table(r) if k != "modes" => {
                    r.insert("steps".into(), Value::Integer(3));
                }
                Value::Array(a) if k != "modes" => a.truncate(3),
                Value::Array(a) => {
                    a.retain(|m| m.as_integer().is_some_and(|m| m <= 16));
                    if a.is_empty() {
                        a.push(Value::Integer(8));
                    }
                }
                _ => {}
            }
        }
    }
    for t in ["lobes", "orbits"] {
        if let Some(Value::Table(o)) = spec.get_mut(t) {
            o.insert(
                "omega0".into(),
                Value::Array(vec![Value::Float(12.0), Value::Float(20.0)]),
            );
            o.insert("modes".into(), Value::Integer(8));
        }
    }
    if let Some(Value::Table(o)) = spec.get_mut("orbits") {
        o.insert("max_points".into(), Value::Integer(6));
    }
    if let Some(Value::Table(s)) = spec.get_mut("simulation") {
        s.insert("horizon".into(), Value::Float(2.0));
        s.insert("method".into(), Value::String("dop853".into()));
    }
    spec
}

/// Runs the binary in `d` with a memory limit (2 GiB of address space) and a time
/// limit; `None` when the limit was hit.
fn limited(d: &Path, args: &[&str], limit: Duration) -> Option<Output> {
    let mut child = Command::new("prlimit")
        .arg("--as=2147483648")
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_drillsweep"))
        .args(args)
        .current_dir(d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("prlimit (util-linux) runs");
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Some(child.wait_with_output().unwrap())
}

/// The files left in `d`, other than `keep`.
fn left(d: &Path, keep: &[&str]) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
                if std::fs::read_dir(&p).unwrap().next().is_none() {
                    out.push(p.strip_prefix(base).unwrap().display().to_string() + "/");
                }
            } else {
                out.push(p.strip_prefix(base).unwrap().display().to_string());
            }
        }
    }
    let mut out = Vec::new();
    walk(d, d, &mut out);
    out.retain(|f| !keep.contains(&f.as_str()));
    out
}

/// What one command did with one spec: the allowed outcomes only.
fn judge(d: &Path, label: &str, args: &[&str], output: Option<&str>) -> bool {
    let Some(o) = limited(d, args, Duration::from_secs(60)) else {
        panic!("{label}: {args:?} hit the time limit");
    };
    let e = stderr(&o);
    assert!(
        !e.contains("internal error") && !e.contains("panicked"),
        "{label}: {e}"
    );
    match o.status.code() {
        Some(0) => {
            assert!(
                !stdout(&o).trim().is_empty(),
                "{label}: {args:?} said nothing"
            );
            if let Some(out) = output {
                let p = d.join(out);
                let f = std::fs::File::open(&p)
                    .unwrap_or_else(|_| panic!("{label}: {args:?} exit 0 without {out}"));
                let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
                    .unwrap_or_else(|e| panic!("{label}: {out} is not Parquet: {e}"));
                assert!(
                    b.schema().metadata().contains_key("drillsweep.kind"),
                    "{label}: {out} has no drillsweep.kind"
                );
            }
            true
        }
        Some(2) => {
            let line = e.trim_end();
            assert_eq!(line.lines().count(), 1, "{label}: {args:?}: {e}");
            assert!(
                line.starts_with("drillsweep: ")
                    && (line.contains('`') || line.contains('[') || line.contains("--")),
                "{label}: {args:?} names no field: {e}"
            );
            false
        }
        other => panic!("{label}: {args:?} exit {other:?}: {e}"),
    }
}

/// Checks `spec` and, when it is valid and cheap, runs each command it serves.
fn exercise(d: &Path, label: &str, spec: &str) {
    std::fs::write(d.join("m.toml"), spec).unwrap();
    // The mutant itself, so that a failure can be kept as a fixed case.
    let label = &format!("{label}\n--- m.toml ---\n{spec}---");
    let ok = judge(d, label, &["check", "m.toml", "--json"], None);
    assert_eq!(
        left(d, &["m.toml"]),
        Vec::<String>::new(),
        "{label}: check left files"
    );
    if !ok {
        return;
    }
    let o = Command::new(env!("CARGO_BIN_EXE_drillsweep"))
        .args(["check", "m.toml", "--json"])
        .current_dir(d)
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for c in j["commands"].as_array().unwrap() {
        if c["core_seconds"].as_f64().unwrap() > 2.0 {
            continue;
        }
        let cmd = c["command"].as_str().unwrap();
        judge(
            d,
            label,
            &[cmd, "m.toml", "-q", "--threads", "1", "-o", "out.parquet"],
            Some("out.parquet"),
        );
        let rest = left(d, &["m.toml", "out.parquet"]);
        assert_eq!(rest, Vec::<String>::new(), "{label}: {cmd} left files");
        let _ = std::fs::remove_file(d.join("out.parquet"));
    }
}

#[test]
fn mutated_shipped_specs_end_in_a_valid_output_or_a_named_field() {
    let d = scratch("fuzz");
    let seed: u64 = std::env::var("DRILLSWEEP_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_2026_1221);
    let mutants: usize = std::env::var("DRILLSWEEP_FUZZ_MUTANTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(320);
    let specs = shipped_specs();
    let bases: Vec<(String, Table)> = specs
        .iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, coarse(&std::fs::read_to_string(p).unwrap()))
        })
        .collect();
    let mut rng = Rng(seed | 1);
    for i in 0..mutants {
        let (name, base) = &bases[i % bases.len()];
        let mut m = mutate(base, &mut rng);
        // Every fourth mutant gets a second mutation.
        if rng.below(4) == 0 {
            m = mutate(&m, &mut rng);
        }
        // (A mutant TOML cannot write is no input a user could give.)
        let Ok(text) = toml::to_string(&m) else {
            continue;
        };
        exercise(&d, &format!("seed {seed:#x}, mutant {i} of {name}"), &text);
    }
}

/// The reproducers of the defects that the fuzzing found, as fixed cases.
#[test]
fn the_reproducers_end_in_a_valid_output_or_a_named_field() {
    let d = scratch("fuzz_fixed");
    let cases = [
        "name = \"k\"\n[axes]\nkappa = [0.1]\n[orbits]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\nmax_points = 3\n",
        "name = \"l\"\n[axes]\nkappa = [0.01, 0.1]\ngamma = [0.5]\n[lobes]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\n",
        "name = \"f\"\n[axes]\nw0 = [3e4, 4e4]\nxi = [-0.02]\n[simulation]\n[frontier]\ntolerance = 50\n",
        "name = \"f\"\n[axes]\nw0 = [3e4, 4e4]\n[simulation]\nhorizon = 5e-324\n[frontier]\ntolerance = 50\n",
        "name = \"f\"\n[axes]\nw0 = [3e4, 4e4]\nomega0 = [1e300]\n[simulation]\n[frontier]\ntolerance = 50\n",
        "name = \"f\"\n[axes]\nw0 = { from = -1, to = 4e4, steps = 3 }\n[simulation]\n[frontier]\ntolerance = 50\n",
        "name = \"r\"\n[lobes]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\nresolution = 4e-9\n",
        "name = \"r\"\n[lobes]\nomega0 = [12.0]\nw0 = { from = 10e3, to = 100e3 }\nresolution = 1e-300\n",
        "name = \"h\"\n[axes]\nw0 = [3e4]\n[simulation]\nhorizon = 1e308\n",
        // W0 up to 9.2e18 N: bisections at absurd weights that chattered to max_steps.
        "name = \"w\"\n[axes]\nmodes = [8]\nomega0 = [40.0]\nw0 = { from = 10000.0, to = 9223372036854775807, steps = 3 }\n[simulation]\nhorizon = 2.0\nuntil = \"first_stick\"\n[frontier]\ntolerance = 50.0\n",
        // Omega0 of 1e9 rad/s: a step per blade pass makes each run max_steps long.
        "name = \"o\"\n[axes]\nmodes = [8]\nomega0 = { from = 1000000000, to = 40.0, steps = 3 }\nw0 = [1e4, 1e5]\n[simulation]\nhorizon = 2.0\nuntil = \"first_stick\"\n[frontier]\ntolerance = 50.0\n",
    ];
    for (i, c) in cases.iter().enumerate() {
        exercise(&d, &format!("fixed case {i}"), c);
    }
}
