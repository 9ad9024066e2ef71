//! Sweep benchmarks, on this machine's cores:
//! - a 100 x 100 stability map at N = 16 on 1 and on 2 threads (target <= 1 s on 2
//!   cores, speed-up >= 1.8);
//! - the same map with the exact method (`[stability] method = "exact"`) on 1 and 2
//!   threads (target <= 0.1 s on 2 cores beyond start-up);
//! - the whole NW2013 lobe diagram (`sweeps/nw2013-boundary.toml`: the exact curves
//!   over Omega0 0.3-40 rad/s, with the points at 400 Omega0 values and on_boundary by
//!   the exact count) on 1 and 2 threads (target <= 0.2 s on 2 cores);
//! - with `--bvs`: the bounce-vs-stick map (`sweeps/bounce-vs-stick.toml`, 100 x 100,
//!   N = 16, horizon 100 s) on 2 threads (target <= 3 min);
//! - with `--big`: a 10^6-point stability sweep, reporting the peak RSS of this process
//!   (target < 300 MB).
//!
//! `cargo bench -p drillsweep-sweep --bench sweep [-- --bvs --big]`

use drillsweep_sweep::exec::Executor;
use drillsweep_sweep::observer::NoProgress;
use drillsweep_sweep::plan::SweepPlan;
use drillsweep_sweep::shard::Shard;
use drillsweep_sweep::sink::ParquetSink;
use drillsweep_sweep::spec::Spec;
use drillsweep_sweep::sweep::{self, SweepSummary};
use std::path::{Path, PathBuf};

const MAP: &str = r#"
name = "bench-map"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 100 }
omega0 = { from = 1.0, to = 40.0, steps = 100 }
modes = [16]
[stability]
"#;

fn plan_from_str(text: &str) -> SweepPlan {
    Spec::parse(text).unwrap().sweep().unwrap()
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// One whole run of `plan` on `threads` threads (default: every core) into `path`, with
/// checkpoints as `drillsweep run` keeps them.
fn run(plan: &SweepPlan, threads: Option<usize>, path: &Path) -> SweepSummary {
    let exec = Executor::new(threads, &NoProgress).unwrap();
    let mut sink = ParquetSink::with_checkpoints(path, plan.run_hash(Shard::WHOLE), false);
    sweep::run(plan, Shard::WHOLE, &exec, &mut sink).unwrap()
}

/// The best of five runs on 1 and on 2 threads.
fn best_of_five(plan: &SweepPlan, out: &Path, name: &str) -> [f64; 2] {
    [1usize, 2].map(|threads| {
        (0..5)
            .map(|_| {
                run(
                    plan,
                    Some(threads),
                    &out.join(format!("{name}-{threads}.parquet")),
                )
                .seconds
            })
            .fold(f64::MAX, f64::min)
    })
}

fn maps(out: &Path) {
    let t = best_of_five(&plan_from_str(MAP), out, "map");
    for (threads, best) in [1, 2].iter().zip(t) {
        println!("100 x 100 stability map, N = 16, {threads} thread(s): {best:.3} s (best of 5)");
    }
    println!("speed-up 2 threads / 1 thread: {:.2}", t[0] / t[1]);
    let exact = plan_from_str(&format!("{MAP}method = \"exact\"\n"));
    let t = best_of_five(&exact, out, "exact");
    for (threads, best) in [1, 2].iter().zip(t) {
        println!(
            "100 x 100 stability map, exact method, {threads} thread(s): {best:.3} s (best of 5)"
        );
    }
}

fn lobe_diagram(out: &Path) {
    let lobes = Spec::parse(include_str!("../../../sweeps/nw2013-boundary.toml"))
        .unwrap()
        .lobes()
        .unwrap();
    for threads in [1usize, 2] {
        let mut best = f64::MAX;
        let mut found = 0;
        for _ in 0..3 {
            let exec = Executor::new(Some(threads), &NoProgress).unwrap();
            let mut sink = ParquetSink::new(out.join("lobes.parquet"));
            let s = drillsweep_sweep::lobes::run(&lobes, &exec, &mut sink).unwrap();
            best = best.min(s.seconds);
            found = s.hopf + s.double_hopf;
        }
        println!("NW2013 lobe diagram, Omega0 0.3-40 rad/s, {threads} thread(s): {best:.3} s (best of 3), {found} points");
    }
}

fn bounce_vs_stick(out: &Path) {
    let plan = plan_from_str(include_str!("../../../sweeps/bounce-vs-stick.toml"));
    let s = run(&plan, Some(2), &out.join("bvs.parquet"));
    println!(
        "bounce-vs-stick map, 100 x 100, N = 16, horizon 100 s, 2 threads: {:.1} s",
        s.seconds
    );
}

fn million(out: &Path) {
    let spec = r#"
name = "bench-million"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 1000 }
omega0 = { from = 1.0, to = 40.0, steps = 1000 }
modes = [16]
[stability]
"#;
    let path: PathBuf = out.join("million.parquet");
    let s = run(&plan_from_str(spec), None, &path);
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    println!(
        "10^6-point stability sweep, N = 16, {} threads: {:.1} s, file {:.1} MB, peak RSS {:.1} MB",
        s.threads,
        s.seconds,
        size as f64 / 1e6,
        peak_rss_mb()
    );
}

fn main() {
    let out = std::env::temp_dir().join("drillsweep-bench");
    std::fs::create_dir_all(&out).unwrap();
    maps(&out);
    lobe_diagram(&out);
    if std::env::args().any(|a| a == "--bvs") {
        bounce_vs_stick(&out);
    }
    if std::env::args().any(|a| a == "--big") {
        million(&out);
    }
}
