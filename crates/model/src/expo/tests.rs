//! The exponential integrator against dop853 (a second method) on the switched model.

use super::run::StepEnd;
use super::*;
use crate::simulate::{state_scales, Perturbation, SimOptions, Simulator, Until};
use crate::{Model, Phase};

fn model(w0: f64, omega0: f64, n: usize) -> Model {
    Model::at(w0, omega0, n).unwrap()
}

/// dop853's state at `horizon` from the steady state with `dv` added (no event on the
/// way: the reference run's steady state is stable).
fn dop853(m: &Model, dv: f64, horizon: f64, rtol: f64) -> Vec<f64> {
    let mut sim = Simulator::new(m.modes());
    let opts = SimOptions {
        horizon,
        rtol,
        until: Until::Horizon,
        ..SimOptions::default()
    };
    let r = sim
        .run(m, &Perturbation::speeds(dv, 0.0), &opts, None)
        .unwrap();
    assert!(sim.events().is_empty(), "{:?}", r.termination);
    sim.state().to_vec()
}

fn expo(m: &Model, dv: f64, horizon: f64, opts: &ExpoOptions) -> (Vec<f64>, ExpoStats) {
    let mut u = m.steady_state();
    u[crate::system::V] += dv;
    let mut e = Expo::new(m).unwrap();
    e.run(m, Phase::Cutting, &mut u, 0.0, horizon, opts)
        .unwrap();
    (u, e.stats)
}

/// The largest error in units of each component's scale.
fn scaled_error(m: &Model, a: &[f64], b: &[f64]) -> f64 {
    let mut s = vec![0.0; a.len()];
    state_scales(m, &mut s);
    a.iter()
        .zip(b)
        .zip(&s)
        .map(|((x, y), s)| ((x - y) / s).abs())
        .fold(0.0, f64::max)
}

/// The largest error in units of each component's tolerance `rtol (scale + |u|)`.
fn tolerance_error(m: &Model, a: &[f64], b: &[f64], rtol: f64) -> f64 {
    let mut s = vec![0.0; a.len()];
    state_scales(m, &mut s);
    a.iter()
        .zip(b)
        .zip(&s)
        .map(|((x, y), s)| ((x - y) / (rtol * (s + y.abs()))).abs())
        .fold(0.0, f64::max)
}

#[test]
fn reference_run_agrees_with_dop853_to_the_tolerance() {
    for (n, rtols) in [
        (16, &[1e-8, 1e-10][..]),
        (32, &[1e-10][..]),
        (64, &[1e-10][..]),
    ] {
        let m = model(20e3, 31.416, n);
        let reference = dop853(&m, 0.01, 100.0, 1e-13);
        for &rtol in rtols {
            let opts = ExpoOptions {
                rtol,
                atol: rtol,
                ..ExpoOptions::default()
            };
            let (u, st) = expo(&m, 0.01, 100.0, &opts);
            let err = tolerance_error(&m, &u, &reference, rtol);
            eprintln!("N {n} rtol {rtol:e}: {err:.2e} of the tolerance, {st:?}");
            assert!(err < 1.0, "N {n} rtol {rtol:e}: {err:e} of the tolerance");
        }
    }
}

#[test]
fn fixed_step_error_falls_at_sixth_order_in_free_flight() {
    // Half a sector of free flight (30 kN, 4 rad/s, from dop853's state at 0.9 s, 0.04 s
    // after the bounce): the mechanics collocated alone, the surface driven by them.
    // In contact the surface transients feed back into the mechanics, and the node data
    // alias their ripple: there the fixed-step error is erratic in H at the 1e-8 level
    // (the step doubling of adaptive runs sees it).
    let m = model(30e3, 4.0, 16);
    let dop = SimOptions {
        horizon: 0.9,
        rtol: 1e-13,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let mut s = Simulator::new(16);
    s.run(&m, &Perturbation::speeds(0.01, 0.0), &dop, None)
        .unwrap();
    let u0 = s.state().to_vec();
    let mut errs = vec![];
    for h in [0.25, 0.125, 0.0625, 0.03125] {
        let mut e = Expo::new(&m).unwrap();
        // Tight tolerances only for the Newton iteration (the steps are fixed).
        let eo = ExpoOptions {
            fixed_sectors: Some(h),
            rtol: 1e-14,
            atol: 1e-14,
            ..ExpoOptions::default()
        };
        e.start(&m, Phase::Interrupted, &u0, 0.0, &eo, true)
            .unwrap();
        for _ in 0..(0.5 / h) as usize {
            assert_eq!(e.step(1e9).unwrap(), StepEnd::Full);
        }
        let mut u = vec![0.0; u0.len()];
        e.state(&mut u);
        let o = SimOptions {
            horizon: e.t(),
            ..dop
        };
        s.run_from(&m, &u0, Phase::Interrupted, &o, None).unwrap();
        errs.push(scaled_error(&m, &u, s.state()));
    }
    eprintln!("errors at H = 1/4 .. 1/32 sector: {errs:?}");
    for w in errs.windows(2) {
        // Order 6: 64 per halving (measured 74, 133, 186: order 6.2 to 7.5); at least
        // 2^5.5.
        assert!(w[0] / w[1] > 45.0, "{errs:?}");
    }
}

fn sim(
    m: &Model,
    dv: f64,
    opts: &SimOptions,
) -> (
    crate::simulate::SimResult,
    Vec<crate::simulate::SimEvent>,
    Vec<f64>,
) {
    let mut s = Simulator::new(m.modes());
    let r = s
        .run(m, &Perturbation::speeds(dv, 0.0), opts, None)
        .unwrap();
    (r, s.events().to_vec(), s.state().to_vec())
}

/// The first `count` events of `a` and `b` have the same kinds and times within `tol`
/// (s).
fn assert_same_events(
    a: &[crate::simulate::SimEvent],
    b: &[crate::simulate::SimEvent],
    count: usize,
    tol: f64,
    label: &str,
) {
    assert!(
        a.len() >= count && b.len() >= count,
        "{label}: {} and {} events",
        a.len(),
        b.len()
    );
    for (x, y) in a.iter().zip(b).take(count) {
        assert_eq!(x.kind, y.kind, "{label}");
        assert!(
            (x.t - y.t).abs() < tol,
            "{label}: {:?} {} vs {}",
            x.kind,
            x.t,
            y.t
        );
    }
}

#[test]
fn expo_method_gives_the_reference_event_times() {
    use crate::integrate::Method;
    use crate::simulate::EventKind;
    let m = model(30e3, 4.0, 16);
    let opts = SimOptions {
        horizon: 5.0,
        rtol: 1e-10,
        until: Until::FirstStick,
        method: Method::Expo,
        ..SimOptions::default()
    };
    let (r, ev, _) = sim(&m, 0.01, &opts);
    eprintln!("{r:?}\n{ev:?}");
    let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [EventKind::Bounce, EventKind::Recontact, EventKind::Stick]
    );
    for (e, want) in ev.iter().zip([0.858143, 1.066475, 1.153636]) {
        assert!(
            (e.t - want).abs() < 1e-6,
            "{:?} at {} s, reference {want}",
            e.kind,
            e.t
        );
    }
    let dop = SimOptions {
        method: Method::Dop853,
        rtol: 1e-12,
        ..opts
    };
    let (_, ev2, _) = sim(&m, 0.01, &dop);
    for (a, b) in ev.iter().zip(&ev2) {
        eprintln!(
            "{:?}: expo {} dop853(1e-12) {} diff {:e}",
            a.kind,
            a.t,
            b.t,
            a.t - b.t
        );
    }
}

#[test]
fn event_times_converge_in_rtol_with_no_floor_above_1e_11() {
    use crate::integrate::Method;
    let m = model(30e3, 4.0, 16);
    let dop = SimOptions {
        horizon: 5.0,
        rtol: 1e-13,
        until: Until::FirstStick,
        method: Method::Dop853,
        ..SimOptions::default()
    };
    let (_, reference, _) = sim(&m, 0.01, &dop);
    for (rtol, bound) in [(1e-8, 1e-8), (1e-10, 1e-10), (1e-12, 1e-11)] {
        let opts = SimOptions {
            rtol,
            method: Method::Expo,
            ..dop
        };
        let (_, ev, _) = sim(&m, 0.01, &opts);
        assert_eq!(ev.len(), reference.len());
        assert_same_events(&ev, &reference, ev.len(), bound, &format!("rtol {rtol:e}"));
    }
}

#[test]
fn free_flight_converges_in_rtol() {
    use crate::integrate::Method;
    // From dop853's state at 0.9 s (off the rock since the bounce at 0.858 s), 0.1 s on.
    let m = model(30e3, 4.0, 16);
    let dop = SimOptions {
        horizon: 0.9,
        rtol: 1e-13,
        until: Until::FirstStick,
        method: Method::Dop853,
        ..SimOptions::default()
    };
    let mut s = Simulator::new(16);
    s.run(&m, &Perturbation::speeds(0.01, 0.0), &dop, None)
        .unwrap();
    let u0 = s.state().to_vec();
    s.run_from(
        &m,
        &u0,
        Phase::Interrupted,
        &SimOptions {
            horizon: 0.1,
            ..dop
        },
        None,
    )
    .unwrap();
    let reference = s.state().to_vec();
    let mut last = f64::INFINITY;
    for rtol in [1e-8, 1e-10, 1e-12] {
        let mut e = Expo::new(&m).unwrap();
        let mut u = u0.clone();
        let eo = ExpoOptions {
            rtol,
            atol: rtol,
            ..ExpoOptions::default()
        };
        e.run(&m, Phase::Interrupted, &mut u, 0.0, 0.1, &eo)
            .unwrap();
        let err = tolerance_error(&m, &u, &reference, rtol);
        let abs = scaled_error(&m, &u, &reference);
        eprintln!("rtol {rtol:e}: {err:.2e} of the tolerance ({abs:.1e} of the scales)");
        assert!(err < 1.0 && abs < last, "rtol {rtol:e}: {err:e}");
        last = abs;
    }
}

#[test]
fn bit_bounce_sequence_matches_dop853_at_n64() {
    use crate::integrate::Method;
    // 24 bounces and re-contacts in 2.3 s, with no stick.
    let m = model(10e3, 11.263157894736842, 64);
    let o = SimOptions {
        horizon: 2.3,
        rtol: 1e-10,
        until: Until::FirstStick,
        method: Method::Dop853,
        ..SimOptions::default()
    };
    let (_, reference, _) = sim(&m, 0.01, &o);
    let (r, ev, _) = sim(
        &m,
        0.01,
        &SimOptions {
            method: Method::Expo,
            ..o
        },
    );
    assert_eq!(
        r.termination,
        crate::simulate::SimTermination::ReachedHorizon { t: 2.3 }
    );
    assert_eq!(ev.len(), reference.len(), "{ev:?}");
    assert_eq!(ev.len(), 24);
    assert_same_events(&ev, &reference, 24, 1e-8, "N = 64");
}

#[test]
fn a_reused_workspace_gives_the_results_of_a_fresh_one() {
    use crate::integrate::Method;
    let o = SimOptions {
        horizon: 3.0,
        until: Until::Horizon,
        method: Method::Expo,
        ..SimOptions::default()
    };
    let (a, b) = (model(30e3, 4.0, 16), model(20e3, 9.425, 16));
    let mut shared = Simulator::new(16);
    shared
        .run(&a, &Perturbation::speeds(0.01, 0.0), &o, None)
        .unwrap();
    let r1 = shared
        .run(&b, &Perturbation::speeds(0.02, 0.0), &o, None)
        .unwrap();
    let (e1, u1) = (shared.events().to_vec(), shared.state().to_vec());
    let mut fresh = Simulator::new(16);
    let r2 = fresh
        .run(&b, &Perturbation::speeds(0.02, 0.0), &o, None)
        .unwrap();
    assert_eq!(r1, r2);
    assert_eq!(e1, fresh.events());
    assert_eq!(u1, fresh.state(), "bit for bit");
}

#[test]
fn stick_slip_through_both_clocks_matches_dop853() {
    use crate::integrate::Method;
    // On through stick and slip: the angle clock hands over to the time clock near
    // every stick and takes the run back after the slip.
    let m = model(30e3, 4.0, 16);
    let o = SimOptions {
        horizon: 8.0,
        rtol: 1e-10,
        until: Until::Horizon,
        method: Method::Dop853,
        ..SimOptions::default()
    };
    let (rd, reference, _) = sim(&m, 0.01, &o);
    let (re, ev, _) = sim(
        &m,
        0.01,
        &SimOptions {
            method: Method::Expo,
            ..o
        },
    );
    eprintln!("{} events; expo {:?}", ev.len(), re.stats);
    assert!(re.stats.clock_switches >= 4, "{:?}", re.stats);
    // The dynamics amplify event-time differences from cycle to cycle: compare the
    // first 12 events, which cover two stick-slip cycles.
    assert_same_events(&ev, &reference, 12, 1e-7, "two clocks");
    assert_eq!(re.long_run.map(|l| l.regime), rd.long_run.map(|l| l.regime));
}

#[test]
fn samples_lie_on_the_grid_once_each_through_both_clocks() {
    use crate::integrate::Method;
    let m = model(30e3, 4.0, 16);
    let o = SimOptions {
        horizon: 4.0,
        rtol: 1e-10,
        sample_dt: Some(0.01),
        until: Until::Horizon,
        method: Method::Expo,
        ..SimOptions::default()
    };
    let mut s = Simulator::new(16);
    let mut tr = crate::simulate::Trajectory::default();
    let r = s
        .run(&m, &Perturbation::speeds(0.01, 0.0), &o, Some(&mut tr))
        .unwrap();
    assert!(r.stats.clock_switches > 0);
    assert_eq!(tr.len(), 401);
    for (k, &t) in tr.t.iter().enumerate() {
        assert!((t - k as f64 * 0.01).abs() < 1e-12, "sample {k} at {t}");
    }
    let mut s2 = Simulator::new(16);
    let mut tr2 = crate::simulate::Trajectory::default();
    s2.run(
        &m,
        &Perturbation::speeds(0.01, 0.0),
        &SimOptions {
            method: Method::Dop853,
            ..o
        },
        Some(&mut tr2),
    )
    .unwrap();
    // Both runs sample the same trajectory (to the dense outputs' accuracy) while
    // their event times agree.
    for k in 0..100 {
        let e = scaled_error(&m, tr.sample(k), tr2.sample(k));
        assert!(e < 1e-4, "sample {k}: {e:e}");
    }
}
