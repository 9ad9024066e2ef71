//! The criticality of the torsional Hopf point against direct integration of the
//! Galerkin model: the unstable cycle that the normal form predicts on the stable side
//! separates decaying from growing runs, and the amplitude drifts as the normal form says.

use drillsweep_model::boundary::{hopf_points, BoundaryOptions, Direction, PointKind};
use drillsweep_model::criticality::{hopf_normal_form, CriticalityOptions, HopfNormalForm};
use drillsweep_model::simulate::{SimOptions, Simulator, Trajectory, Until};
use drillsweep_model::stability::{RootKind, StabilityOptions, Workspace};
use drillsweep_model::system::{Phase, W};
use drillsweep_model::{Galerkin, Model, Params};
use std::sync::Arc;

fn torsional_point(omega0: f64) -> (f64, f64) {
    let g = Arc::new(Galerkin::new(16));
    let mut ws = Workspace::new(16);
    let opts = BoundaryOptions {
        w0_range: (10e3, 100e3),
        scan: 60,
        stability: StabilityOptions::default(),
        residual_tol: 1e-12,
    };
    let pts = hopf_points(&Params::default(), omega0, &g, &mut ws, &opts);
    let p = pts
        .iter()
        .find(|p| {
            p.direction == Direction::Destabilising
                && p.kind == PointKind::Hopf(RootKind::Torsional)
        })
        .unwrap();
    (p.w0, p.omega)
}

/// Half of max - min of w over a run of `window` s from `u`; returns it and the end state.
fn amplitude(sim: &mut Simulator, m: &Model, u: &[f64], window: f64) -> (f64, Vec<f64>) {
    let opts = SimOptions {
        horizon: window,
        rtol: 1e-10,
        sample_dt: Some(0.005),
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let mut tr = Trajectory::default();
    let r = sim
        .run_from(m, u, Phase::Cutting, &opts, Some(&mut tr))
        .unwrap();
    assert!(!r.termination.is_failure(), "{r:?}");
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..tr.len() {
        let w = tr.sample(k)[W];
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (0.5 * (hi - lo), sim.state().to_vec())
}

fn advance(sim: &mut Simulator, m: &Model, u: &[f64], t: f64) -> Vec<f64> {
    let opts = SimOptions {
        horizon: t,
        rtol: 1e-10,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let r = sim.run_from(m, u, Phase::Cutting, &opts, None).unwrap();
    assert!(!r.termination.is_failure(), "{r:?}");
    sim.state().to_vec()
}

/// Steady state plus the centre-manifold point of amplitude `a_w` (rad/s in w).
fn start(nf: &HopfNormalForm, m: &Model, a_w: f64) -> Vec<f64> {
    let l = &nf.lyapunov;
    let q_w = l.pair.q[W].norm();
    let r = a_w / (2.0 * q_w);
    let mut u = m.steady_state();
    for i in 0..u.len() {
        u[i] += 2.0 * r * l.pair.q[i].re + r * r * (l.w20[i].re + l.w11[i].re);
    }
    u
}

/// Subcritical, so the cycle is unstable and lives on the stable side: at
/// `W0 = W0_G - 20 N` (N = 16, `rtol` 1e-10), runs started on the centre manifold
/// (second order: `u0 + z q + conj(z q) + Re(w20 z^2) + w11 |z|^2`, `z` real) with the
/// bit-speed amplitude `f A_w`, `A_w = sqrt(k_w (W0 - W0_G))`, decay for `f = 0.99`
/// and grow for `f = 1.01`: the predicted amplitude is the separatrix to 1 %. (By
/// bisection, to +/- 6e-4, the separatrix is at `f = 1.0014` (12 rad/s) and `1.0002`
/// (20, 30 rad/s) at `W0 = 0.9995 W0*`, and at `1.012` and `1.0002` at `0.996 W0*`,
/// where `A_w` is 0.55 Omega0 (12 rad/s) .. 0.26 Omega0 (30 rad/s).)
///
/// Farther from the separatrix (`f = 0.9, 1.1`) the amplitude drifts as the
/// phase-averaged normal form `x' = 2 mu x (1 - x / A_w^2)`, `x = amplitude^2`,
/// `mu = alpha' (W0 - W0_G)`, integrated exactly, predicts: the change over 3 000 s
/// agrees within 5 % (measured 0.06 .. 1.0 %). This checks `alpha'` and `l1` apart.
#[test]
fn predicted_unstable_cycle_separates_decaying_from_growing_runs() {
    for omega0 in [12.0, 30.0] {
        let (w0s, oms) = torsional_point(omega0);
        let g = Arc::new(Galerkin::new(16));
        let (row, nf) = hopf_normal_form(
            &Params::default(),
            &g,
            omega0,
            w0s,
            oms,
            &CriticalityOptions::default(),
        )
        .unwrap();
        let nf = nf.unwrap();
        let delta = -20.0;
        let m = Model::new(
            Params {
                omega0,
                w0: row.w0 + delta,
                ..Params::default()
            },
            g.clone(),
        )
        .unwrap();
        let a_star = (row.k_w * delta).sqrt();
        let mu = row.alpha_prime * delta;
        let mut sim = Simulator::new(16);
        let (settle, window, span) = (100.0, 20.0, 3000.0);
        for f in [0.9, 0.99, 1.01, 1.1] {
            let u = start(&nf, &m, f * a_star);
            let u = advance(&mut sim, &m, &u, settle);
            let (a1, u) = amplitude(&mut sim, &m, &u, window);
            let u = advance(&mut sim, &m, &u, span - window);
            let (a2, _) = amplitude(&mut sim, &m, &u, window);
            let x_star = a_star * a_star;
            let x1 = a1 * a1;
            let x2 = x_star / (1.0 + (x_star / x1 - 1.0) * (-2.0 * mu * span).exp());
            let (got, want) = (a2 - a1, x2.sqrt() - a1);
            if f < 1.0 {
                assert!(a2 < a1, "f = {f} must decay: {a1} -> {a2}");
            } else {
                assert!(a2 > a1, "f = {f} must grow: {a1} -> {a2}");
            }
            if (f - 1.0_f64).abs() > 0.05 {
                assert!(
                    (got - want).abs() <= 0.05 * want.abs(),
                    "f = {f}: change {got} vs normal form {want}"
                );
            }
        }
    }
}
