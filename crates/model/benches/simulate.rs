//! Benchmark of one simulation, the reference run: W0 = 20 kN, Omega0 = 31.416 rad/s, N = 16,
//! dv = 0.01 m/s, horizon 100 s, rtol 1e-8, one core, reused workspace. Also the
//! scaling with N and Omega0, and what bounds the step: the largest |lambda| of the
//! Galerkin Jacobian (the fastest surface modes) against the mean accepted step.
//! Run with `cargo bench -p drillsweep-model --bench simulate`.

use drillsweep_model::integrate::Method;
use drillsweep_model::simulate::{Perturbation, SimOptions, Simulator, Until};
use drillsweep_model::{Model, Params, Phase};
use faer::Mat;
mod common;

use common::time_ms;

/// Largest |eigenvalue| (1/s) of the cutting-phase Jacobian at the steady state.
fn spectral_radius(m: &Model) -> f64 {
    let dim = m.dim();
    let mut jac = Mat::<f64>::zeros(dim, dim);
    m.jacobian(Phase::Cutting, &m.steady_state(), |i, j, v| jac[(i, j)] = v);
    jac.eigenvalues()
        .map(|ev| ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
        .unwrap_or(f64::NAN)
}

fn case(w0: f64, omega0: f64, n: usize, reps: usize, method: Method) {
    let m = Model::with_modes(
        Params {
            w0,
            omega0,
            ..Params::default()
        },
        n,
    )
    .unwrap();
    let mut sim = Simulator::new(n);
    let o = SimOptions {
        horizon: 100.0,
        rtol: 1e-8,
        method,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let p = Perturbation::speeds(0.01, 0.0);
    let r = sim.run(&m, &p, &o, None).unwrap(); // warm-up
    let ms = time_ms(reps, || {
        std::hint::black_box(sim.run(&m, &p, &o, None).unwrap());
    });
    let s = r.stats;
    let h_mean = r.termination.t() / s.accepted as f64;
    let rho = spectral_radius(&m);
    println!(
        "{:>6.0} {:>8.3} {:>4} {:>9.2} {:>9} {:>8} {:>10} {:>10.3e} {:>10.1} {:>8.2}  {} {}",
        w0,
        omega0,
        n,
        ms,
        s.accepted,
        s.rejected,
        s.rhs_calls,
        h_mean,
        rho,
        h_mean * rho,
        r.outcome.as_str(),
        r.termination.as_str(),
    );
}

fn main() {
    // `SIMULATE_BENCH_METHOD=dopri5` runs the 5(4) pair instead of the default 8(5,3).
    let method = match std::env::var("SIMULATE_BENCH_METHOD").as_deref() {
        Ok("dopri5") => Method::Dopri5,
        Ok("dop853") | Err(_) => Method::Dop853,
        Ok(other) => panic!("SIMULATE_BENCH_METHOD={other}: use dopri5 or dop853"),
    };
    println!(
        "simulate ({}): dv = 0.01 m/s, horizon 100 s, rtol 1e-8, one core, median time",
        method.as_str()
    );
    println!(
        "h*rho: mean accepted step times the Jacobian's spectral radius (stability reach \
         along the fastest modes' ray: dopri5 1.9, dop853 6.0)"
    );
    println!(
        "{:>6} {:>8} {:>4} {:>9} {:>9} {:>8} {:>10} {:>10} {:>10} {:>8}  outcome termination",
        "W0",
        "Omega0",
        "N",
        "ms",
        "accepted",
        "rejected",
        "rhs_calls",
        "h_mean_s",
        "rho_1/s",
        "h*rho"
    );
    // `SIMULATE_BENCH_SCALAR=1` turns off the AVX2 copy of the stepper (same results).
    if std::env::var_os("SIMULATE_BENCH_SCALAR").is_some() {
        drillsweep_model::integrate::set_wide_vectors(false);
        println!("(AVX2 dispatch off)");
    }
    // `SIMULATE_BENCH_REPS=200` times only the reference case, e.g. under `perf record`.
    if let Some(reps) = std::env::var("SIMULATE_BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        case(20e3, 31.416, 16, reps, method);
        return;
    }
    case(20e3, 31.416, 16, 15, method);
    println!("-- scaling with N (W0 = 20 kN, Omega0 = 31.416)");
    for &n in &[4usize, 8, 16, 32, 64] {
        case(20e3, 31.416, n, if n >= 32 { 5 } else { 11 }, method);
    }
    println!("-- scaling with Omega0 (W0 = 20 kN, N = 16)");
    for &om in &[4.0, 9.425, 15.708, 31.416, 62.832] {
        case(20e3, om, 16, 7, method);
    }
}
