//! The simulation hot path allocates nothing once the workspace is warm.

use drillsweep_model::simulate::{Perturbation, SimOptions, Simulator, Until};
use drillsweep_model::{Model, Params};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    /// Only allocations of the test's own thread count: the test harness allocates on
    /// its main thread while the test runs (that made this test fail about one run in
    /// three). Const-initialised, so reading it never allocates.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTED.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

/// The reference point: W0 = 30 kN, Omega0 = 4 rad/s, N = 16 (bounce, stick, slip).
fn reference_model() -> Model {
    Model::with_modes(
        Params {
            w0: 30e3,
            omega0: 4.0,
            ..Params::default()
        },
        16,
    )
    .unwrap()
}

#[test]
fn runs_without_trajectory_do_not_allocate() {
    let m = reference_model();
    let mut sim = Simulator::new(16);
    let o = SimOptions {
        horizon: 5.0,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let perts = [
        Perturbation::speeds(0.01, 0.0),
        Perturbation::Eigenvector { amplitude: 1e-3 },
    ];
    for p in &perts {
        sim.run(&m, p, &o, None).unwrap(); // warm-up: buffers, eigen workspace
    }
    COUNTED.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut events = 0;
    for _ in 0..5 {
        for p in &perts {
            let r = sim.run(&m, p, &o, None).unwrap();
            events += r.stats.events;
        }
    }
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    COUNTED.with(|c| c.set(false));
    assert!(events > 0);
    assert_eq!(n, 0, "{n} allocations in 10 warm runs");
}

#[test]
fn expo_runs_without_trajectory_do_not_allocate_once_their_levels_exist() {
    use drillsweep_model::integrate::Method;
    let m = reference_model();
    let mut sim = Simulator::new(16);
    // Through bounce, re-contact, the time clock near the stick, stick and slip.
    let o = SimOptions {
        horizon: 3.0,
        until: Until::Horizon,
        method: Method::Expo,
        ..SimOptions::default()
    };
    let p = Perturbation::speeds(0.01, 0.0);
    // Warm-up: the modal bases and the levels of this run.
    sim.run(&m, &p, &o, None).unwrap();
    COUNTED.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut events = 0;
    for _ in 0..3 {
        let r = sim.run(&m, &p, &o, None).unwrap();
        events += r.stats.events;
    }
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    COUNTED.with(|c| c.set(false));
    assert!(events > 0);
    assert_eq!(n, 0, "{n} allocations in 3 warm runs");
}
