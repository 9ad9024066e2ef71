//! Checks of the branches through stick: the orbits past the touch, their saltation
//! monodromy against finite differences of the switched flow, their stability against
//! a simulation through stick and slip, and the nonsmooth fold at high Omega0.

use super::shoot::{flow, variational, Sensitivity, DERIVATIVE_SCALE};
use super::tests::{branch_with, kick_decay, last_cycle, nw12};
use super::*;
use crate::integrate::{Method, Options};
use crate::simulate::{
    state_scales, EventKind, SimEvent, SimOptions, Simulator, Trajectory, Until,
};
use crate::system::{Model, Phase, W};
use crate::Params;
use std::sync::OnceLock;

/// The NW2013 branch at 12 rad/s, N = 16, through the switches: 120 rows.
fn nw12_through() -> &'static Branch {
    static B: OnceLock<Branch> = OnceLock::new();
    B.get_or_init(|| {
        branch_with(
            12.0,
            16,
            BranchOptions {
                window: (40e3, 80e3),
                max_points: 120,
                ..Default::default()
            },
        )
    })
}

fn model_at(b: &Branch, w0: f64) -> Model {
    let p = Params {
        omega0: b.criticality.omega0,
        w0,
        ..Params::default()
    };
    Model::with_modes(p, b.criticality.modes).unwrap()
}

/// The end state of the plain switched flow of `model` (events located on the dense
/// output, no derivatives integrated) from `u0` over `period` (s).
pub(super) fn switched_end(model: &Model, u0: &[f64], period: f64, opts: &Options) -> Vec<f64> {
    let mut u = u0.to_vec();
    flow(
        model,
        &mut u,
        (period, true),
        opts,
        None,
        &mut OrbitStats::default(),
    )
    .unwrap();
    u
}

/// A run of `simulate` through stick, slip, bounce and recontact from `u0` (cutting)
/// for `horizon` (s), sampled every `dt` (s), with the other Runge-Kutta pair at rtol
/// 1e-12: its trajectory and its events.
pub(super) fn run_through(
    m: &Model,
    u0: &[f64],
    horizon: f64,
    dt: f64,
) -> (Trajectory, Vec<SimEvent>) {
    let opts = SimOptions {
        horizon,
        rtol: 1e-12,
        method: Method::Dopri5,
        sample_dt: Some(dt),
        until: Until::Horizon,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(m.modes());
    let mut tr = Trajectory::default();
    let out = sim
        .run_from(m, u0, Phase::Cutting, &opts, Some(&mut tr))
        .unwrap();
    assert!(!out.termination.is_failure(), "{out:?}");
    (tr, sim.events().to_vec())
}

/// Up to the stick touch the branch through the switches is the smooth branch, row for
/// row; past it every orbit sticks once per period, is periodic to the tolerance and
/// keeps its trivial multiplier at 1.
#[test]
fn branch_goes_on_past_the_stick_touch_as_stick_slip_orbits() {
    let (smooth, through) = (nw12(), nw12_through());
    assert_eq!(smooth.end, BranchEnd::StickTouch);
    assert_eq!(through.end, BranchEnd::MaxPoints, "{:?}", through.stats);
    let k = smooth.rows.len();
    assert_eq!(
        &through.rows[..k],
        &smooth.rows[..],
        "the smooth part changed"
    );
    assert_eq!(through.rows[k - 1].special, Special::StickTouch);
    let past = &through.rows[k..];
    assert!(past.len() > 50, "{} orbits past the touch", past.len());
    for r in &through.rows {
        assert!(r.residual < 1e-10, "{r:?}");
        assert!(r.trivial_error < 1e-8, "{r:?}");
    }
    for r in past.iter().take(40) {
        assert_eq!(r.phases, "cutting,stick", "{r:?}");
        assert!(r.stick_fraction > 0.0 && r.min_speed == 0.0, "{r:?}");
        assert!(r.interrupted_fraction == 0.0 && r.min_chip > 0.0, "{r:?}");
        assert!(r.w0 > through.rows[k - 1].w0);
    }
    // The stick grows as W0 rises, from 0 at the touch.
    assert!(past
        .windows(2)
        .take(40)
        .all(|p| p[1].stick_fraction > p[0].stick_fraction));
    // The stick collapses the bit-speed direction: the multipliers shrink at once.
    let touch = &through.rows[k - 1];
    assert!(
        touch.floquet_max > 0.9 && past[0].floquet_max < 0.5,
        "{touch:?} {:?}",
        past[0]
    );
}

/// Central differences of the plain switched flow (events located on dense output,
/// no derivatives integrated) against the monodromy matrix of the variational flow
/// with its saltation matrices, at a stick-slip orbit.
#[test]
fn saltation_monodromy_matches_finite_differences_of_the_switched_flow() {
    let b = nw12_through();
    let r = b
        .rows
        .iter()
        .find(|r| r.stick_fraction > 0.02)
        .expect("a stick-slip orbit");
    let (m, period) = (model_at(b, r.w0), r.period);
    let d = m.dim();
    let opts = Options {
        rtol: 1e-13,
        atol: 1e-13,
        ..Options::default()
    };
    let mut stats = OrbitStats::default();
    let dp = 1.0;
    let (plus, minus) = (model_at(b, r.w0 + dp), model_at(b, r.w0 - dp));
    let (lin, log) = variational(
        &m,
        Sensitivity {
            plus: &plus,
            minus: &minus,
            dp,
            constant: true,
        },
        &r.start,
        (period, true),
        &opts,
        DERIVATIVE_SCALE,
        &mut stats,
    )
    .unwrap();
    assert_eq!(log.segments(period).phases, "cutting,stick");
    let mut scale = vec![0.0; d];
    state_scales(&m, &mut scale);
    let end = |u0: &[f64], model: &Model| switched_end(model, u0, period, &opts);
    // The mechanical columns and the first surface modes: the ones the saltation
    // changes most (the stick resets the bit speed), at a step of 1e-5 of each scale.
    let mut worst: f64 = 0.0;
    for j in 0..8 {
        let h = 1e-5 * scale[j].max(1e-12);
        let (mut up, mut dn) = (r.start.clone(), r.start.clone());
        up[j] += h;
        dn[j] -= h;
        let (fu, fd) = (end(&up, &m), end(&dn, &m));
        for i in 0..8 {
            let fdij = (fu[i] - fd[i]) / (2.0 * h);
            let mij = lin.monodromy[j * d + i];
            let unit = scale[i] / scale[j];
            worst = worst.max((fdij - mij).abs() / unit);
        }
    }
    assert!(worst < 1e-5, "largest scaled difference {worst:e}");
    // The W0 sensitivity the same way.
    let (fu, fd) = (end(&r.start, &plus), end(&r.start, &minus));
    for i in 0..8 {
        let fdi = (fu[i] - fd[i]) / (2.0 * dp);
        assert!(
            (fdi - lin.psi[i]).abs() <= 1e-5 * scale[i] / (0.01 * r.w0) * 100.0,
            "psi[{i}] {} vs {fdi}",
            lin.psi[i]
        );
    }
}

/// A stable stick-slip cycle of the branch, run by `simulate` through its sticks and
/// slips with the other Runge-Kutta pair from the branch's start point, keeps its
/// period and amplitude to 1e-6 and sticks once per period.
#[test]
fn stable_stick_slip_cycle_is_the_attractor_of_a_simulation_through_stick() {
    let b = nw12_through();
    let r = b
        .rows
        .iter()
        .find(|r| r.stable && r.stick_fraction > 0.03 && r.special == Special::None)
        .expect("a stable stick-slip orbit");
    let m = model_at(b, r.w0);
    let (tr, ev) = run_through(&m, &r.start, 30.0 * r.period, r.period / 4096.0);
    let count = |k| ev.iter().filter(|e| e.kind == k).count();
    let (sticks, slips) = (count(EventKind::Stick), count(EventKind::Slip));
    assert!(
        (29..=31).contains(&sticks) && slips.abs_diff(sticks) <= 1,
        "{sticks} sticks, {slips} slips"
    );
    let (period, _) = last_cycle(&tr, 10);
    assert!(
        (period - r.period).abs() <= 1e-6 * r.period,
        "{period} vs {}",
        r.period
    );
    // The amplitude from the largest bit speed of the last period: its least is -Omega0
    // exactly, on the plateau of the stick (a parabola through the plateau's edge would
    // dip below it).
    let w: Vec<f64> = (0..tr.len()).map(|k| tr.sample(k)[W]).collect();
    let last =
        tr.t.iter()
            .position(|&t| t >= tr.t[tr.len() - 1] - r.period)
            .unwrap();
    let k = (last.max(1)..w.len() - 1)
        .max_by(|&a, &b| w[a].total_cmp(&w[b]))
        .unwrap();
    let amp = 0.5 * (super::walk::vertex(&w, k).1 + b.criticality.omega0);
    assert!(
        (amp - r.amp_w).abs() <= 1e-6 * r.amp_w,
        "{amp} vs {}",
        r.amp_w
    );
    // The stick time of the last period, from the simulation's events.
    let last_stick = ev.iter().rposition(|e| e.kind == EventKind::Stick).unwrap();
    let slip = ev[last_stick..].iter().find(|e| e.kind == EventKind::Slip);
    if let Some(slip) = slip {
        let frac = (slip.t - ev[last_stick].t) / r.period;
        assert!(
            (frac - r.stick_fraction).abs() <= 1e-6,
            "{frac} vs {}",
            r.stick_fraction
        );
    }
}

/// At 25 rad/s the unstable cycle touches stick before its smooth fold: the branch
/// turns back at the touch (a nonsmooth fold, written as a fold row at the touch)
/// into stable stick-slip, which bounds the bistable range with the Hopf point; the
/// stop rule ends the branch on the next orbit. In that range the stick-slip cycle is an
/// attractor of `simulate`, beside the stable steady state.
#[test]
fn branch_turns_back_at_the_stick_touch_into_stable_stick_slip() {
    let b = branch_with(
        25.0,
        16,
        BranchOptions {
            window: (30e3, 80e3),
            stop_after: StopAfter::FoldAndTouch,
            ..Default::default()
        },
    );
    assert_eq!(b.end, BranchEnd::Stopped, "{:?}", b.stats);
    let k = b
        .rows
        .iter()
        .position(|r| r.special == Special::StickTouch)
        .expect("a stick touch");
    let (touch, fold, next) = (&b.rows[k], &b.rows[k + 1], &b.rows[k + 2]);
    assert_eq!(fold.special, Special::Fold);
    assert_eq!((fold.w0, fold.period), (touch.w0, touch.period));
    assert!(touch.w0 < b.criticality.w0 && !touch.stable);
    assert!(b.rows[..k].iter().all(|r| r.special != Special::Fold));
    assert!(
        next.w0 > touch.w0 && next.stable && next.stick_fraction > 0.0,
        "{next:?}"
    );
    assert_eq!(b.rows.len(), k + 3);
    for r in &b.rows {
        assert!(r.residual < 1e-10 && r.trivial_error < 1e-8, "{r:?}");
    }
    // In the bistable range: a run from the stable stick-slip cycle stays on it, and a
    // small kick of the steady state (stable below W0*) decays.
    assert!(next.w0 < b.criticality.w0);
    let m = model_at(&b, next.w0);
    let (tr, ev) = run_through(&m, &next.start, 20.0 * next.period, next.period / 4096.0);
    let events = ev.len();
    assert!(events >= 38, "{events} events in 20 periods");
    let (period, amp) = last_cycle(&tr, 5);
    assert!(
        (period - next.period).abs() <= 1e-6 * next.period,
        "{period} vs {}",
        next.period
    );
    assert!(
        (amp - next.amp_w).abs() <= 1e-6 * next.amp_w,
        "{amp} vs {}",
        next.amp_w
    );
    let mut u = m.steady_state();
    u[crate::system::W] += 0.05;
    let (tr, ev) = run_through(&m, &u, 150.0, 0.01);
    assert!(ev.is_empty());
    // At the rate of the steady state's rightmost root (to 10 %), as at 12 rad/s.
    let (a0, a1, rate) = kick_decay(&tr, next.period);
    let re = b.criticality.alpha_prime * (next.w0 - b.criticality.w0);
    assert!(a1 < a0 && rate < 0.0, "{a0} -> {a1}");
    assert!(
        (rate - re).abs() <= 0.1 * re.abs(),
        "decay rate {rate} vs Re lambda {re}"
    );
}

/// The Hopf point of the lobe that crosses the stability boundary at 9.13 rad/s near
/// 31 kN (frequency about 27 rad/s), found by the boundary search.
fn crossing_lobe_point(omega0: f64) -> (f64, f64) {
    use crate::boundary::{hopf_points, BoundaryOptions};
    use crate::stability::{StabilityOptions, Workspace};
    let g = std::sync::Arc::new(crate::Galerkin::new(16));
    let opts = BoundaryOptions {
        w0_range: (25e3, 35e3),
        scan: 60,
        stability: StabilityOptions::default(),
        residual_tol: 1e-12,
    };
    let pts = hopf_points(
        &Params::default(),
        omega0,
        &g,
        &mut Workspace::new(16),
        &opts,
    );
    let p = pts.first().expect("a Hopf point near 31 kN");
    (p.w0, p.omega)
}

/// The branch of the lobe crossing at 9.13 rad/s grazes before it sticks; past the
/// grazing it goes on as bit-bounce orbits, the first with a bounce of 0.2 % of the
/// period (the segmented solve). An independent run of `simulate` (the other pair, its
/// own event location) from a bounce orbit's start comes back to it after one period,
/// through one bounce and one recontact.
#[test]
fn branch_goes_on_past_grazing_as_bit_bounce_orbits() {
    let omega0 = 9.128205128205128;
    let (w0, om) = crossing_lobe_point(omega0);
    let g = std::sync::Arc::new(crate::Galerkin::new(16));
    let opts = BranchOptions {
        window: (10e3, 40e3),
        max_points: 70,
        ..Default::default()
    };
    let b = continue_from_hopf(&Params::default(), &g, omega0, w0, om, &opts).unwrap();
    assert_eq!(b.end, BranchEnd::MaxPoints, "{:?}", b.stats);
    let k = b
        .rows
        .iter()
        .position(|r| r.special == Special::Grazing)
        .expect("a grazing");
    assert!(b.rows[..k].iter().all(|r| r.special != Special::StickTouch));
    let past: Vec<&Orbit> = b.rows[k + 1..]
        .iter()
        .filter(|r| r.special == Special::None)
        .collect();
    assert!(past.len() > 10);
    assert!(
        (past[0].interrupted_fraction - 2e-3).abs() < 1e-4,
        "{:?}",
        past[0]
    );
    for r in &b.rows {
        assert!(r.residual < 1e-10 && r.trivial_error < 1e-8, "{r:?}");
    }
    for r in &past {
        assert_eq!(r.phases, "cutting,interrupted", "{r:?}");
        assert!(r.min_chip < 0.0 && r.stick_fraction == 0.0, "{r:?}");
    }
    assert!(past
        .windows(2)
        .all(|p| p[1].interrupted_fraction > p[0].interrupted_fraction));
    let r = past[past.len() / 2];
    let m = model_at(&b, r.w0);
    let (tr, ev) = run_through(&m, &r.start, r.period, r.period / 64.0);
    let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::Bounce, EventKind::Recontact]);
    let last = tr.len() - 1;
    assert!((tr.t[last] - r.period).abs() < 1e-9, "{}", tr.t[last]);
    let mut scale = vec![0.0; m.dim()];
    state_scales(&m, &mut scale);
    for (i, (a, b)) in tr.sample(last).iter().zip(&r.start).enumerate() {
        // The orbit is unstable (multipliers of about 20-40), so the defect of an
        // independent integration is its tolerance amplified (measured: 5e-9 of the
        // scales at most).
        assert!((a - b).abs() <= 1e-7 * scale[i], "u[{i}] {a} vs {b}");
    }
}

/// At 12 rad/s near 83 kN the stick-slip orbits begin to stick twice per period, and a
/// little higher the slip between the two sticks vanishes again. No test function
/// changes sign there (the stick time grows through both), so each change of the
/// phase sequence is located by bisection and written as a stick-touch row with the
/// sequence of the side it was approached from.
#[test]
fn a_second_stick_per_period_is_located_as_a_stick_touch() {
    let b = branch_with(
        12.0,
        16,
        BranchOptions {
            window: (40e3, 86e3),
            max_step: 0.4,
            ..Default::default()
        },
    );
    assert_eq!(b.end, BranchEnd::LeftRange, "{:?}", b.stats);
    let touches: Vec<usize> = (0..b.rows.len())
        .filter(|&i| b.rows[i].special == Special::StickTouch)
        .collect();
    assert_eq!(
        touches.len(),
        3,
        "{:?}",
        touches.iter().map(|&i| b.rows[i].w0).collect::<Vec<_>>()
    );
    let (one, two) = ("cutting,stick", "cutting,stick,cutting,stick");
    for (&i, (before, after)) in touches[1..].iter().zip([(one, two), (two, one)]) {
        let (t, next) = (&b.rows[i], &b.rows[i + 1]);
        assert_eq!(
            (t.phases.as_str(), next.phases.as_str()),
            (before, after),
            "{t:?}"
        );
        assert!(t.w0 > 80e3 && t.stable && next.stable);
        assert_eq!(b.rows[i - 1].phases, before);
        // The stick time grows through both: no test function changes sign there.
        assert!(b.rows[i - 1].stick_fraction < t.stick_fraction);
        assert!(t.stick_fraction < next.stick_fraction, "{t:?} {next:?}");
    }
    for r in &b.rows {
        assert!(r.residual < 1e-10 && r.trivial_error < 1e-8, "{r:?}");
    }
}

/// The bit-speed amplitude of an orbit that sticks is half of its largest bit speed
/// plus Omega0: while stuck `w = -Omega0` exactly, so no sample near the plateau may
/// pull the minimum below it. Checked on every sticking orbit of the branch against a
/// finely sampled simulation of one period from its start.
#[test]
fn the_amplitude_of_a_sticking_orbit_has_its_minimum_at_minus_omega0() {
    let b = nw12_through();
    let omega0 = b.criticality.omega0;
    let sticking: Vec<_> = b.rows.iter().filter(|r| r.stick_fraction > 0.0).collect();
    assert!(sticking.len() >= 10, "{} sticking orbits", sticking.len());
    for r in sticking {
        let m = model_at(b, r.w0);
        let (tr, _) = run_through(&m, &r.start, r.period, r.period / 8192.0);
        let w: Vec<f64> = (0..tr.len()).map(|k| tr.sample(k)[W]).collect();
        let k = (1..w.len() - 1)
            .max_by(|&a, &b| w[a].total_cmp(&w[b]))
            .unwrap();
        let (_, hi) = super::walk::vertex(&w, k);
        let amp = 0.5 * (hi + omega0);
        assert!(
            (amp - r.amp_w).abs() <= 1e-6 * r.amp_w,
            "W0 {}: amp_w {} against {amp}",
            r.w0,
            r.amp_w
        );
    }
}
