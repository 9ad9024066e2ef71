//! A sweep run from Rust, without a file: a stability map and a simulation of a few
//! points of the NW2013 parameter set (docs/model.md), kept in a `MemorySink` and
//! printed one row per point.
//!
//! ```sh
//! cargo run --example sweep_in_memory
//! ```

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt32Type};
use arrow_array::{Array, RecordBatch};
use drillsweep_sweep::exec::Executor;
use drillsweep_sweep::observer::NoProgress;
use drillsweep_sweep::shard::Shard;
use drillsweep_sweep::sink::MemorySink;
use drillsweep_sweep::spec::Spec;
use drillsweep_sweep::sweep;

/// The spec, as it would be in a file: W0 in N, Omega0 in rad/s, the horizon in s.
const SPEC: &str = r#"
name = "in-memory"

[axes]
w0 = [5e3, 30e3, 60e3]        # N; 5 kN is below F_f = 7 kN: an invalid_params row
omega0 = [4.0, 9.425]         # rad/s
modes = 8

[stability]

[simulation]
horizon = 5.0                 # s
perturbation = { dv = 0.01 }  # m/s
"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plan = Spec::parse(SPEC)?.sweep()?;
    // Every core, no progress bar: an observer is only needed to watch a long run.
    let exec = Executor::new(None, &NoProgress)?;
    let mut sink = MemorySink::new();
    let summary = sweep::run(&plan, Shard::WHOLE, &exec, &mut sink)?;
    println!(
        "{} points ({} ok, {} invalid_params, {} failed, {} stable) in {:.2} s on {} thread(s)",
        summary.points,
        summary.ok,
        summary.invalid,
        summary.failed,
        summary.stable,
        summary.seconds,
        summary.threads
    );
    println!(
        "{:>8} {:>8} {:>2} {:>14} {:>16} {:>8} {:>12}",
        "W0 (kN)", "Omega0", "N", "status", "abscissa (1/s)", "stable", "outcome"
    );
    for batch in sink.batches() {
        print_rows(batch);
    }
    Ok(())
}

/// One line per row: the point, its status, its verdict and its first event.
fn print_rows(b: &RecordBatch) {
    let w0 = b["w0"].as_primitive::<Float64Type>();
    let omega0 = b["omega0"].as_primitive::<Float64Type>();
    let modes = b["modes"].as_primitive::<UInt32Type>();
    let status = b["status"].as_string::<i32>();
    let abscissa = b["spectral_abscissa"].as_primitive::<Float64Type>();
    let stable = b["stable"].as_boolean();
    let outcome = b["outcome"].as_string::<i32>();
    for i in 0..b.num_rows() {
        // Columns of an analysis are null where the point has no result (invalid_params).
        let or_dash = |valid: bool, s: String| if valid { s } else { "-".to_string() };
        println!(
            "{:>8.1} {:>8.3} {:>2} {:>14} {:>16} {:>8} {:>12}",
            w0.value(i) / 1e3,
            omega0.value(i),
            modes.value(i),
            status.value(i),
            or_dash(abscissa.is_valid(i), format!("{:.6}", abscissa.value(i))),
            or_dash(stable.is_valid(i), stable.value(i).to_string()),
            or_dash(outcome.is_valid(i), outcome.value(i).to_string()),
        );
    }
}
