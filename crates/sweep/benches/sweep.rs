//! Sweep benchmarks (issue 4), on this machine's cores:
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

use drillsweep_sweep::plan::SweepPlan;
use drillsweep_sweep::runner::{run, RunOptions};
use drillsweep_sweep::spec::Spec;
use std::path::PathBuf;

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

fn main() {
    let big = std::env::args().any(|a| a == "--big");
    let out = std::env::temp_dir().join("drillsweep-bench");
    std::fs::create_dir_all(&out).unwrap();
    let map = r#"
name = "bench-map"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 100 }
omega0 = { from = 1.0, to = 40.0, steps = 100 }
modes = [16]
[stability]
"#;
    let plan = plan_from_str(map);
    let mut times = Vec::new();
    for threads in [1usize, 2] {
        let mut best = f64::MAX;
        for _ in 0..5 {
            let s = run(
                &plan,
                &RunOptions {
                    threads: Some(threads),
                    output: Some(out.join(format!("map-{threads}.parquet"))),
                    ..Default::default()
                },
            )
            .unwrap();
            best = best.min(s.seconds);
        }
        println!("100 x 100 stability map, N = 16, {threads} thread(s): {best:.3} s (best of 5)");
        times.push(best);
    }
    println!("speed-up 2 threads / 1 thread: {:.2}", times[0] / times[1]);

    let exact = plan_from_str(&format!("{map}method = \"exact\"\n"));
    for threads in [1usize, 2] {
        let mut best = f64::MAX;
        for _ in 0..5 {
            let s = run(
                &exact,
                &RunOptions {
                    threads: Some(threads),
                    output: Some(out.join(format!("exact-{threads}.parquet"))),
                    ..Default::default()
                },
            )
            .unwrap();
            best = best.min(s.seconds);
        }
        println!(
            "100 x 100 stability map, exact method, {threads} thread(s): {best:.3} s (best of 5)"
        );
    }

    let lobes = Spec::parse(include_str!("../../../sweeps/nw2013-boundary.toml"))
        .unwrap()
        .lobes()
        .unwrap();
    for threads in [1usize, 2] {
        let mut best = f64::MAX;
        let mut found = 0;
        for _ in 0..3 {
            let s = drillsweep_sweep::lobes::run(
                &lobes,
                Some(out.join("lobes.parquet")),
                Some(threads),
                false,
            )
            .unwrap();
            best = best.min(s.seconds);
            found = s.hopf + s.double_hopf;
        }
        println!("NW2013 lobe diagram, Omega0 0.3-40 rad/s, {threads} thread(s): {best:.3} s (best of 3), {found} points");
    }

    if std::env::args().any(|a| a == "--bvs") {
        let plan = plan_from_str(include_str!("../../../sweeps/bounce-vs-stick.toml"));
        let s = run(
            &plan,
            &RunOptions {
                threads: Some(2),
                output: Some(out.join("bvs.parquet")),
                ..Default::default()
            },
        )
        .unwrap();
        println!(
            "bounce-vs-stick map, 100 x 100, N = 16, horizon 100 s, 2 threads: {:.1} s",
            s.seconds
        );
    }

    if big {
        let spec = r#"
name = "bench-million"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 1000 }
omega0 = { from = 1.0, to = 40.0, steps = 1000 }
modes = [16]
[stability]
"#;
        let plan = plan_from_str(spec);
        let path: PathBuf = out.join("million.parquet");
        let s = run(
            &plan,
            &RunOptions {
                output: Some(path.clone()),
                ..Default::default()
            },
        )
        .unwrap();
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        println!(
            "10^6-point stability sweep, N = 16, {} threads: {:.1} s, file {:.1} MB, peak RSS {:.1} MB",
            s.threads,
            s.seconds,
            size as f64 / 1e6,
            peak_rss_mb()
        );
    }
}
