//! Checks of the branch of cycles against the normal form and the simulator.

use super::*;
use crate::criticality::tests::torsional_point;
use crate::integrate::Method;
use crate::simulate::{SimOptions, Simulator, Trajectory, Until};
use crate::system::{Phase, W};
use crate::{Galerkin, Params};
use std::sync::{Arc, OnceLock};

/// The smooth branch (ending at the first touch) from the torsional Hopf point at
/// `omega0`, N modes, largest step.
fn branch(omega0: f64, n: usize, max_step: f64) -> Branch {
    branch_with(
        omega0,
        n,
        BranchOptions {
            window: (40e3, 80e3),
            max_step,
            through_switches: false,
            ..Default::default()
        },
    )
}

/// The branch from the torsional Hopf point at `omega0`, N modes, with `opts`.
pub(super) fn branch_with(omega0: f64, n: usize, opts: BranchOptions) -> Branch {
    let (w0, om) = torsional_point(omega0);
    let g = Arc::new(Galerkin::new(n));
    continue_from_hopf(&Params::default(), &g, omega0, w0, om, &opts).expect("valid settings")
}

/// The smooth NW2013 branch at 12 rad/s, N = 16 (computed once for the tests of this
/// file).
pub(super) fn nw12() -> &'static Branch {
    static B: OnceLock<Branch> = OnceLock::new();
    B.get_or_init(|| branch(12.0, 16, BranchOptions::default().max_step))
}

fn fold_and_touch(b: &Branch) -> (&Orbit, &Orbit) {
    let fold = b
        .rows
        .iter()
        .find(|r| r.special == Special::Fold)
        .expect("a fold");
    let touch = b.rows.last().expect("rows");
    (fold, touch)
}

#[test]
fn every_orbit_is_periodic_with_its_trivial_multiplier_at_one() {
    let b = nw12();
    assert_eq!(b.end, BranchEnd::StickTouch, "{:?}", b.stats);
    assert_eq!(b.rows[0].special, Special::Hopf);
    assert!(b.rows.len() > 30, "{} rows", b.rows.len());
    for r in &b.rows[1..] {
        assert!(r.residual <= 1e-11, "{r:?}");
        assert!(r.trivial_error < 1e-8, "{r:?}");
        assert_eq!(r.phases, "cutting");
    }
    // The Hopf row has no orbit to close: its residual is `|Re lambda| / omega` of the
    // located Hopf point, which the eigenvalues' round-off bounds.
    let (c, hopf) = (&b.criticality, &b.rows[0]);
    assert_eq!(hopf.residual, c.re_lambda.abs() / c.omega);
    let p = Params {
        omega0: 12.0,
        w0: c.w0,
        ..Params::default()
    };
    let model = crate::system::Model::new(p, Arc::new(Galerkin::new(16))).unwrap();
    let a = crate::criticality::steady_jacobian(&model);
    let bound = 64.0 * f64::EPSILON * crate::criticality::lyapunov::frobenius(&a) / c.omega;
    assert!(hopf.residual <= bound, "{} > {bound}", hopf.residual);
}

#[test]
fn amplitude_law_near_the_hopf_point_is_k_w() {
    let b = nw12();
    let (w0, k_w) = (b.criticality.w0, b.criticality.k_w);
    let near: Vec<&Orbit> = b.rows[1..]
        .iter()
        .filter(|r| (r.w0 - w0).abs() <= 20.0)
        .collect();
    assert!(near.len() >= 10, "{} orbits within 20 N", near.len());
    assert!(near.iter().any(|r| (r.w0 - w0).abs() > 10.0));
    for r in near {
        let ratio = r.amp_w * r.amp_w / (r.w0 - w0);
        assert!(
            (ratio - k_w).abs() <= 0.02 * k_w.abs(),
            "{ratio} vs {k_w} at {}",
            r.w0
        );
    }
}

/// Subcritical: the branch leaves the Hopf point unstable (one multiplier outside),
/// below W0*, turns at a fold into a stable cycle and goes on to stick touch.
#[test]
fn subcritical_branch_folds_into_a_stable_cycle_before_stick_touch() {
    let b = nw12();
    let (fold, touch) = fold_and_touch(b);
    let k = b
        .rows
        .iter()
        .position(|r| r.special == Special::Fold)
        .unwrap();
    assert!(fold.w0 < b.criticality.w0 - 100.0, "{fold:?}");
    for r in &b.rows[1..k] {
        assert_eq!(r.n_unstable, 1, "{r:?}");
        assert!(r.w0 < b.criticality.w0 && r.w0 > fold.w0 - 1e-6);
    }
    for r in &b.rows[k + 1..] {
        assert!(r.stable && r.w0 > fold.w0, "{r:?}");
    }
    assert_eq!(touch.special, Special::StickTouch);
    assert!(
        touch.min_speed.abs() <= 1e-9 && touch.min_chip > 0.5,
        "{touch:?}"
    );
    // The fold is the turning point in W0.
    assert!(b.rows.iter().all(|r| r.w0 >= fold.w0 - 1e-6));
}

/// Period (s) and bit-speed amplitude (rad/s) of the last `periods` of a sampled run,
/// from the upward crossings of the mid level of `w` (linear interpolation at the
/// inflection) and the extremes refined by parabolas.
pub(super) fn last_cycle(tr: &Trajectory, periods: usize) -> (f64, f64) {
    let w: Vec<f64> = (0..tr.len()).map(|k| tr.sample(k)[W]).collect();
    let (lo, hi) = w
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let mid = 0.5 * (lo + hi);
    let ups: Vec<f64> = (1..w.len())
        .filter(|&k| w[k - 1] < mid && w[k] >= mid)
        .map(|k| {
            let f = (mid - w[k - 1]) / (w[k] - w[k - 1]);
            tr.t[k - 1] + f * (tr.t[k] - tr.t[k - 1])
        })
        .collect();
    let n = ups.len();
    assert!(n > periods, "{n} crossings");
    let period = (ups[n - 1] - ups[n - 1 - periods]) / periods as f64;
    let start = tr.t.iter().position(|&t| t >= ups[n - 2]).unwrap();
    let end = tr.t.iter().position(|&t| t >= ups[n - 1]).unwrap();
    let seg = &w[start..end];
    let refine = |k: usize| {
        let (a, b, c) = (seg[k - 1], seg[k], seg[k + 1]);
        b - (c - a) * (c - a) / (8.0 * (a - 2.0 * b + c))
    };
    let kmax = (1..seg.len() - 1)
        .max_by(|&a, &b| seg[a].total_cmp(&seg[b]))
        .unwrap();
    let kmin = (1..seg.len() - 1)
        .min_by(|&a, &b| seg[a].total_cmp(&seg[b]))
        .unwrap();
    (period, 0.5 * (refine(kmax) - refine(kmin)))
}

/// The last 10 periods of `tr` have the period and the amplitude of the orbit `r`,
/// each to 1e-6 relative.
pub(super) fn assert_last_cycles_are(tr: &Trajectory, r: &Orbit) {
    let (period, amp) = last_cycle(tr, 10);
    assert!(
        (period - r.period).abs() <= 1e-6 * r.period,
        "{period} vs {}",
        r.period
    );
    assert!(
        (amp - r.amp_w).abs() <= 1e-6 * r.amp_w,
        "{amp} vs {}",
        r.amp_w
    );
}

fn simulate(b: &Branch, w0: f64, u0: &[f64], horizon: f64, dt: f64) -> Trajectory {
    let p = Params {
        omega0: b.criticality.omega0,
        w0,
        ..Params::default()
    };
    let m = crate::Model::with_modes(p, b.criticality.modes).unwrap();
    let mut sim = Simulator::new(m.modes());
    let opts = SimOptions {
        horizon,
        rtol: 1e-12,
        method: Method::Dopri5,
        sample_dt: Some(dt),
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let mut tr = Trajectory::default();
    let r = sim
        .run_from(&m, u0, Phase::Cutting, &opts, Some(&mut tr))
        .unwrap();
    assert!(
        !r.termination.is_failure() && sim.events().is_empty(),
        "{r:?}"
    );
    tr
}

/// The bit-speed amplitudes (rad/s) of a kicked run `tr` over one `period` (s) from
/// 10 s and from 140 s, and the decay rate between them (1/s).
pub(super) fn kick_decay(tr: &Trajectory, period: f64) -> (f64, f64, f64) {
    let amp_at = |t0: f64| {
        let ws = (0..tr.len())
            .filter(|&k| tr.t[k] >= t0 && tr.t[k] < t0 + period)
            .map(|k| tr.sample(k)[W]);
        let (lo, hi) = ws.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        0.5 * (hi - lo)
    };
    let (a0, a1) = (amp_at(10.0), amp_at(140.0));
    (a0, a1, (a1 / a0).ln() / 130.0)
}

/// A stable cycle of the branch, run for 40 periods by `simulate` with the other
/// Runge-Kutta pair from the branch's start point, keeps its period and amplitude; and
/// in that bistable range a small kick of the steady state decays at the rate of the
/// steady state's rightmost root.
#[test]
fn stable_cycle_is_an_attractor_of_simulate_beside_the_stable_steady_state() {
    let b = nw12();
    let (fold, touch) = fold_and_touch(b);
    let mid = 0.5 * (fold.w0 + touch.w0);
    let r = b
        .rows
        .iter()
        .filter(|r| r.stable && r.special == Special::None)
        .min_by(|x, y| (x.w0 - mid).abs().total_cmp(&(y.w0 - mid).abs()))
        .unwrap();
    let tr = simulate(b, r.w0, &r.start, 40.0 * r.period, r.period / 4096.0);
    assert_last_cycles_are(&tr, r);

    let p = Params {
        omega0: 12.0,
        w0: r.w0,
        ..Params::default()
    };
    let m = crate::Model::with_modes(p, 16).unwrap();
    let mut u = m.steady_state();
    u[W] += 0.05;
    let tr = simulate(b, r.w0, &u, 150.0, 0.01);
    let (a0, a1, rate) = kick_decay(&tr, r.period);
    let re = b.criticality.alpha_prime * (r.w0 - b.criticality.w0);
    assert!(a1 < a0 && rate < 0.0, "{a0} -> {a1}");
    assert!(
        (rate - re).abs() <= 0.1 * re.abs(),
        "decay rate {rate} vs Re lambda {re}"
    );
}

#[test]
fn criticality_and_branch_agree_between_16_and_32_modes() {
    let (b16, b32) = (nw12(), branch(12.0, 32, 0.2));
    let (c16, c32) = (&b16.criticality, &b32.criticality);
    assert_eq!(c16.criticality, c32.criticality);
    assert!(
        (c16.k_w - c32.k_w).abs() <= 0.01 * c16.k_w.abs(),
        "{} vs {}",
        c16.k_w,
        c32.k_w
    );
    assert!((c16.l1_w - c32.l1_w).abs() <= 0.01 * c16.l1_w.abs());
    assert_eq!(b32.end, BranchEnd::StickTouch);
    let ((f16, t16), (f32, t32)) = (fold_and_touch(b16), fold_and_touch(&b32));
    for (a, b) in [(f16, f32), (t16, t32)] {
        assert!((a.w0 - b.w0).abs() <= 2.0, "{} vs {} N", a.w0, b.w0);
        assert!((a.amp_w - b.amp_w).abs() <= 1e-3 * a.amp_w);
        assert!((a.period - b.period).abs() <= 1e-4 * a.period);
    }
}

/// The derivatives are error-controlled loosely (see `shoot::variational`): the
/// multipliers near the unit circle agree with those of a fully controlled monodromy
/// matrix.
#[test]
fn loose_derivative_control_keeps_the_multipliers() {
    use super::shoot::{variational, Sensitivity, DERIVATIVE_SCALE};
    let b = nw12();
    let r = &b.rows[b.rows.len() / 2];
    let g = Arc::new(Galerkin::new(16));
    let at = |w0| {
        crate::Model::new(
            Params {
                omega0: 12.0,
                w0,
                ..Params::default()
            },
            g.clone(),
        )
        .unwrap()
    };
    let (m, mp, mm) = (at(r.w0), at(r.w0 + 1.0), at(r.w0 - 1.0));
    let opts = crate::integrate::Options {
        rtol: 1e-11,
        atol: 1e-11,
        ..Default::default()
    };
    let mut st = OrbitStats::default();
    let mut mults = |scale| {
        let (l, _) = variational(
            &m,
            Sensitivity {
                plus: &mp,
                minus: &mm,
                dp: 1.0,
                constant: true,
            },
            &r.start,
            (r.period, false),
            &opts,
            scale,
            &mut st,
        )
        .unwrap();
        Multipliers::of(&l.monodromy, m.dim()).unwrap()
    };
    let (loose, tight) = (mults(DERIVATIVE_SCALE), mults(1.0));
    // The mechanical multipliers agree; the surface ones are tiny in both.
    assert!(tight.others.iter().filter(|m| m.norm() > 1e-3).count() >= 2);
    for (a, b) in loose.others.iter().zip(&tight.others) {
        if b.norm() > 1e-3 {
            assert!((a - b).norm() <= 1e-10, "{a} vs {b}");
        } else {
            assert!(a.norm() < 1e-5 && b.norm() < 1e-5, "{a} vs {b}");
        }
    }
    assert!((loose.trivial - tight.trivial).norm() <= 1e-10);
}

/// A branch cut by `max_points` keeps that many rows, the last accepted orbit included,
/// and they are the first rows of the uncut branch.
#[test]
fn max_points_keeps_the_rows_it_allows() {
    let (w0, om) = torsional_point(12.0);
    let g = Arc::new(Galerkin::new(16));
    let opts = BranchOptions {
        window: (40e3, 80e3),
        max_points: 10,
        ..Default::default()
    };
    let b = continue_from_hopf(&Params::default(), &g, 12.0, w0, om, &opts).unwrap();
    assert_eq!(b.end, BranchEnd::MaxPoints);
    assert_eq!(b.rows.len(), 10);
    for (cut, full) in b.rows.iter().zip(&nw12().rows) {
        assert_eq!(cut.w0, full.w0);
        assert_eq!(cut.amp_w, full.amp_w);
    }
}
