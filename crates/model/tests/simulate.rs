//! Simulation of the switched system: reference event times, their
//! convergence with the tolerance, an independent check against the linearised delay
//! equation (method of steps), grazing, failures and the eigenvector perturbation.

use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::integrate::Method;
use drillsweep_model::simulate::*;
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::system::{Phase, A1, THETA, W, X};
use drillsweep_model::Model;

fn model(w0: f64, omega0: f64, n: usize) -> Model {
    Model::at(w0, omega0, n).unwrap()
}

/// Method of steps for the linearised delay equation of docs/model.md section 4, in
/// deviations from the steady state, classical RK4 with `m` steps per delay.
struct Dde {
    mass: f64,
    c_a: f64,
    ka: f64,
    inertia: f64,
    c_t: f64,
    kt: f64,
    k_c: f64,
    k_q: f64,
    lead: f64,
    tau0: f64,
}

impl Dde {
    fn new(m: &Model) -> Self {
        let p = &m.params;
        let d = &m.derived;
        Dde {
            mass: p.mass,
            c_a: d.c_a,
            ka: p.ka,
            inertia: p.inertia,
            c_t: d.c_t,
            kt: p.kt,
            k_c: p.zeta * p.eps * p.a * p.blades,
            k_q: p.eps * p.a * p.a * p.blades / 2.0,
            lead: d.d0 / (2.0 * std::f64::consts::PI),
            tau0: d.tau0,
        }
    }
    /// (x'', theta'') from the present (x, v, theta, w) and the delayed x, theta.
    fn accel(&self, z: [f64; 4], xd: f64, thd: f64) -> (f64, f64) {
        let chip = z[0] - xd - self.lead * (z[2] - thd);
        (
            -(self.c_a * z[1] + self.ka * z[0] + self.k_c * chip) / self.mass,
            -(self.c_t * z[3] + self.kt * z[2] + self.k_q * chip) / self.inertia,
        )
    }
    /// Solves on [0, t_end] with zero history and z(0) = z0; returns the grid (t_k, z_k).
    fn solve(&self, z0: [f64; 4], m: usize, t_end: f64) -> (f64, Vec<[f64; 4]>) {
        let h = self.tau0 / m as f64;
        let steps = (t_end / h).ceil() as usize;
        let mut zs = vec![z0];
        // Delayed (x, theta) at t_k - tau0 + c h, c in {0, 1/2, 1}.
        let delayed = |zs: &Vec<[f64; 4]>, k: usize, c: usize| -> (f64, f64) {
            if k < m {
                return (0.0, 0.0);
            }
            let j = k - m;
            match c {
                0 => (zs[j][0], zs[j][2]),
                2 => (zs[j + 1][0], zs[j + 1][2]),
                _ => {
                    let (a, b) = (zs[j], zs[j + 1]);
                    (
                        0.5 * (a[0] + b[0]) + h / 8.0 * (a[1] - b[1]),
                        0.5 * (a[2] + b[2]) + h / 8.0 * (a[3] - b[3]),
                    )
                }
            }
        };
        let f = |z: [f64; 4], d: (f64, f64)| -> [f64; 4] {
            let (ax, at) = self.accel(z, d.0, d.1);
            [z[1], ax, z[3], at]
        };
        let add = |z: [f64; 4], k: [f64; 4], s: f64| -> [f64; 4] {
            [
                z[0] + s * k[0],
                z[1] + s * k[1],
                z[2] + s * k[2],
                z[3] + s * k[3],
            ]
        };
        for k in 0..steps {
            let z = zs[k];
            let (d0, d1, d2) = (delayed(&zs, k, 0), delayed(&zs, k, 1), delayed(&zs, k, 2));
            let k1 = f(z, d0);
            let k2 = f(add(z, k1, h / 2.0), d1);
            let k3 = f(add(z, k2, h / 2.0), d1);
            let k4 = f(add(z, k3, h), d2);
            let mut zn = z;
            for i in 0..4 {
                zn[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            zs.push(zn);
        }
        (h, zs)
    }
}

fn reference_run_with(
    sim: &mut Simulator,
    m: &Model,
    rtol: f64,
    method: Method,
) -> (SimResult, Vec<SimEvent>) {
    let o = SimOptions {
        rtol,
        horizon: 5.0,
        method,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let r = sim
        .run(m, &Perturbation::speeds(0.01, 0.0), &o, None)
        .unwrap();
    (r, sim.events().to_vec())
}

/// The reference run: W0 = 30 kN, Omega0 = 4 rad/s, N = 16, dv = 0.01 m/s.
const REF_TIMES: [(EventKind, f64); 3] = [
    (EventKind::Bounce, 0.858143),
    (EventKind::Recontact, 1.066475),
    (EventKind::Stick, 1.153636),
];

#[test]
fn event_times_match_the_reference_values() {
    for method in [Method::default(), Method::Expo] {
        event_times_match_the_reference_values_with(method);
    }
}

fn event_times_match_the_reference_values_with(method: Method) {
    let m = model(30e3, 4.0, 16);
    let mut sim = Simulator::new(16);
    let (r, ev) = reference_run_with(&mut sim, &m, 1e-10, method);
    assert_eq!(ev.len(), 3, "{ev:?}");
    for (e, &(kind, t)) in ev.iter().zip(&REF_TIMES) {
        assert_eq!(e.kind, kind);
        assert!(
            (e.t - t).abs() <= 1e-6,
            "{kind:?}: {} vs {t} ({:.2e})",
            e.t,
            e.t - t
        );
    }
    assert_eq!(r.outcome, Outcome::BounceFirst);
    assert_eq!(r.first_bounce, Some(ev[0].t));
    assert_eq!(r.first_stick, Some(ev[2].t));
    assert_eq!(r.termination, SimTermination::Stick { t: ev[2].t });
    assert_eq!(r.termination.as_str(), "stick");
    assert_eq!(r.stats.events, 3);
    // The run ends on the stick: the bit speed there is zero to the event tolerance.
    let bit_speed = m.bit_speed(sim.state());
    assert!(bit_speed.abs() < 1e-8 && bit_speed <= 0.0, "{bit_speed}");
    assert_eq!(r.final_phase, Phase::Cutting);
}

#[test]
fn event_times_converge_as_rtol_tightens() {
    // Each method with the slope of its step count: rtol^(-1/5) for 5(4), rtol^(-1/8)
    // for 8(5,3).
    // The exponential method: its steps (in both clocks) grow like rtol^(-0.075) here:
    // rtol^(-1/5) from its step doubling, and a part that does not grow (the steps that
    // approach the events, the time clock near the stick).
    for (method, slopes) in [
        (Method::Dopri5, 0.15..=0.25),
        (Method::Dop853, 0.09..=0.16),
        (Method::Expo, 0.05..=0.2),
    ] {
        println!("-- {}", method.as_str());
        event_times_converge(method, slopes);
    }
}

fn event_times_converge(method: Method, step_slopes: std::ops::RangeInclusive<f64>) {
    let m = model(30e3, 4.0, 16);
    let mut sim = Simulator::new(16);
    let (_, reference) = reference_run_with(&mut sim, &m, 1e-13, method);
    let (_, check) = reference_run_with(&mut sim, &m, 1e-14, method);
    for (a, b) in reference.iter().zip(&check) {
        assert!(
            (a.t - b.t).abs() < 1e-11,
            "reference not converged: {a:?} {b:?}"
        );
    }
    let rtols: Vec<f64> = (6..=11).map(|k| 10f64.powi(-k)).collect();
    let mut errs = vec![Vec::new(); 3];
    let mut steps = Vec::new();
    for &rtol in &rtols {
        let (r, ev) = reference_run_with(&mut sim, &m, rtol, method);
        assert_eq!(ev.len(), 3);
        steps.push(r.stats.accepted as f64);
        for k in 0..3 {
            assert_eq!(ev[k].kind, reference[k].kind);
            errs[k].push((ev[k].t - reference[k].t).abs().max(1e-16));
        }
    }
    // Least-squares slope of log10(error) against log10(rtol).
    let slope = |ys: &[f64]| {
        let xs: Vec<f64> = rtols.iter().map(|r| r.log10()).collect();
        let ys: Vec<f64> = ys.iter().map(|y| y.log10()).collect();
        let n = xs.len() as f64;
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
        sxy / sxx
    };
    println!("rtol      bounce_err  recontact_err  stick_err  steps");
    for i in 0..rtols.len() {
        println!(
            "{:<8.0e}  {:<10.2e}  {:<13.2e}  {:<9.2e}  {}",
            rtols[i], errs[0][i], errs[1][i], errs[2][i], steps[i]
        );
    }
    for (k, e) in errs.iter().enumerate() {
        let s = slope(e);
        println!("{:?}: error ~ rtol^{s:.2}", reference[k].kind);
        // Tolerance proportionality: the error falls at least like rtol^0.8.
        assert!(s >= 0.8, "{:?}: slope {s:.2} ({e:?})", reference[k].kind);
        assert!(e[e.len() - 1] < 1e-10, "{e:?}");
    }
    // A method of order p: steps grow like rtol^(-1/p).
    let step_slope = -slope(&steps);
    println!("steps ~ rtol^-{step_slope:.3}");
    assert!(step_slopes.contains(&step_slope), "{step_slope}");
}

/// Compares the Galerkin simulation (nonlinear, N modes) after a kick dv = 1e-6 V0 with
/// the method-of-steps solution of the linearised delay equation, while the deviation
/// stays below 1e-3 c0 (so that the nonlinear terms are below 1e-3 of the linear
/// ones). Returns the largest error relative to the running envelope
/// `max(|x|, a |theta|)`, and the self-error of the delay-equation solution (m vs 2m).
fn dde_gap(w0: f64, omega0: f64, n: usize, t_end: f64) -> (f64, f64, f64) {
    dde_gap_with(Method::default(), w0, omega0, n, t_end)
}

fn dde_gap_with(method: Method, w0: f64, omega0: f64, n: usize, t_end: f64) -> (f64, f64, f64) {
    let m = model(w0, omega0, n);
    let d = m.derived;
    let a = m.params.a;
    let dv = 1e-6 * d.v0;
    let dde = Dde::new(&m);
    let steps_per_delay = 200;
    let (h, zs) = dde.solve([0.0, dv, 0.0, 0.0], steps_per_delay, t_end);
    let (_, zs2) = dde.solve([0.0, dv, 0.0, 0.0], 2 * steps_per_delay, t_end);
    let stride = 4;
    let o = SimOptions {
        rtol: 1e-12,
        horizon: t_end,
        sample_dt: Some(h * stride as f64),
        until: Until::FirstStick,
        method,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(n);
    let mut tr = Trajectory::default();
    let r = sim
        .run(&m, &Perturbation::speeds(dv, 0.0), &o, Some(&mut tr))
        .unwrap();
    let (mut env, mut worst, mut worst_self, mut t_last) = (0.0f64, 0.0f64, 0.0f64, 0.0);
    for k in 0..tr.len() {
        let g = k * stride;
        if g >= zs.len() {
            break;
        }
        let (z, z2) = (zs[g], zs2[2 * g]);
        env = env.max(z[0].abs()).max(a * z[2].abs());
        if env > 1e-3 * d.c0 {
            break;
        }
        let u = tr.sample(k);
        assert_eq!(
            tr.phase[k],
            Phase::Cutting,
            "contact lost inside the window"
        );
        let e = (u[X] - z[0])
            .abs()
            .max(a * (u[THETA] - d.phi_s - z[2]).abs());
        worst = worst.max(e / env.max(1e-300));
        let e2 = (z2[0] - z[0]).abs().max(a * (z2[2] - z[2]).abs());
        worst_self = worst_self.max(e2 / env.max(1e-300));
        t_last = tr.t[k];
    }
    assert!(r.first_bounce.is_none_or(|t| t > t_last));
    (worst, worst_self, t_last)
}

#[test]
fn dde_sign_conventions_match_charmat() {
    // An exponential solution at a root of det Delta, with its null vector, must satisfy
    // the delay equation as written in `Dde::accel` (real and imaginary parts apart,
    // since the equation is linear with real coefficients).
    for &(w0, om) in &[(30e3, 4.0), (30e3, 9.425), (20e3, 31.416)] {
        let m = model(w0, om, 16);
        let mut ws = Workspace::new(16);
        let s = ws.analyze(&m, &StabilityOptions::default());
        let root = s.rightmost.unwrap();
        let l = C64::new(root.re, root.im);
        let (xa, ta) = CharMatrix::new(&m).null_vector(l);
        let dde = Dde::new(&m);
        let t = 0.3;
        let e = (l * t).exp();
        let ed = (l * (t - dde.tau0)).exp();
        let (x, v, th, w) = (xa * e, xa * l * e, ta * e, ta * l * e);
        let (xd, thd) = (xa * ed, ta * ed);
        let re = dde.accel([x.re, v.re, th.re, w.re], xd.re, thd.re);
        let im = dde.accel([x.im, v.im, th.im, w.im], xd.im, thd.im);
        let (ax, at) = (xa * l * l * e, ta * l * l * e);
        let sx = ax.norm() + (dde.ka / dde.mass) * x.norm();
        let st = at.norm() + (dde.kt / dde.inertia) * th.norm();
        assert!(
            (C64::new(re.0, im.0) - ax).norm() < 1e-9 * sx,
            "{w0} {om}: x row"
        );
        assert!(
            (C64::new(re.1, im.1) - at).norm() < 1e-9 * st,
            "{w0} {om}: theta row"
        );
    }
}

#[test]
fn galerkin_matches_delay_equation_until_contact_loss() {
    // Unstable point (rightmost root 3.59 +/- 19.03 i): up to |deviation| = 1e-3 c0.
    let (e16, s16, _) = dde_gap(30e3, 4.0, 16, 3.0);
    let (e32, s32, t32) = dde_gap(30e3, 4.0, 32, 3.0);
    println!("30 kN, 4 rad/s: N=16 {e16:.2e}, N=32 {e32:.2e} up to t = {t32:.3} s (DDE self-error {s32:.1e})");
    assert!(s16 < 1e-6 && s32 < 1e-6, "method of steps not converged");
    assert!(t32 > 2.0, "window {t32}");
    assert!(e32 < 1e-2, "N = 32: relative error {e32:.3e}");
    // Galerkin convergence ~ N^-2: doubling N divides the error by about 4.
    assert!(e16 / e32 > 3.0, "N=16 {e16:.3e}, N=32 {e32:.3e}");
    // Stable point (rightmost root -0.052 +/- 2.19 i): contact is never lost.
    let (f16, _, _) = dde_gap(30e3, 9.425, 16, 6.0);
    let (f32, g32, tf) = dde_gap(30e3, 9.425, 32, 6.0);
    println!("30 kN, 9.425 rad/s: N=16 {f16:.2e}, N=32 {f32:.2e} up to t = {tf:.3} s (DDE self-error {g32:.1e})");
    assert!(
        tf > 5.99 && f32 < 1e-3,
        "N = 32: relative error {f32:.3e} up to {tf}"
    );
    assert!(f16 / f32 > 3.0, "N=16 {f16:.3e}, N=32 {f32:.3e}");
}

#[test]
fn expo_matches_delay_equation_at_n32() {
    // The delay-equation check of the Galerkin model with the exponential integrator:
    // the same bounds as with dop853.
    let (e32, s32, t32) = dde_gap_with(Method::Expo, 30e3, 4.0, 32, 3.0);
    let (d32, _, _) = dde_gap(30e3, 4.0, 32, 3.0);
    println!("30 kN, 4 rad/s, N = 32: expo {e32:.2e}, dop853 {d32:.2e} up to t = {t32:.3} s");
    assert!(s32 < 1e-6 && t32 > 2.0);
    assert!(e32 < 1e-2, "N = 32: relative error {e32:.3e}");
    assert!(
        (e32 - d32).abs() < 1e-3 * d32,
        "expo {e32:e} vs dop853 {d32:e}"
    );
    let (f32, _, tf) = dde_gap_with(Method::Expo, 30e3, 9.425, 32, 6.0);
    assert!(
        tf > 5.99 && f32 < 1e-3,
        "N = 32: relative error {f32:.3e} up to {tf}"
    );
}

#[test]
fn grazing_contact_does_not_hang_or_chatter() {
    for method in [Method::Dopri5, Method::Dop853] {
        println!("-- {}", method.as_str());
        grazing_contact(method);
    }
}

fn grazing_contact(method: Method) {
    // A stable point where a kick dv above about 0.0275 m/s makes the bit lose contact
    // once around t = 0.434 s; bisect dv to the edge, where the contact only grazes.
    let m = model(30e3, 9.425, 16);
    let mut sim = Simulator::new(16);
    let o = SimOptions {
        horizon: 2.0,
        method,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let run = |sim: &mut Simulator, dv: f64| {
        let r = sim
            .run(&m, &Perturbation::speeds(dv, 0.0), &o, None)
            .unwrap();
        (r, sim.events().to_vec())
    };
    let (clear, _) = run(&mut sim, 0.02);
    assert_eq!(clear.outcome, Outcome::None);
    let (deep, _) = run(&mut sim, 0.04);
    assert_eq!(deep.outcome, Outcome::BounceFirst);
    let (mut lo, mut hi) = (0.02, 0.04);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if run(&mut sim, mid).0.first_bounce.is_some() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // Adjacent f64 values of dv on either side of the edge.
    let (r_lo, ev_lo) = run(&mut sim, lo);
    let (r_hi, ev_hi) = run(&mut sim, hi);
    println!("edge dv = {lo:.17} / {hi:.17}: {:?} {ev_hi:?}", r_hi.stats);
    for (r, ev) in [(&r_lo, &ev_lo), (&r_hi, &ev_hi)] {
        assert_eq!(r.termination, SimTermination::ReachedHorizon { t: 2.0 });
        // No chatter: at most one short excursion, and it is a bounce then a re-contact.
        assert!(ev.is_empty() || ev.len() == 2, "{ev:?}");
        if ev.len() == 2 {
            assert_eq!(
                (ev[0].kind, ev[1].kind),
                (EventKind::Bounce, EventKind::Recontact)
            );
            assert!(ev[1].t - ev[0].t < 1e-3 && ev[1].t > ev[0].t, "{ev:?}");
        }
        // No hang: about the cost of the run that never comes near the surface.
        let attempts = r.stats.accepted + r.stats.rejected;
        let base = clear.stats.accepted + clear.stats.rejected;
        assert!(
            attempts < base + base / 2,
            "{:?} vs {:?}",
            r.stats,
            clear.stats
        );
    }
    assert!(ev_lo.is_empty() && ev_hi.len() == 2);
    // The undetected side really is a graze: the contact function never goes deeper
    // than 1e-5 c0 below zero (dense samples every microsecond around the touch).
    let o_fine = SimOptions {
        horizon: 0.5,
        sample_dt: Some(1e-6),
        method,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let mut tr = Trajectory::default();
    sim.run(&m, &Perturbation::speeds(lo, 0.0), &o_fine, Some(&mut tr))
        .unwrap();
    let gmin = (0..tr.len())
        .map(|k| Model::contact(tr.sample(k)))
        .fold(f64::INFINITY, f64::min);
    println!(
        "min g_c at the undetected edge: {gmin:.3e} m = {:.2e} c0",
        gmin / m.derived.c0
    );
    assert!(
        gmin > -1e-5 * m.derived.c0 && gmin < 1e-5 * m.derived.c0,
        "{gmin}"
    );
}

#[test]
fn non_finite_state_is_a_value() {
    let m = model(30e3, 9.425, 8);
    let mut sim = Simulator::new(8);
    // Finite, but C_a * v overflows in the right-hand side.
    let r = sim
        .run(
            &m,
            &Perturbation::speeds(1e306, 0.0),
            &SimOptions {
                until: Until::FirstStick,
                ..SimOptions::default()
            },
            None,
        )
        .unwrap();
    assert_eq!(r.termination, SimTermination::NonFinite { t: 0.0 });
    assert_eq!(r.termination.as_str(), "non_finite");
    assert_eq!(r.outcome, Outcome::Failed);
    assert!(sim.state().iter().all(|v| v.is_finite()));
    // A step budget that runs out is a failure too, with the time reached.
    let o = SimOptions {
        max_steps: 10,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let r = sim
        .run(&m, &Perturbation::speeds(0.01, 0.0), &o, None)
        .unwrap();
    assert!(
        matches!(r.termination, SimTermination::MaxSteps { t } if t > 0.0 && t < 1.0),
        "{r:?}"
    );
    assert_eq!(
        (r.outcome, r.termination.as_str()),
        (Outcome::Failed, "max_steps")
    );
    // Transport so fast that no step is small enough.
    let r = sim
        .run(
            &m,
            &Perturbation::speeds(0.0, 1e20),
            &SimOptions {
                until: Until::FirstStick,
                ..SimOptions::default()
            },
            None,
        )
        .unwrap();
    assert!(
        matches!(r.termination, SimTermination::StepTooSmall { .. }),
        "{r:?}"
    );
    assert_eq!(r.outcome, Outcome::Failed);
    // Bad input is an error naming the field, never a panic or a NaN run.
    let e = sim
        .run(
            &m,
            &Perturbation::speeds(f64::INFINITY, 0.0),
            &SimOptions {
                until: Until::FirstStick,
                ..SimOptions::default()
            },
            None,
        )
        .unwrap_err();
    assert!(e.to_string().contains("`dv` = inf"), "{e}");
    let e = sim
        .run(
            &m,
            &Perturbation::speeds(0.0, -10.0),
            &SimOptions {
                until: Until::FirstStick,
                ..SimOptions::default()
            },
            None,
        )
        .unwrap_err();
    assert!(matches!(e, SimError::NoInitialRotation { .. }), "{e}");
    let e = Simulator::new(4)
        .run(
            &m,
            &Perturbation::speeds(0.0, 0.0),
            &SimOptions {
                until: Until::FirstStick,
                ..SimOptions::default()
            },
            None,
        )
        .unwrap_err();
    assert!(matches!(
        e,
        SimError::ModesMismatch {
            simulator: 4,
            model: 8
        }
    ));
}

#[test]
fn eigenvector_perturbation_has_the_requested_scale_and_direction() {
    let n = 16;
    let m = model(30e3, 4.0, n);
    let (a, c0, phi_s) = (m.params.a, m.derived.c0, m.derived.phi_s);
    let mut sim = Simulator::new(n);
    let dim = m.dim();
    let mut u = vec![0.0; dim];
    for amp in [1e-4, -3e-2, 3e-2] {
        sim.initial_state(&m, &Perturbation::Eigenvector { amplitude: amp }, &mut u)
            .unwrap();
        let dx = u[X];
        let dth = u[THETA] - phi_s;
        let big = dx.abs().max(a * dth.abs());
        // To round-off: theta = phi_s + dtheta is stored in one f64 (ulp of phi_s).
        let roundoff = 1e-14 * c0 + 2.0 * a * f64::EPSILON * phi_s.abs();
        assert!(
            (big - amp.abs() * c0).abs() <= roundoff,
            "{big} vs {}",
            amp.abs() * c0
        );
        // The phase convention: the larger of x, a theta is real with amplitude's sign.
        let lead = if dx.abs() >= a * dth.abs() {
            dx
        } else {
            a * dth
        };
        assert_eq!(lead.signum(), amp.signum());
    }
    // Dynamics: a small multiple of Re(z) evolves as Re(c z e^{lambda t}) with the
    // Galerkin eigenvalue lambda, i.e. it is the leading mode and nothing else.
    let mut ws = Workspace::new(n);
    let s = ws.analyze(&m, &StabilityOptions::default());
    let root = s.rightmost.unwrap();
    let (mut re, mut im) = (vec![0.0; dim], vec![0.0; dim]);
    assert!(ws.eigenvector(&root, &mut re, &mut im));
    // Recover the complex factor c with dev = Re(c z) from the x and theta components
    // (at a large amplitude, so that the round-off of phi_s + dtheta is negligible).
    let big_amp = 1e-2;
    sim.initial_state(
        &m,
        &Perturbation::Eigenvector { amplitude: big_amp },
        &mut u,
    )
    .unwrap();
    let mut u_s = vec![0.0; dim];
    m.steady_state_into(&mut u_s);
    let (zx, zt) = (C64::new(re[X], im[X]), C64::new(re[THETA], im[THETA]));
    let (px, pt) = (u[X] - u_s[X], u[THETA] - u_s[THETA]);
    // Re(c zx) = px, Re(c zt) = pt: two real equations for c = cr + i ci.
    let det = zx.re * (-zt.im) - (-zx.im) * zt.re;
    let cr = (px * (-zt.im) - (-zx.im) * pt) / det;
    let ci = (zx.re * pt - px * zt.re) / det;
    let c_big = C64::new(cr, ci);
    // Every component, surface included, is Re(c z_i).
    for i in 0..dim {
        let cz = c_big * C64::new(re[i], im[i]);
        let tol = 1e-9 * cz.norm() + 4.0 * f64::EPSILON * u_s[i].abs();
        assert!(
            (u[i] - u_s[i] - cz.re).abs() <= tol,
            "component {i}: {} vs {}",
            u[i] - u_s[i],
            cz.re
        );
    }
    let amp = 1e-6;
    let c = c_big * (amp / big_amp);
    let lambda = C64::new(root.galerkin_re, root.galerkin_im);
    // The deviation measured is the integration error plus the nonlinearity (~amp):
    // the tolerance must keep the former below 1e-5 of a 1e-6 c0 perturbation.
    // Measured with dop853 (the default): 4.6e-7 at rtol 1e-13, but 1.4e-5 at 1e-12,
    // where it takes 13 steps at the stability limit of the surface modes (dopri5: 49
    // steps and 1.0e-6 at 1e-12).
    let o = SimOptions {
        rtol: 1e-13,
        horizon: 0.5,
        sample_dt: Some(0.01),
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let mut tr = Trajectory::default();
    let r = sim
        .run(
            &m,
            &Perturbation::Eigenvector { amplitude: amp },
            &o,
            Some(&mut tr),
        )
        .unwrap();
    assert_eq!(r.outcome, Outcome::None);
    let mut worst: f64 = 0.0;
    for k in 0..tr.len() {
        let e = (lambda * tr.t[k]).exp();
        let scale = amp * c0 * (root.galerkin_re * tr.t[k]).exp();
        let px = (c * zx * e).re;
        let pt = (c * zt * e).re;
        let uk = tr.sample(k);
        let err = (uk[X] - px).abs().max(a * (uk[THETA] - phi_s - pt).abs());
        worst = worst.max(err / scale);
    }
    println!(
        "eigenvector run: largest deviation from Re(c z e^(lambda t)) = {worst:.2e} (relative)"
    );
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn trajectory_samples_carry_phase_chip_and_bit_speed() {
    let m = model(30e3, 4.0, 16);
    let mut sim = Simulator::new(16);
    let dt = 0.001;
    let o = SimOptions {
        rtol: 1e-10,
        horizon: 5.0,
        sample_dt: Some(dt),
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let mut tr = Trajectory::default();
    let r = sim
        .run(&m, &Perturbation::speeds(0.01, 0.0), &o, Some(&mut tr))
        .unwrap();
    let ev = sim.events().to_vec();
    let (tb, tc, ts) = (ev[0].t, ev[1].t, ev[2].t);
    // Samples at exact multiples of dt up to the stick, not beyond.
    assert_eq!(tr.len(), (ts / dt).floor() as usize + 1);
    for k in 0..tr.len() {
        assert_eq!(tr.t[k], k as f64 * dt);
        let u = tr.sample(k);
        let gc = Model::contact(u);
        let expect = if tr.t[k] <= tb || tr.t[k] > tc {
            Phase::Cutting
        } else {
            Phase::Interrupted
        };
        assert_eq!(tr.phase[k], expect, "t = {}", tr.t[k]);
        assert_eq!(tr.chip[k], gc.max(0.0));
        assert_eq!(tr.bit_speed[k], m.params.omega0 + u[W]);
        // Contact function sign agrees with the phase (round-off at the events aside).
        match expect {
            Phase::Cutting | Phase::Stick => assert!(gc > -1e-12, "t = {}: {gc}", tr.t[k]),
            Phase::Interrupted => assert!(gc < 1e-12, "t = {}: {gc}", tr.t[k]),
        }
        assert!(u[A1].is_finite());
    }
    // The same run without a trajectory gives the same events and results; only the
    // work differs, by the continuous extensions that 8(5,3) builds for the samples.
    let r2 = sim
        .run(
            &m,
            &Perturbation::speeds(0.01, 0.0),
            &SimOptions {
                sample_dt: None,
                ..o
            },
            None,
        )
        .unwrap();
    let work = |r: &SimResult| SimStats {
        rhs_calls: 0,
        dense_builds: 0,
        ..r.stats
    };
    assert_eq!(
        SimResult {
            stats: work(&r),
            ..r
        },
        SimResult {
            stats: work(&r2),
            ..r2
        }
    );
    assert!(r.stats.rhs_calls >= r2.stats.rhs_calls);
    assert_eq!(sim.events(), &ev[..]);
    // A trajectory needs a sampling interval.
    let e = sim
        .run(
            &m,
            &Perturbation::speeds(0.01, 0.0),
            &SimOptions {
                sample_dt: None,
                ..o
            },
            Some(&mut tr),
        )
        .unwrap_err();
    assert!(matches!(
        e,
        SimError::Option {
            field: "sample_dt",
            ..
        }
    ));
}

/// Compares two runs event by event: same kinds in the same order, times within `tol`
/// (s); returns the largest time difference.
fn same_events(a: &[SimEvent], b: &[SimEvent], tol: f64, label: &str) -> f64 {
    assert_eq!(
        a.iter().map(|e| e.kind).collect::<Vec<_>>(),
        b.iter().map(|e| e.kind).collect::<Vec<_>>(),
        "{label}"
    );
    let mut worst: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        worst = worst.max((x.t - y.t).abs());
    }
    assert!(worst <= tol, "{label}: event times differ by {worst:.2e} s");
    worst
}

/// The continuous extension of the switching inputs from the observables chain
/// (`lazy_dense`, the default) is the full 7th-order extension up to rounding: on runs
/// with bounce, re-contact, stick, a grazing edge and none, both give the same events in
/// the same order at times within 1e-10 s (each is located to 1e-12 s on polynomials
/// that agree to rounding) and the same outcome; the full extension on every step
/// costs three right-hand sides per step, the chain builds it only at events.
#[test]
fn reduced_dense_output_gives_the_events_of_the_full_extension() {
    let cases = [
        (30e3, 4.0, 16, 0.01, 1e-8),
        (30e3, 4.0, 32, 0.01, 1e-10),
        (30e3, 4.0, 4, 0.01, 1e-6),
        (20e3, 31.416, 16, 0.3, 1e-6),
        (30e3, 9.425, 16, 0.3, 1e-8),
        (30e3, 9.425, 16, 0.02745757, 1e-8),
        (30e3, 9.425, 16, 0.0275, 1e-6),
        (40e3, 9.425, 16, 0.01, 1e-6),
        (10e3, 15.708, 8, 0.5, 1e-8),
        (60e3, 6.0, 16, 0.1, 1e-10),
        (50e3, 20.0, 24, 1.0, 1e-8),
    ];
    let mut saved = 0;
    let mut worst: f64 = 0.0;
    for (w0, om, n, dv, rtol) in cases {
        let m = model(w0, om, n);
        let mut sim = Simulator::new(n);
        let mut go = |lazy_dense: bool| {
            let o = SimOptions {
                horizon: 20.0,
                rtol,
                lazy_dense,
                until: Until::FirstStick,
                ..SimOptions::default()
            };
            let r = sim
                .run(&m, &Perturbation::speeds(dv, 0.0), &o, None)
                .unwrap();
            (r, sim.events().to_vec())
        };
        let (full, lazy) = (go(false), go(true));
        let label = format!("W0 {w0} Omega0 {om} N {n} dv {dv} rtol {rtol}");
        worst = worst.max(same_events(&lazy.1, &full.1, 1e-10, &label));
        assert_eq!(
            (lazy.0.outcome, lazy.0.termination.as_str()),
            (full.0.outcome, full.0.termination.as_str()),
            "{label}"
        );
        let (a, b) = (lazy.0.stats, full.0.stats);
        assert_eq!(
            a.dense_builds, a.events,
            "{label}: full builds only at events"
        );
        assert_eq!(b.dense_builds, b.accepted, "{label}");
        assert!(a.rhs_calls < b.rhs_calls, "{label}");
        saved += b.rhs_calls - a.rhs_calls;
    }
    println!("largest event-time difference {worst:.2e} s, {saved} right-hand sides saved");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// The chain's extension gives the events of the full extension on random points
    /// too (see the test above): the same sequence, the first event within 1e-11 s, and
    /// later times within the spread of equally valid computations. The two runs start
    /// to differ at the first event (each time is the end of a bracket of width
    /// `event_tol` on polynomials equal to rounding), and the dynamics amplify that along
    /// the run like any perturbation. How much they amplify it is measured on the point
    /// itself: the full extension run again with brackets of 2e-13 and 5e-13 s (equally
    /// valid placements of every event) spreads the later times by `spread`. The bound
    /// for the whole run is 5 % of the error against rtol 1e-13 plus four times that
    /// spread plus 1e-10 s: the chain must be no worse a computation than the full
    /// extension with another bracket. (Where the integration error is itself near the
    /// amplified rounding floor, as at rtol 1e-10 on a run of 30 bounces, the spread is
    /// what bounds the difference.)
    #[test]
    fn reduced_dense_output_gives_the_events_of_the_full_extension_on_random_points(
        w0 in 8e3f64..80e3,
        omega0 in 2.0f64..40.0,
        n in 4usize..24,
        dv in 0.001f64..0.5,
        rtol_exp in 6i32..11,
    ) {
        let m = model(w0, omega0, n);
        let mut sim = Simulator::new(n);
        let mut go = |lazy_dense: bool, rtol: f64, event_tol: f64| {
            let o = SimOptions {
                horizon: 5.0,
                rtol,
                lazy_dense,
                event_tol,
                until: Until::FirstStick,
                ..SimOptions::default()
            };
            let r = sim.run(&m, &Perturbation::speeds(dv, 0.0), &o, None).unwrap();
            (r.outcome, r.termination.as_str(), sim.events().to_vec())
        };
        let bracket = SimOptions::default().event_tol;
        let rtol = 10f64.powi(-rtol_exp);
        let (full, lazy) = (go(false, rtol, bracket), go(true, rtol, bracket));
        proptest::prop_assert_eq!((lazy.0, lazy.1), (full.0, full.1));
        let label = format!("{w0} {omega0} {n} {dv} {rtol_exp}");
        let largest = |a: &[SimEvent], b: &[SimEvent]| {
            if a.len() == b.len() {
                a.iter().zip(b).map(|(x, y)| (x.t - y.t).abs()).fold(0.0, f64::max)
            } else {
                f64::INFINITY
            }
        };
        let error = largest(&full.2, &go(true, 1e-13, bracket).2);
        let spread = [2e-13, 5e-13]
            .map(|tol| largest(&full.2, &go(false, rtol, tol).2))
            .into_iter()
            .fold(0.0, f64::max);
        same_events(&lazy.2, &full.2, 0.05 * error + 4.0 * spread + 1e-10, &label);
        if let (Some(a), Some(b)) = (lazy.2.first(), full.2.first()) {
            proptest::prop_assert!((a.t - b.t).abs() <= 1e-11, "{}: first event", label);
        }
    }
}
