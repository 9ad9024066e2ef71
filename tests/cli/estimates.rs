//! `drillsweep check` estimates a plan as counts of work times measured rates. The
//! counts are what a run reports itself, so each is held here against the run it
//! estimates, within a factor of 2, on every shipped spec (each on a sample of its
//! grid, 16 evenly spaced values of each axis, so that the test takes a minute). The rates are measured
//! on the release build, and the seconds they give are checked against whole runs of
//! the shipped specs in BENCHMARKS.md ("check's estimates against runs").

use crate::common::*;
use arrow_array::cast::AsArray;
use arrow_array::types::UInt64Type;
use arrow_array::{Array, RecordBatch};
use std::path::Path;
use toml::{Table, Value};

/// The values of an axis as written (a list, one number, or a range).
fn values(v: &Value) -> Vec<f64> {
    let num = |x: &Value| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap();
    match v {
        Value::Array(a) => a.iter().map(num).collect(),
        Value::Table(t) => {
            let (from, to) = (num(&t["from"]), num(&t["to"]));
            let n = t["steps"].as_integer().unwrap() as usize;
            let log = t.get("spacing").and_then(Value::as_str) == Some("log");
            (0..n)
                .map(|i| {
                    let f = if n == 1 {
                        0.0
                    } else {
                        i as f64 / (n - 1) as f64
                    };
                    if log {
                        (from.ln() + f * (to.ln() - from.ln())).exp()
                    } else {
                        from + f * (to - from)
                    }
                })
                .collect()
        }
        other => vec![num(other)],
    }
}

/// `keep` evenly spaced values of an axis, taken from its own values: a sample of the
/// spec's grid that covers its plane at 1/`keep` of each axis, so that a band where the
/// work concentrates (the runs near the stability boundary) is sampled too.
fn sample(v: &Value, keep: usize) -> Value {
    let all = values(v);
    let idx: Vec<usize> = if all.len() <= keep {
        (0..all.len()).collect()
    } else {
        (0..keep)
            .map(|i| (i as f64 * (all.len() - 1) as f64 / (keep - 1) as f64).round() as usize)
            .collect()
    };
    Value::Array(idx.into_iter().map(|i| Value::Float(all[i])).collect())
}

/// The shipped spec `text` on a sample of its grid: 16 values of each parameter axis
/// (all N kept), 4 of the Omega0 values of orbits (the lobes as they are: their count is
/// exact).
fn reduced(text: &str) -> String {
    let mut spec: Table = toml::from_str(text).unwrap();
    if let Some(Value::Table(axes)) = spec.get_mut("axes") {
        for (k, v) in axes.iter_mut() {
            if k != "modes" {
                *v = sample(v, 16);
            }
        }
    }
    if let Some(Value::Table(o)) = spec.get_mut("orbits") {
        let om = sample(&o["omega0"], 4);
        o.insert("omega0".into(), om);
    }
    toml::to_string(&spec).unwrap()
}

fn batches(path: &Path) -> Vec<RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

fn sum_u64(b: &[RecordBatch], col: &str) -> f64 {
    b.iter()
        .map(|b| {
            let c = b.column_by_name(col).unwrap().as_primitive::<UInt64Type>();
            (0..c.len())
                .filter(|&i| c.is_valid(i))
                .map(|i| c.value(i) as f64)
                .sum::<f64>()
        })
        .sum()
}

fn rows(b: &[RecordBatch]) -> f64 {
    b.iter().map(|b| b.num_rows() as f64).sum()
}

fn within_two(what: &str, estimate: f64, actual: f64) {
    assert!(
        estimate <= 2.0 * actual && actual <= 2.0 * estimate,
        "{what}: estimated {estimate}, the run did {actual}"
    );
    eprintln!("{what}: estimated {estimate:.0}, the run did {actual:.0}");
}

/// The parts of the estimate of `command` for the spec `file`, by what they count.
fn parts(d: &Path, file: &str, command: &str) -> Vec<(String, f64)> {
    let o = run_in(d, &["check", file, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = j["commands"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["command"] == command)
        .unwrap()
        .clone();
    let mut out: Vec<(String, f64)> = c["parts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["what"].as_str().unwrap().to_string(),
                p["count"].as_f64().unwrap(),
            )
        })
        .collect();
    out.push(("units".into(), c["units"].as_f64().unwrap()));
    out
}

fn count(parts: &[(String, f64)], prefix: &str) -> f64 {
    parts
        .iter()
        .filter(|(w, _)| w.starts_with(prefix))
        .map(|(_, c)| c)
        .sum()
}

#[test]
fn check_estimates_each_part_of_every_shipped_spec_within_a_factor_of_two() {
    let d = scratch("estimates");
    let specs = shipped_specs();
    assert!(specs.len() >= 9, "{specs:?}");
    for spec in specs {
        let name = spec.file_stem().unwrap().to_string_lossy().into_owned();
        let text = reduced(&std::fs::read_to_string(&spec).unwrap());
        let file = format!("{name}.toml");
        std::fs::write(d.join(&file), &text).unwrap();
        let parsed: Table = toml::from_str(&text).unwrap();
        let has = |t: &str| parsed.contains_key(t);
        let out = |cmd: &str| format!("{name}-{cmd}.parquet");
        let go = |cmd: &str| {
            let o = run_in(&d, &[cmd, &file, "-q", "-o", &out(cmd), "--force"]);
            assert!(o.status.success(), "{name} {cmd}: {}", stderr(&o));
            batches(&d.join(out(cmd)))
        };
        if has("stability") || has("simulation") {
            let p = parts(&d, &file, "run");
            let b = go("run");
            if has("stability") {
                within_two(
                    &format!("{name}: stability points"),
                    count(&p, "stability points"),
                    rows(&b),
                );
            }
            if has("simulation") {
                let steps = sum_u64(&b, "steps") + sum_u64(&b, "rejected_steps");
                within_two(
                    &format!("{name}: simulation steps"),
                    count(&p, "simulation steps"),
                    steps,
                );
            }
        }
        if has("frontier") {
            let p = parts(&d, &file, "frontier");
            let b = go("frontier");
            let grid = count(&parts(&d, &file, "run"), "units");
            let runs = grid
                + b.iter()
                    .map(|b| {
                        let c = b
                            .column_by_name("simulations")
                            .unwrap()
                            .as_primitive::<arrow_array::types::UInt32Type>();
                        c.values().iter().map(|v| *v as f64).sum::<f64>()
                    })
                    .sum::<f64>();
            within_two(&format!("{name}: frontier runs"), count(&p, "units"), runs);
        }
        if has("lobes") {
            let p = parts(&d, &file, "lobes");
            let b = go("lobes");
            within_two(
                &format!("{name}: Hopf points"),
                count(&p, "Hopf points"),
                rows(&b),
            );
            let analysed: f64 = b
                .iter()
                .map(|b| {
                    b.column_by_name("criticality_status").unwrap().len()
                        - b.column_by_name("criticality_status").unwrap().null_count()
                })
                .sum::<usize>() as f64;
            within_two(
                &format!("{name}: criticality analyses"),
                count(&p, "criticality"),
                analysed,
            );
        }
        if has("orbits") {
            let p = parts(&d, &file, "orbits");
            let b = go("orbits");
            within_two(&format!("{name}: orbits"), count(&p, "orbits"), rows(&b));
        }
    }
}
