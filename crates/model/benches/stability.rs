//! Benchmark of one complete stability point (issue 2): Jacobian, eigenvalues,
//! verification and labels, on one core, with a reused workspace. Also counts heap
//! allocations per point with a counting allocator, and times the faer eigen call on its
//! own to give its share. Run with `cargo bench -p drillsweep-model --bench stability`.

use drillsweep_model::stability::{evd_params, StabilityOptions, Workspace};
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

/// Median of `reps` timings of `iters` calls, in microseconds per call.
fn time(reps: usize, iters: usize, mut f: impl FnMut()) -> f64 {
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

fn main() {
    // `cargo bench` passes `--bench`; ignore arguments.
    println!("one stability point (W0 = 30 kN, Omega0 = 9.425 rad/s), one core, median of 15");
    println!(
        "{:>4} {:>10} {:>12} {:>12} {:>8} {:>12}",
        "N", "point_us", "eigen_vec_us", "eigen_val_us", "share", "allocs/pt"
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
        println!(
            "{:>4} {:>10.1} {:>12.1} {:>12.1} {:>7.0}% {:>12.1}",
            n,
            t_point,
            t_vec,
            t_val,
            100.0 * t_vec / t_point,
            allocs
        );
    }
}
