//! Benchmark of the exponential integrator on the reference run (W0 = 20 kN, Omega0 =
//! 31.416 rad/s, dv = 0.01 m/s, 100 s, one core) for N = 16 .. 128, side by side with
//! dop853. "warm" reuses the workspace (its levels are built), as every run of a sweep
//! after the first does; "cold" builds the modal bases and the levels as well.
//! Run with `cargo bench -p drillsweep-model --bench expo`.

use drillsweep_model::expo::{Expo, ExpoOptions};
use drillsweep_model::simulate::{Perturbation, SimOptions, Simulator, Until};
use drillsweep_model::{Model, Params, Phase};
mod common;

use common::time_ms;

fn main() {
    let rtols: Vec<f64> = std::env::var("EXPO_BENCH_RTOL")
        .map(|s| s.split(',').map(|x| x.parse().expect("rtol")).collect())
        .unwrap_or_else(|_| vec![1e-8, 1e-10]);
    let with_dop = std::env::var("EXPO_BENCH_DOP853")
        .map(|s| s == "1")
        .unwrap_or(true);
    println!(
        "     N     rtol  warm_ms  cold_ms accepted rejected newton jacobians levels  dop853_ms"
    );
    for n in [16usize, 32, 64, 128] {
        let m = Model::with_modes(
            Params {
                w0: 20e3,
                omega0: 31.416,
                ..Params::default()
            },
            n,
        )
        .unwrap();
        for &rtol in &rtols {
            let opts = ExpoOptions {
                rtol,
                atol: rtol,
                ..ExpoOptions::default()
            };
            let mut u0 = m.steady_state();
            u0[1] += 0.01;
            let mut e = Expo::new(&m).unwrap();
            let mut u = u0.clone();
            e.run(&m, Phase::Cutting, &mut u, 0.0, 100.0, &opts)
                .unwrap();
            let st = e.stats;
            let warm = time_ms(21, || {
                let mut u = u0.clone();
                e.run(&m, Phase::Cutting, &mut u, 0.0, 100.0, &opts)
                    .unwrap();
                std::hint::black_box(&u);
            });
            let cold = time_ms(5, || {
                let mut e = Expo::new(&m).unwrap();
                let mut u = u0.clone();
                e.run(&m, Phase::Cutting, &mut u, 0.0, 100.0, &opts)
                    .unwrap();
                std::hint::black_box(&u);
            });
            let dop = if with_dop && n <= 64 {
                let mut sim = Simulator::new(n);
                let o = SimOptions {
                    horizon: 100.0,
                    rtol,
                    until: Until::FirstStick,
                    ..SimOptions::default()
                };
                let p = Perturbation::speeds(0.01, 0.0);
                sim.run(&m, &p, &o, None).unwrap();
                time_ms(5, || {
                    std::hint::black_box(sim.run(&m, &p, &o, None).unwrap());
                })
            } else {
                f64::NAN
            };
            println!(
                "{n:>6} {rtol:>8.0e} {warm:>8.3} {cold:>8.2} {:>8} {:>8} {:>6} {:>9} {:>6} {dop:>10.2}",
                st.accepted, st.rejected, st.newton_iterations, st.jacobians, st.levels_built
            );
        }
    }
}
