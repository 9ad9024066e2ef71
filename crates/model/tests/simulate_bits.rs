//! Bit-for-bit regression of the simulator (issue 3, speed work): every event time, the
//! final state, the phase and the work counters of a set of runs must stay exactly as
//! recorded before the exact optimisations (event-probe skipping, AVX2 dispatch). Any
//! change of rounding anywhere in the stepper or the right-hand side shows up here.
//! `SIMULATE_BITS_PRINT=1` prints the fingerprints instead of checking them.

use drillsweep_model::integrate::set_wide_vectors;
use drillsweep_model::simulate::*;
use drillsweep_model::{Model, Params};

/// FNV-1a over 64-bit words.
struct Fnv(u64);
impl Fnv {
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

fn fingerprint(w0: f64, omega0: f64, n: usize, horizon: f64, rtol: f64, dv: f64) -> (u64, usize) {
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
        horizon,
        rtol,
        ..SimOptions::default()
    };
    let r = sim
        .run(&m, &Perturbation::speeds(dv, 0.0), &o, None)
        .unwrap();
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for e in sim.events() {
        h.word(e.kind as u64);
        h.word(e.t.to_bits());
    }
    for &v in sim.state() {
        h.word(v.to_bits());
    }
    h.word(r.termination.t().to_bits());
    h.word(r.final_phase as u64);
    h.word(r.stats.accepted);
    h.word(r.stats.rejected);
    h.word(r.stats.rhs_calls);
    (h.0, sim.events().len())
}

/// (W0 N, Omega0 rad/s, N, horizon s, rtol, dv m/s, fingerprint, number of events).
type Case = (f64, f64, usize, f64, f64, f64, u64, usize);

#[test]
fn simulations_are_bit_identical_to_the_recorded_ones() {
    // (W0 N, Omega0 rad/s, N, horizon s, rtol, dv m/s, fingerprint, number of events)
    #[rustfmt::skip]
    let cases: &[Case] = &[
        (30e3, 4.0, 16, 100.0, 1e-8, 0.01, 0x2d03139760dfb24d, 3),
        (30e3, 4.0, 16, 100.0, 1e-10, 0.01, 0x3792047f37757ade, 3),
        (30e3, 4.0, 4, 100.0, 1e-8, 0.01, 0xe17f516e30960c8d, 3),
        (30e3, 4.0, 32, 100.0, 1e-8, 0.01, 0x49fb5a65acf5f7e8, 3),
        (20e3, 31.416, 16, 100.0, 1e-8, 0.01, 0x79d55c8a6898ec1d, 0),
        (20e3, 31.416, 4, 100.0, 1e-8, 0.01, 0x882c6b3da189a283, 0),
        (20e3, 31.416, 32, 10.0, 1e-8, 0.01, 0x9377f88140efed9f, 0),
        (20e3, 9.425, 8, 20.0, 1e-8, 0.01, 0xb67638ff11da3164, 0),
        (40e3, 9.425, 16, 100.0, 1e-8, 0.01, 0xd24f5ba2b4e7aca5, 0),
        (40e3, 31.416, 16, 100.0, 1e-8, 0.01, 0x02918d6f522a3321, 0),
        (10e3, 31.416, 16, 100.0, 1e-8, 0.01, 0x877ef190c2dca912, 0),
        (30e3, 15.708, 16, 100.0, 1e-8, 0.01, 0xd832aa04a8284589, 0),
        (20e3, 31.416, 16, 100.0, 1e-8, 0.3, 0x291464ea153e7856, 0),
        (30e3, 9.425, 16, 100.0, 1e-8, 0.3, 0x5359f2058435be87, 1),
        (20e3, 31.416, 8, 100.0, 1e-8, 0.3, 0x89ec1ab5c093e00d, 0),
    ];
    let print = std::env::var_os("SIMULATE_BITS_PRINT").is_some();
    // Both the AVX2 copies of the stepper and the rhs (where the CPU has AVX2) and the
    // baseline x86-64 code; the switch is process-wide, and this is the only test here.
    for wide in [true, false] {
        set_wide_vectors(wide);
        for &(w0, om, n, hz, rtol, dv, want, n_ev) in cases {
            let (got, ev) = fingerprint(w0, om, n, hz, rtol, dv);
            if print {
                println!("({w0:?}, {om:?}, {n}, {hz:?}, {rtol:?}, {dv:?}, {got:#018x}, {ev}),");
            } else {
                assert_eq!(
                    (got, ev),
                    (want, n_ev),
                    "W0 {w0} Omega0 {om} N {n} horizon {hz} rtol {rtol} dv {dv} wide {wide}"
                );
            }
        }
    }
    set_wide_vectors(true);
}
