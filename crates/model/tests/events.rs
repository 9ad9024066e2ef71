//! Events found exactly on the dense output: every accepted step of grazing-prone runs
//! checked against a brute-force scan of its dense output, and event times that converge
//! with the tolerance.

use drillsweep_model::integrate::{Affine, StepView};
use drillsweep_model::simulate::*;
use drillsweep_model::system::{A1, W, X};
use drillsweep_model::Model;

fn model(w0: f64, omega0: f64, n: usize) -> Model {
    Model::at(w0, omega0, n).unwrap()
}

/// Points per step of the brute-force scan.
const SCAN: usize = 1000;

/// What the brute-force scan of every step of a run found.
#[derive(Debug, Default)]
struct Scan {
    /// Steps scanned.
    steps: usize,
    /// Deepest dip below zero of the contact function `a1 + x` (relative to c0) and of
    /// the bit speed `Omega0 + w` (relative to Omega0) over all scanned points (-).
    deepest: [f64; 2],
    /// Failures, described.
    failures: Vec<String>,
}

/// `side * g(y)` and the magnitude of the terms of g at y.
fn oriented(form: &Affine, side: i8, y: &[f64]) -> (f64, f64) {
    let mut mag = form.offset().abs();
    for &(j, w) in form.terms() {
        mag += (w * y[j]).abs();
    }
    (f64::from(side) * form.eval(y), mag)
}

/// Checks one accepted step against `SCAN + 1` points of its dense output on
/// `[t0, t_end]`: no point before `t_end - tol` is on the other side of a function by
/// more than a rounding band (no event missed or located late), and each function that
/// fired is on its new side at `t_end` and was not there at `t0` (no event invented).
fn check_step(step: &StepView, dim: usize, (c0, omega0): (f64, f64), tol: f64, out: &mut Scan) {
    out.steps += 1;
    let mut y = vec![0.0; dim];
    let span = step.t_end - step.t0;
    for (i, form) in step.forms.iter().enumerate() {
        if form.is_constant() {
            continue;
        }
        let side = step.sides[i];
        let mut first_below = None;
        for k in 0..=SCAN {
            let t = if k == SCAN {
                step.t_end
            } else {
                step.t0 + span * (k as f64 / SCAN as f64)
            };
            step.eval_inputs(t, &mut y);
            let (g, mag) = oriented(form, side, &y);
            out.deepest[0] = out.deepest[0].max(-(y[A1] + y[X]) / c0);
            out.deepest[1] = out.deepest[1].max(-(omega0 + y[W]) / omega0);
            // Far outside the rounding of the dense output and of g (a few eps of the
            // terms' magnitudes).
            if g < -1e-13 * mag && first_below.is_none() {
                first_below = Some(t);
            }
        }
        let fired = step.fired.iter().any(|c| c.index == i);
        if let Some(t) = first_below {
            if !fired || t < step.t_end - tol - 1e-15 * step.t_end.abs() {
                out.failures.push(format!(
                    "function {i} below zero at {t} in step [{}, {}] ended at {} (fired: {fired})",
                    step.t0, step.t1, step.t_end
                ));
            }
        }
        if fired {
            step.eval_inputs(step.t_end, &mut y);
            let (g_end, _) = oriented(form, side, &y);
            step.eval_inputs(step.t0, &mut y);
            let (g0, mag0) = oriented(form, side, &y);
            if !(g_end < 0.0) || g0 < -1e-13 * mag0 {
                out.failures.push(format!(
                    "function {i} fired at {} with g = {g_end:e} at the event, {g0:e} at the step start",
                    step.t_end
                ));
            }
        }
    }
}

/// Runs `m` from `pert` and scans every accepted step.
fn scanned_run(m: &Model, pert: &Perturbation, opts: &SimOptions) -> (SimResult, Scan) {
    let mut sim = Simulator::new(m.modes());
    let scale = (m.derived.c0, m.params.omega0);
    let (dim, tol) = (m.dim(), opts.event_tol);
    let mut scan = Scan::default();
    let mut on_step = |s: &StepView<'_>| check_step(s, dim, scale, tol, &mut scan);
    let r = sim.run_observed(m, pert, opts, &mut on_step).unwrap();
    (r, scan)
}

/// The kick `dv` (m/s) at which the first event of `kind` appears in runs with `o`,
/// bisected between `lo` (none) and `hi` (one) to adjacent f64 values; returns the lower.
fn edge(m: &Model, kind: EventKind, (lo, hi): (f64, f64), dw: f64, o: &SimOptions) -> f64 {
    let mut sim = Simulator::new(m.modes());
    let has = |sim: &mut Simulator, dv: f64| {
        sim.run(m, &Perturbation::speeds(dv, dw), o, None).unwrap();
        sim.events().iter().any(|e| e.kind == kind)
    };
    let (mut lo, mut hi) = (lo, hi);
    assert!(
        !has(&mut sim, lo) && has(&mut sim, hi),
        "no edge in [{lo}, {hi}]"
    );
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return lo;
        }
        if has(&mut sim, mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
}

/// The contact edge of the point (W0, Omega0) and a run kicked `10^past` past it
/// (relative; before it when `before`), scanned.
fn contact_graze(w0: f64, omega0: f64, past: f64, before: bool, rtol: f64) -> (SimResult, Scan) {
    let m = model(w0, omega0, 16);
    let o = SimOptions {
        horizon: 2.0,
        rtol,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let dv_edge = edge(&m, EventKind::Bounce, (0.0, 0.08), 0.0, &o);
    let s = if before { -1.0 } else { 1.0 };
    let dv = dv_edge * (1.0 + s * 10f64.powf(past));
    scanned_run(&m, &Perturbation::speeds(dv, 0.0), &o)
}

/// Kicks from 1e-10 to 1e-1 past the contact edge make the contact function dip from
/// about 1e-10 to 1e-3 c0 below zero (a dip that is shorter than a step at the shallow
/// end), and every one is found, with no step of the runs disagreeing with the brute-
/// force scan; just before the edge the contact only touches and nothing fires.
#[test]
fn contact_dips_from_1e_10_to_1e_3_c0_are_all_found() {
    let mut dips = Vec::new();
    for past in [-10.0, -9.0, -8.0, -7.0, -6.0, -5.0, -4.0, -3.0, -2.0, -1.0] {
        let (r, scan) = contact_graze(30e3, 9.425, past, false, 1e-8);
        assert!(scan.failures.is_empty(), "{:?}", scan.failures);
        assert!(r.first_bounce.is_some(), "past 1e{past}: {r:?}");
        dips.push(scan.deepest[0]);
        let (r, scan) = contact_graze(30e3, 9.425, past, true, 1e-8);
        assert!(scan.failures.is_empty(), "{:?}", scan.failures);
        assert!(r.first_bounce.is_none(), "before 1e{past}: {r:?}");
        assert!(
            scan.deepest[0] <= 1e-13,
            "before 1e{past}: dip {:e}",
            scan.deepest[0]
        );
    }
    let shown: Vec<String> = dips.iter().map(|d| format!("{d:.1e}")).collect();
    println!("dips (c0): {}", shown.join(" "));
    assert!(dips[0] < 1e-9 && dips[dips.len() - 1] > 1e-3, "{dips:?}");
    assert!(dips.windows(2).all(|w| w[1] > w[0]), "{dips:?}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Runs that graze the contact surface: the kick is set just past the edge where a
    /// bounce first appears (or just before it), by a relative amount from 1e-10 to
    /// 1e-1 that makes the contact function dip between about 1e-10 and 1e-3 c0 below
    /// zero (see the test above; the shallow dips are shorter than a step). On every
    /// accepted step the brute-force scan of the dense output finds no dip that the exact
    /// search missed or located late, and no event the dense output does not show.
    #[test]
    fn grazing_contact_events_agree_with_a_brute_force_scan_of_the_dense_output(
        w0 in 24e3f64..40e3,
        omega0 in 7.0f64..11.0,
        past in -10.0f64..-1.0,
        before in proptest::bool::ANY,
        rtol_exp in 7i32..11,
    ) {
        let (r, scan) = contact_graze(w0, omega0, past, before, 10f64.powi(-rtol_exp));
        // (Whether a bounce happens so close to the edge depends on the integration
        // error of the run, which is not monotone in the kick; what must hold is that
        // every step agrees with its own dense output.)
        proptest::prop_assert!(scan.failures.is_empty(), "{:?}", scan.failures);
        // A run that ends within a few steps has too little dense output to compare:
        // the property is about the steps there are, not that there are many.
        proptest::prop_assume!(scan.steps > 10 && r.termination.t() > 0.0);
    }

    /// The same for the bit speed: runs near the edge where the bit first sticks, at low
    /// Omega0 (a dip of the bit speed below zero for a fraction of a millisecond, as in
    /// `drillsweep simulate --w0 50490 --omega0 2`), on both sides of it. The run ends at
    /// the stick, so only the start of the dip is on record.
    #[test]
    fn grazing_stick_events_agree_with_a_brute_force_scan_of_the_dense_output(
        w0 in 44e3f64..56e3,
        omega0 in 1.8f64..2.6,
        past in -10.0f64..-1.0,
        before in proptest::bool::ANY,
    ) {
        let Some((r, scan)) = stick_graze(w0, omega0, past, before) else {
            // No stick within reach of the kick at this point: nothing to test.
            return Err(proptest::test_runner::TestCaseError::reject("no stick edge"));
        };
        proptest::prop_assert!(scan.failures.is_empty(), "{:?}", scan.failures);
        // A run that sticks within a few steps has too little dense output to compare:
        // the property is about the steps there are.
        proptest::prop_assume!(scan.steps > 10 && r.termination.t() > 0.0);
    }
}

/// A run at (`w0`, `omega0`) whose bit-speed kick is `10^past` (relative) past the edge
/// where the bit first sticks (or before it), with the brute-force scan of its dense
/// output; `None` when no kick up to 0.99 Omega0 makes it stick.
fn stick_graze(w0: f64, omega0: f64, past: f64, before: bool) -> Option<(SimResult, Scan)> {
    let m = model(w0, omega0, 16);
    // The stick appears as the bit-speed kick dw grows more negative.
    let mut sim = Simulator::new(16);
    let o = SimOptions {
        horizon: 3.0,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let stuck = |sim: &mut Simulator, dw: f64| {
        sim.run(&m, &Perturbation::speeds(0.0, -dw), &o, None)
            .unwrap();
        sim.events().iter().any(|e| e.kind == EventKind::Stick)
    };
    let (mut lo, mut hi) = (0.0, 0.99 * omega0);
    if stuck(&mut sim, lo) || !stuck(&mut sim, hi) {
        return None;
    }
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if stuck(&mut sim, mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    let s = if before { -1.0 } else { 1.0 };
    let dw = -lo * (1.0 + s * 10f64.powf(past));
    Some(scanned_run(&m, &Perturbation::speeds(0.0, dw), &o))
}

/// The case the random exploration once drew: the kick 10 % past the stick edge sticks
/// after 4 steps. The events still agree with the scan of the dense output.
#[test]
fn a_stick_within_four_steps_agrees_with_the_scan_of_its_dense_output() {
    let (r, scan) = stick_graze(53_931.64, 1.8790, -1.0, false).expect("a stick edge");
    assert!(scan.failures.is_empty(), "{:?}", scan.failures);
    assert!(r.first_stick.is_some(), "{r:?}");
}

/// xorshift64*, for reproducible random points.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// On 20 random bit-bounce runs with at least 20 events each (W0 45-65 kN, Omega0
/// 4.5-7.5 rad/s, kicks dv 0.02-0.08 m/s and dw 0-0.05 rad/s, N = 16, up to the first
/// stick or 60 s), the event sequence is the same at every rtol from 1e-8 to 1e-12, and
/// the largest event-time error against the rtol-1e-13 reference falls by at least 2.5
/// per decade of rtol until it reaches the floor `1e-11 s + 4 u`, where u is the
/// reference's own uncertainty (its largest difference to rtol 1e-14): the event times
/// follow rtol, with no floor above 1e-11 s of their own.
#[test]
fn event_times_of_many_bounce_runs_converge_with_rtol() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut sim = Simulator::new(16);
    let (mut runs, mut tried) = (0, 0);
    while runs < 20 {
        tried += 1;
        assert!(tried < 200, "too few runs with 20 events");
        let (w0, om) = (rng.range(45e3, 65e3), rng.range(4.5, 7.5));
        let (dv, dw) = (rng.range(0.02, 0.08), rng.range(0.0, 0.05));
        let m = model(w0, om, 16);
        let run = |sim: &mut Simulator, rtol: f64| {
            let o = SimOptions {
                horizon: 60.0,
                rtol,
                until: Until::FirstStick,
                ..SimOptions::default()
            };
            sim.run(&m, &Perturbation::speeds(dv, dw), &o, None)
                .unwrap();
            sim.events().to_vec()
        };
        let reference = run(&mut sim, 1e-13);
        if reference.len() < 20 {
            continue;
        }
        runs += 1;
        let label = format!("W0 {w0:.1} Omega0 {om:.4} dv {dv:.4} dw {dw:.4}");
        let worst = |ev: &[SimEvent]| -> f64 {
            let kinds = |e: &[SimEvent]| e.iter().map(|e| e.kind).collect::<Vec<_>>();
            assert_eq!(kinds(ev), kinds(&reference), "{label}");
            ev.iter()
                .zip(&reference)
                .map(|(a, b)| (a.t - b.t).abs())
                .fold(0.0, f64::max)
        };
        let u = worst(&run(&mut sim, 1e-14));
        let floor = 1e-11 + 4.0 * u;
        let errs: Vec<f64> = (8..=12)
            .map(|k| worst(&run(&mut sim, 10f64.powi(-k))))
            .collect();
        let shown: Vec<String> = errs.iter().map(|e| format!("{e:.1e}")).collect();
        println!(
            "{label}: {} events, u {u:.1e}, errors at rtol 1e-8..1e-12 {}",
            reference.len(),
            shown.join(" ")
        );
        for (k, pair) in errs.windows(2).enumerate() {
            assert!(
                pair[1] <= (pair[0] / 2.5).max(floor),
                "{label}: rtol 1e-{} -> 1e-{}: {errs:?} (floor {floor:.1e})",
                8 + k,
                9 + k
            );
        }
    }
}
