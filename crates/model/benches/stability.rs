//! Benchmark of one complete stability point: Jacobian, eigenvalues,
//! verification, labels and the certification by the exact count, on one core, with a
//! reused workspace. Also counts heap allocations per point with a counting allocator,
//! and times the faer eigen call and the certifying count on their own to give their
//! shares; then the exact method (`det Delta` alone) per point at several N and
//! speeds, and the count alone. Run with `cargo bench -p drillsweep-model --bench
//! stability`; `STABILITY_BENCH_REPS=1` runs each timing once (for callgrind).

use drillsweep_model::charmat::CharMatrix;
use drillsweep_model::count::{count_right_of, CountStats};
use drillsweep_model::stability::{evd_params, StabilityMethod, StabilityOptions, Workspace};
use drillsweep_model::{Model, Params, Phase};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Col, Mat, Par};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

/// Repetitions of each timing (`STABILITY_BENCH_REPS`, default 15).
fn reps() -> usize {
    std::env::var("STABILITY_BENCH_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15)
}

/// Median of `reps` timings of `iters` calls, in microseconds per call.
fn time(reps: usize, iters: usize, mut f: impl FnMut()) -> f64 {
    let reps = reps.min(self::reps()).max(1);
    let iters = if self::reps() == 1 { 1 } else { iters };
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() * 1e6 / iters as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[reps / 2]
}

/// `STABILITY_BENCH_POINT=method,N,omega0,calls` (method `galerkin`, `exact`, or
/// `count`: the certifying count of a Galerkin point alone): only `calls` analyses of
/// that one point (W0 = 30 kN), for instruction counts under callgrind: the difference between
/// `calls = K` and `calls = 0`, divided by K, is the cost of one point.
fn count_only(spec: &str) {
    let f: Vec<&str> = spec.split(',').collect();
    let method = match f[0] {
        "exact" => StabilityMethod::Exact,
        _ => StabilityMethod::Galerkin,
    };
    let n: usize = f[1].parse().expect("N");
    let omega0: f64 = f[2].parse().expect("omega0");
    let calls: usize = f[3].parse().expect("calls");
    let m = Model::with_modes(
        Params {
            w0: 30e3,
            omega0,
            ..Params::default()
        },
        n,
    )
    .unwrap();
    let opts = StabilityOptions {
        method,
        ..StabilityOptions::default()
    };
    let mut ws = Workspace::new(n);
    let s = ws.analyze(&m, &opts);
    if f[0] == "count" {
        // The certifying count of a Galerkin point alone.
        let cm = CharMatrix::new(&m);
        for _ in 0..calls {
            let mut st = CountStats::default();
            std::hint::black_box(count_right_of(&cm, s.complete_right_of, &mut st).ok());
        }
        return;
    }
    for _ in 0..calls {
        std::hint::black_box(ws.analyze(&m, &opts));
    }
}

fn main() {
    if std::env::var_os("STABILITY_BENCH_EXACT_FIRST").is_some() {
        exact();
    }
    if let Ok(spec) = std::env::var("STABILITY_BENCH_POINT") {
        return count_only(&spec);
    }
    // `cargo bench` passes `--bench`; ignore arguments.
    println!("one stability point (W0 = 30 kN, Omega0 = 9.425 rad/s), one core, median of 15");
    println!(
        "{:>4} {:>10} {:>12} {:>12} {:>8} {:>10} {:>7} {:>12}",
        "N", "point_us", "eigen_vec_us", "eigen_val_us", "share", "count_us", "count", "allocs/pt"
    );
    for &n in &[4usize, 8, 16, 32, 64] {
        let p = Params {
            w0: 30e3,
            omega0: 9.425,
            ..Params::default()
        };
        let m = Model::with_modes(p, n).unwrap();
        let opts = StabilityOptions::default();
        let mut ws = Workspace::new(n);
        ws.analyze(&m, &opts); // warm-up
        let iters = (20_000 / (n * n)).max(20);
        let t_point = time(15, iters, || {
            std::hint::black_box(ws.analyze(&m, &opts));
        });
        let before = ALLOCS.load(Ordering::Relaxed);
        for _ in 0..100 {
            std::hint::black_box(ws.analyze(&m, &opts));
        }
        let allocs = (ALLOCS.load(Ordering::Relaxed) - before) as f64 / 100.0;

        // The eigen call alone, as analyze makes it (right vectors) and without vectors.
        let dim = n + 4;
        let mut jac = Mat::<f64>::zeros(dim, dim);
        let u = m.steady_state();
        m.jacobian(Phase::Cutting, &u, |i, j, v| jac[(i, j)] = v);
        let (mut sr, mut si) = (Col::<f64>::zeros(dim), Col::<f64>::zeros(dim));
        let mut vecs = Mat::<f64>::zeros(dim, dim);
        let mut eig = |vectors: bool| {
            let req = evd::evd_scratch::<f64>(
                dim,
                ComputeEigenvectors::No,
                if vectors {
                    ComputeEigenvectors::Yes
                } else {
                    ComputeEigenvectors::No
                },
                Par::Seq,
                evd_params(),
            );
            let mut mem = MemBuffer::new(req);
            time(15, iters, || {
                let stack = MemStack::new(&mut mem);
                evd::evd_real(
                    jac.as_ref(),
                    sr.as_diagonal_mut(),
                    si.as_diagonal_mut(),
                    None,
                    if vectors { Some(vecs.as_mut()) } else { None },
                    Par::Seq,
                    stack,
                    evd_params(),
                )
                .unwrap();
            })
        };
        let t_vec = eig(true);
        let t_val = eig(false);
        // The certifying count of the point (one contour on the line just left of the
        // rightmost root), alone.
        let s = ws.analyze(&m, &opts);
        let cm = CharMatrix::new(&m);
        let t_count = time(15, iters.max(200), || {
            let mut st = CountStats::default();
            std::hint::black_box(count_right_of(&cm, s.complete_right_of, &mut st).ok());
        });
        println!(
            "{:>4} {:>10.1} {:>12.1} {:>12.1} {:>7.0}% {:>10.2} {:>6.1}% {:>12.1}",
            n,
            t_point,
            t_vec,
            t_val,
            100.0 * t_vec / t_point,
            t_count,
            100.0 * t_count / t_point,
            allocs
        );
    }
    exact();
}

/// The exact method per point (no eigenproblem) at several N and speeds, its work and
/// allocations, and the count right of the tolerance alone.
fn exact() {
    println!("\nexact method, one point, one core, median of 15 (W0 = 30 kN)");
    println!(
        "{:>8} {:>4} {:>9} {:>9} {:>7} {:>7} {:>9} {:>10}",
        "Omega0", "N", "point_us", "count_us", "evals", "newton", "unstable", "allocs/pt"
    );
    let opts = StabilityOptions {
        method: StabilityMethod::Exact,
        ..StabilityOptions::default()
    };
    for &om in &[0.5, 2.0, 4.0, 9.425, 31.416] {
        for &n in &[4usize, 16, 64] {
            let p = Params {
                w0: 30e3,
                omega0: om,
                ..Params::default()
            };
            let m = Model::with_modes(p, n).unwrap();
            let mut ws = Workspace::new(n);
            let s = ws.analyze(&m, &opts);
            let t_point = time(15, 2000, || {
                std::hint::black_box(ws.analyze(&m, &opts));
            });
            let before = ALLOCS.load(Ordering::Relaxed);
            for _ in 0..100 {
                std::hint::black_box(ws.analyze(&m, &opts));
            }
            let allocs = (ALLOCS.load(Ordering::Relaxed) - before) as f64 / 100.0;
            let cm = CharMatrix::new(&m);
            let t_count = time(15, 2000, || {
                let mut st = CountStats::default();
                std::hint::black_box(count_right_of(&cm, 1e-9, &mut st).ok());
            });
            println!(
                "{:>8} {:>4} {:>9.2} {:>9.2} {:>7} {:>7} {:>9} {:>10.1}",
                om,
                n,
                t_point,
                t_count,
                s.work.count.evaluations,
                s.work.newton_steps,
                s.n_unstable,
                allocs
            );
        }
    }
}
