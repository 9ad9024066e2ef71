//! Bit-for-bit regression of the simulator: every event time, the final state, the phase
//! and the work counters of a set of runs must stay exactly as recorded. Any change of
//! rounding anywhere in the stepper, the right-hand side or the event location shows up
//! here, and the AVX2 copies must give the same bits as the baseline code.
//! `SIMULATE_BITS_PRINT=1` prints the fingerprints instead of checking them.
//!
//! Recorded again when events became exact zeros of the step polynomials and the
//! cutting field smooth (unclipped chip): the runs with events changed (their event
//! times moved by up to a few 1e-8 s at rtol 1e-8, toward the rtol-1e-13 reference for
//! the post-bounce events), and three event-free dop853 runs changed only in
//! `rhs_calls` (the old lazy dense output built the full extension on steps near a
//! surface; the step sequences are the same). Every other run kept its bits: the
//! exact optimisations of the stepper and the right-hand side made with it changed no
//! result.

use drillsweep_model::integrate::{set_wide_vectors, Method};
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

fn fingerprint(
    method: Method,
    (w0, omega0, n, horizon, rtol, dv): (f64, f64, usize, f64, f64, f64),
) -> (u64, usize) {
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
        method,
        until: Until::FirstStick,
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

/// Dormand-Prince 5(4).
#[rustfmt::skip]
const DOPRI5: &[Case] = &[
    (30e3, 4.0, 16, 100.0, 1e-8, 0.01, 0xf58618d30bb60da1, 3),
    (30e3, 4.0, 16, 100.0, 1e-10, 0.01, 0x078a0188e7e5f12f, 3),
    (30e3, 4.0, 4, 100.0, 1e-8, 0.01, 0x09e7a67d6d9a7c12, 3),
    (30e3, 4.0, 32, 100.0, 1e-8, 0.01, 0x12337543dcc9c870, 3),
    (20e3, 31.416, 16, 100.0, 1e-8, 0.01, 0x79d55c8a6898ec1d, 0),
    (20e3, 31.416, 4, 100.0, 1e-8, 0.01, 0x882c6b3da189a283, 0),
    (20e3, 31.416, 32, 10.0, 1e-8, 0.01, 0x9377f88140efed9f, 0),
    (20e3, 9.425, 8, 20.0, 1e-8, 0.01, 0xb67638ff11da3164, 0),
    (40e3, 9.425, 16, 100.0, 1e-8, 0.01, 0xd24f5ba2b4e7aca5, 0),
    (40e3, 31.416, 16, 100.0, 1e-8, 0.01, 0x02918d6f522a3321, 0),
    (10e3, 31.416, 16, 100.0, 1e-8, 0.01, 0x877ef190c2dca912, 0),
    (30e3, 15.708, 16, 100.0, 1e-8, 0.01, 0xd832aa04a8284589, 0),
    (20e3, 31.416, 16, 100.0, 1e-8, 0.3, 0x291464ea153e7856, 0),
    (30e3, 9.425, 16, 100.0, 1e-8, 0.3, 0xdbd89a694a7762f3, 1),
    (20e3, 31.416, 8, 100.0, 1e-8, 0.3, 0x89ec1ab5c093e00d, 0),
];

/// Dormand-Prince 8(5,3).
#[rustfmt::skip]
const DOP853: &[Case] = &[
    (30000.0, 4.0, 16, 100.0, 1e-8, 0.01, 0xbe3131273228fa9e, 3),
    (30000.0, 4.0, 16, 100.0, 1e-10, 0.01, 0xfe7c4ae8670fa320, 3),
    (30000.0, 4.0, 4, 100.0, 1e-8, 0.01, 0x56e33aca970a3fd9, 3),
    (30000.0, 4.0, 32, 100.0, 1e-8, 0.01, 0x62b78d76c0e01ae0, 3),
    (20000.0, 31.416, 16, 100.0, 1e-8, 0.01, 0xfdb0be4b7619918a, 0),
    (20000.0, 31.416, 4, 100.0, 1e-8, 0.01, 0x6f13e7e2f08ce063, 0),
    (20000.0, 31.416, 32, 10.0, 1e-8, 0.01, 0x93d95c1786c0c191, 0),
    (20000.0, 9.425, 8, 20.0, 1e-8, 0.01, 0xc9ca30edc9f5db3b, 0),
    (40000.0, 9.425, 16, 100.0, 1e-8, 0.01, 0x2031c25d4e1aa495, 0),
    (40000.0, 31.416, 16, 100.0, 1e-8, 0.01, 0x263c60e2f0424efb, 0),
    (10000.0, 31.416, 16, 100.0, 1e-8, 0.01, 0xf690b72d423cee1d, 0),
    (30000.0, 15.708, 16, 100.0, 1e-8, 0.01, 0xe634c09445da6b64, 0),
    (20000.0, 31.416, 16, 100.0, 1e-8, 0.3, 0x2941fabd61ee7804, 0),
    (30000.0, 9.425, 16, 100.0, 1e-8, 0.3, 0xf750f8733f1e0de7, 1),
    (20000.0, 31.416, 8, 100.0, 1e-8, 0.3, 0xf96a7129e76bb08c, 0),
];

#[test]
fn simulations_are_bit_identical_to_the_recorded_ones() {
    let print = std::env::var_os("SIMULATE_BITS_PRINT").is_some();
    // Both the AVX2 copies of the stepper and the rhs (where the CPU has AVX2) and the
    // baseline x86-64 code; the switch is process-wide, and this is the only test here.
    for wide in [true, false] {
        set_wide_vectors(wide);
        for (method, cases) in [(Method::Dopri5, DOPRI5), (Method::Dop853, DOP853)] {
            for &(w0, om, n, hz, rtol, dv, want, n_ev) in cases {
                let (got, ev) = fingerprint(method, (w0, om, n, hz, rtol, dv));
                if print {
                    println!(
                        "{} ({w0:?}, {om:?}, {n}, {hz:?}, {rtol:?}, {dv:?}, {got:#018x}, {ev}),",
                        method.as_str()
                    );
                } else {
                    assert_eq!(
                        (got, ev),
                        (want, n_ev),
                        "{} W0 {w0} Omega0 {om} N {n} horizon {hz} rtol {rtol} dv {dv} wide {wide}",
                        method.as_str()
                    );
                }
            }
        }
    }
    set_wide_vectors(true);
}
