//! The stick phase (docs/model.md section 7): the exact duration of a stick of a bit
//! that rests axially, continuity through every switch, no re-triggered stick at a slip,
//! and the event sequences of runs through several stick-slip cycles against an
//! independent reference (fixed-step RK4 with a brute-force event scan).

use drillsweep_model::simulate::*;
use drillsweep_model::system::{Phase, A1, THETA, V, W, X};
use drillsweep_model::{Model, Params};

fn long_run(horizon: f64, rtol: f64) -> SimOptions {
    SimOptions {
        horizon,
        rtol,
        until: Until::Horizon,
        ..SimOptions::default()
    }
}

#[test]
fn a_stick_of_a_bit_resting_axially_lasts_theta_plus_capacity_over_kt_over_omega0() {
    // A vanishing axial stiffness, so that a bit at rest axially (v = -V0) with the
    // weight balanced by the cutting force stays at rest: then the chip is constant
    // while stuck, and the stick ends when the wound-up string torque reaches the
    // capacity.
    let p = Params {
        w0: 60e3,
        omega0: 5.0,
        ka: 1e-9,
        ..Params::default()
    };
    let m = Model::with_modes(p, 16).unwrap();
    let d = &m.derived;
    let chip = (p.w0 - d.f_f) / d.k_cut;
    let capacity = d.k_torque * chip + d.t_f;
    let wound = 0.5; // rad of twist still to wind up
    let mut u = vec![0.0; m.dim()];
    u[X] = 0.0;
    u[V] = -d.v0;
    u[A1] = chip;
    u[THETA] = -capacity / p.kt + wound;
    u[W] = -p.omega0;
    let mut sim = Simulator::new(16);
    let opts = SimOptions {
        rtol: 1e-12,
        ..long_run(0.3, 1e-12)
    };
    let mut tr = Trajectory::default();
    let o = SimOptions {
        sample_dt: Some(1e-3),
        ..opts
    };
    sim.run_from(&m, &u, Phase::Stick, &o, Some(&mut tr))
        .unwrap();
    let ev = sim.events().to_vec();
    assert_eq!(ev[0].kind, EventKind::Slip, "{ev:?}");
    let exact = wound / p.omega0;
    assert!(
        (ev[0].t - exact).abs() < 1e-10,
        "slip at {} s, exact {exact} s",
        ev[0].t
    );
    // While stuck the bit speed is 0 exactly and the chip does not change.
    for k in 0..tr.len() {
        if tr.t[k] < ev[0].t {
            assert_eq!(tr.phase[k], Phase::Stick);
            assert_eq!(tr.bit_speed[k], 0.0);
            assert!((tr.chip[k] - chip).abs() < 1e-12 * chip, "{}", tr.chip[k]);
        }
    }
    // The slip does not re-trigger the stick: the bit turns again after it.
    assert!(
        ev.get(1).is_none_or(|e| e.t > ev[0].t + 1e-3),
        "no event right after the slip: {ev:?}"
    );
    let after = tr.t.iter().position(|&t| t > ev[0].t + 0.01).unwrap();
    assert_eq!(tr.phase[after], Phase::Cutting);
    assert!(tr.bit_speed[after] > 0.0);
}

#[test]
fn the_state_is_continuous_through_every_switch() {
    // Samples every 0.1 ms through stick-slip with bounces: no jump in any component
    // beyond what its derivative allows over one interval.
    let p = Params {
        w0: 60e3,
        omega0: 5.0,
        ..Params::default()
    };
    let m = Model::with_modes(p, 16).unwrap();
    let dt = 1e-4;
    let o = SimOptions {
        sample_dt: Some(dt),
        ..long_run(4.0, 1e-10)
    };
    let mut sim = Simulator::new(16);
    let mut tr = Trajectory::default();
    let r = sim
        .run(&m, &Perturbation::speeds(0.01, 0.0), &o, Some(&mut tr))
        .unwrap();
    assert!(matches!(
        r.termination,
        SimTermination::ReachedHorizon { .. }
    ));
    let kinds: Vec<EventKind> = sim.events().iter().map(|e| e.kind).collect();
    for k in [EventKind::Stick, EventKind::Slip, EventKind::Bounce] {
        assert!(kinds.contains(&k), "{kinds:?}");
    }
    let mut du = vec![0.0; m.dim()];
    for k in 1..tr.len() {
        let (a, b) = (tr.sample(k - 1), tr.sample(k));
        m.rhs(tr.phase[k - 1], a, &mut du);
        for j in [X, V, THETA, W, A1] {
            // Twice the larger rate at either end, over one interval, bounds the change.
            let mut db = vec![0.0; m.dim()];
            m.rhs(tr.phase[k], b, &mut db);
            let bound = 2.0 * dt * du[j].abs().max(db[j].abs()) + 1e-12;
            assert!(
                (b[j] - a[j]).abs() <= bound.max(1e-9 * a[j].abs()),
                "component {j} jumps at t = {}: {} -> {}",
                tr.t[k],
                a[j],
                b[j]
            );
        }
    }
}

/// An independent reference: classical RK4 at a fixed step `h` (s) with the phase rules
/// of docs/model.md section 7, events found by a sign change of the switching function
/// between steps and located by bisection of the step (each trial point a fresh RK4
/// sub-step from the step's start). Returns the first `n` events.
fn reference_events(m: &Model, u0: &[f64], h: f64, n: usize) -> Vec<(EventKind, f64)> {
    let dim = m.dim();
    let (p, d) = (&m.params, &m.derived);
    let rk4 = |phase: Phase, u: &[f64], h: f64| -> Vec<f64> {
        let f = |y: &[f64]| {
            let mut dy = vec![0.0; dim];
            m.rhs(phase, y, &mut dy);
            dy
        };
        let add = |y: &[f64], k: &[f64], s: f64| -> Vec<f64> {
            y.iter().zip(k).map(|(a, b)| a + s * b).collect()
        };
        let k1 = f(u);
        let k2 = f(&add(u, &k1, h / 2.0));
        let k3 = f(&add(u, &k2, h / 2.0));
        let k4 = f(&add(u, &k3, h));
        (0..dim)
            .map(|i| u[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect()
    };
    // The switching functions of a phase, each positive inside it.
    let g = |phase: Phase, u: &[f64]| -> [f64; 2] {
        let gc = u[A1] + u[X];
        match phase {
            Phase::Cutting => [gc, p.omega0 + u[W]],
            Phase::Interrupted => [-gc, p.omega0 + u[W]],
            Phase::Stick => [gc, p.kt * u[THETA] + d.k_torque * gc + d.t_f],
        }
    };
    let mut u = u0.to_vec();
    let mut phase = Phase::Cutting;
    let mut t = 0.0;
    let mut out = Vec::new();
    while out.len() < n {
        let next = rk4(phase, &u, h);
        let gn = g(phase, &next);
        let Some(i) = (0..2).find(|&i| gn[i] < 0.0) else {
            u = next;
            t += h;
            continue;
        };
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if g(phase, &rk4(phase, &u, mid))[i] < 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        u = rk4(phase, &u, hi);
        t += hi;
        let (kind, to) = match (phase, i) {
            (Phase::Cutting, 0) => (EventKind::Bounce, Phase::Interrupted),
            (Phase::Interrupted, 0) => (EventKind::Recontact, Phase::Cutting),
            (Phase::Stick, 0) => (EventKind::LiftOff, Phase::Interrupted),
            (Phase::Cutting, _) => (EventKind::Stick, Phase::Stick),
            (Phase::Stick, _) => (EventKind::Slip, Phase::Cutting),
            (Phase::Interrupted, _) => panic!("reverse rotation at {t}"),
        };
        if kind == EventKind::Stick {
            u[W] = -p.omega0;
        }
        out.push((kind, t));
        phase = to;
    }
    out
}

#[test]
fn event_sequences_through_stick_slip_match_an_independent_rk4_reference() {
    for (w0, omega0, dv) in [(60e3, 5.0, 0.01), (40e3, 2.0, 0.01), (70e3, 3.0, 0.05)] {
        let p = Params {
            w0,
            omega0,
            ..Params::default()
        };
        let m = Model::with_modes(p, 16).unwrap();
        let mut sim = Simulator::new(16);
        let pert = Perturbation::speeds(dv, 0.0);
        let mut u0 = vec![0.0; m.dim()];
        sim.initial_state(&m, &pert, &mut u0).unwrap();
        let reference = reference_events(&m, &u0, 2e-5, 12);
        let last = reference[11].1;
        sim.run(&m, &pert, &long_run(last + 0.5, 1e-12), None)
            .unwrap();
        let ev = sim.events();
        assert!(ev.len() >= 12, "{w0} N {omega0} rad/s: {ev:?}");
        for (k, (e, (kind, t))) in ev.iter().zip(&reference).enumerate() {
            assert_eq!(e.kind, *kind, "{w0} N {omega0} rad/s event {k}: {ev:?}");
            assert!(
                (e.t - t).abs() < 1e-6,
                "{w0} N {omega0} rad/s event {k} ({:?}): {} s vs reference {t} s",
                e.kind,
                e.t
            );
        }
    }
}

#[test]
fn until_first_stick_stops_where_the_long_run_sticks_first() {
    let p = Params {
        w0: 60e3,
        omega0: 5.0,
        ..Params::default()
    };
    let m = Model::with_modes(p, 16).unwrap();
    let pert = Perturbation::speeds(0.01, 0.0);
    let mut sim = Simulator::new(16);
    let first = sim
        .run(
            &m,
            &pert,
            &SimOptions {
                until: Until::FirstStick,
                ..long_run(20.0, 1e-8)
            },
            None,
        )
        .unwrap();
    let first_events = sim.events().to_vec();
    let long = sim.run(&m, &pert, &long_run(20.0, 1e-8), None).unwrap();
    assert!(matches!(first.termination, SimTermination::Stick { .. }));
    assert!(first.long_run.is_none());
    assert_eq!(long.outcome, first.outcome);
    assert_eq!(long.first_bounce, first.first_bounce);
    assert_eq!(long.first_stick, first.first_stick);
    assert_eq!(&sim.events()[..first_events.len()], &first_events[..]);
    let lr = long.long_run.unwrap();
    assert_eq!(lr.regime, Some(Regime::StickSlipAndBounce));
    assert_eq!(
        lr.decay_rate, None,
        "no oscillation decay to measure through events"
    );
    assert!(lr.n_stick > 0 && lr.n_bounce > 0);
    assert!(lr.stick_fraction > 0.0 && lr.air_fraction > 0.0);
    assert!(lr.stick_fraction + lr.air_fraction < 1.0);
    // A full stick-slip cycle: the bit stops (min speed 0), so severity = peak / 2.
    assert!(
        (lr.severity - lr.peak_speed_ratio / 2.0).abs() < 1e-12,
        "{lr:?}"
    );
    assert!(lr.peak_speed_ratio > 1.5, "{lr:?}");
}

#[test]
fn a_decaying_perturbation_is_steady_and_a_small_one_is_not_an_event() {
    // 20 kN at 9.425 rad/s: the steady state is stable.
    let p = Params {
        w0: 20e3,
        omega0: 9.425,
        ..Params::default()
    };
    let m = Model::with_modes(p, 16).unwrap();
    let mut sim = Simulator::new(16);
    let r = sim
        .run(
            &m,
            &Perturbation::speeds(0.01, 0.0),
            &long_run(60.0, 1e-8),
            None,
        )
        .unwrap();
    let lr = r.long_run.unwrap();
    assert_eq!(lr.regime, Some(Regime::Steady), "{lr:?}");
    assert_eq!((lr.n_bounce, lr.n_stick), (0, 0));
    assert_eq!((lr.stick_fraction, lr.air_fraction), (0.0, 0.0));
    assert!(lr.severity < 0.05, "{lr:?}");
    assert_eq!(lr.window_start, 30.0);
}

#[test]
fn the_work_of_the_weight_and_the_top_drive_equals_dissipation_plus_stored_energy() {
    // In absolute speeds X' = V0 + v (axial) and Phi' = Omega0 + w (bit), each phase's
    // equations times the speeds give
    //   W0 X' - K_a x V0 - K_t theta Omega0                     (weight, hook, top drive)
    //     = d/dt [m X'^2 / 2 + K_a x^2 / 2 + I Phi'^2 / 2 + K_t theta^2 / 2]   (stored)
    //       + C_a X'^2 + C_t Phi'^2 + F_bit X' + T_bit Phi'               (dissipated)
    // with the bit forces of the phase (none off the rock; while stuck Phi' = 0, so the
    // static torque does no work). Integrated by Simpson's rule over every pair of
    // sample intervals inside one phase, over a run through stick-slip and bounce, at
    // rtol 1e-11: measured 4.8e-11 of the work and loss.
    let p = Params {
        w0: 60e3,
        omega0: 5.0,
        ..Params::default()
    };
    let m = Model::with_modes(p, 16).unwrap();
    let d = &m.derived;
    let dt = 2e-5;
    let o = SimOptions {
        sample_dt: Some(dt),
        ..long_run(3.0, 1e-11)
    };
    let mut sim = Simulator::new(16);
    let mut tr = Trajectory::default();
    sim.run(&m, &Perturbation::speeds(0.01, 0.0), &o, Some(&mut tr))
        .unwrap();
    let kinds: Vec<EventKind> = sim.events().iter().map(|e| e.kind).collect();
    assert!(kinds.contains(&EventKind::Slip) && kinds.contains(&EventKind::Bounce));
    let stored = |u: &[f64]| {
        let (xs, ws) = (d.v0 + u[V], p.omega0 + u[W]);
        0.5 * (p.mass * xs * xs + p.ka * u[X] * u[X] + p.inertia * ws * ws)
            + 0.5 * p.kt * u[THETA] * u[THETA]
    };
    let balance = |u: &[f64], phase: Phase| {
        let (xs, ws) = (d.v0 + u[V], p.omega0 + u[W]);
        let chip = u[A1] + u[X];
        let (f_bit, t_bit) = match phase {
            Phase::Interrupted => (0.0, 0.0),
            _ => (d.k_cut * chip + d.f_f, d.k_torque * chip + d.t_f),
        };
        let t_bit = if phase == Phase::Stick { 0.0 } else { t_bit };
        let supplied = p.w0 * xs - p.ka * u[X] * d.v0 - p.kt * u[THETA] * p.omega0;
        let dissipated = d.c_a * xs * xs + d.c_t * ws * ws + f_bit * xs + t_bit * ws;
        (supplied, dissipated)
    };
    let (mut residual, mut scale, mut covered) = (0.0f64, 0.0f64, 0.0);
    let mut k = 0;
    while k + 2 < tr.len() {
        let ph = tr.phase[k];
        if tr.phase[k + 1] != ph || tr.phase[k + 2] != ph {
            k += 1;
            continue;
        }
        let (s0, d0) = balance(tr.sample(k), ph);
        let (s1, d1) = balance(tr.sample(k + 1), ph);
        let (s2, d2) = balance(tr.sample(k + 2), ph);
        let simpson = |a: f64, b: f64, c: f64| dt / 3.0 * (a + 4.0 * b + c);
        let (work, loss) = (simpson(s0, s1, s2), simpson(d0, d1, d2));
        let de = stored(tr.sample(k + 2)) - stored(tr.sample(k));
        residual += (work - loss - de).abs();
        scale += work.abs() + loss.abs();
        covered += 2.0 * dt;
        k += 2;
    }
    assert!(covered > 2.9, "the pairs cover {covered} s of 3");
    assert!(
        residual <= 1e-9 * scale,
        "energy residual {residual:e} J against {scale:e} J of work and loss"
    );
}

#[test]
fn the_decay_rate_of_a_settling_run_is_the_damping_of_its_least_damped_root() {
    use drillsweep_model::stability::{StabilityOptions, Workspace};
    // Stable steady states at three distances from the boundary; the run starts along
    // the leading eigenvector, so that one pair of roots sets the decay.
    for (w0, omega0) in [(20e3, 9.425), (45e3, 12.0), (40e3, 20.0)] {
        let p = Params {
            w0,
            omega0,
            ..Params::default()
        };
        let m = Model::with_modes(p, 16).unwrap();
        let st = Workspace::new(16).analyze(&m, &StabilityOptions::default());
        let sigma = st.spectral_abscissa;
        assert!(st.stable && sigma < 0.0, "{st:?}");
        let horizon = (4.0 / -sigma).clamp(20.0, 400.0);
        let r = Simulator::new(16)
            .run(
                &m,
                &Perturbation::Eigenvector { amplitude: 1e-3 },
                &long_run(horizon, 1e-10),
                None,
            )
            .unwrap();
        let lr = r.long_run.unwrap();
        assert_eq!(lr.regime, Some(Regime::Steady), "{lr:?}");
        let rate = lr.decay_rate.expect("a decay rate");
        assert!(
            (rate + sigma).abs() <= 0.03 * sigma.abs(),
            "W0 {w0}, Omega0 {omega0}: decay rate {rate} 1/s, least damped root {sigma} 1/s"
        );
    }
}
