//! Tests of the step loop, the dense output and the events with both methods.

use super::dense::Dense;
use super::step_loop::reducible;
use super::*;

const METHODS: [Pair; 2] = [Pair::Dopri5, Pair::Dop853];

const G: f64 = 9.81;

/// Closure-defined test system; with `events` it has g = y[0] and always continues.
struct Fs<F> {
    n: usize,
    events: bool,
    f: F,
}
impl<F: Fn(f64, &[f64], &mut [f64])> System for Fs<F> {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.f)(t, y, dy)
    }
    fn n_events(&self) -> usize {
        usize::from(self.events)
    }
    fn switching(&self, _i: usize) -> Affine {
        Affine::new(0.0, &[(0, 1.0)])
    }
    fn on_event(&mut self, _i: usize, _d: i8, _t: f64, _y: &mut [f64]) -> EventAction {
        EventAction::Continue
    }
}
fn fs<F: Fn(f64, &[f64], &mut [f64])>(n: usize, events: bool, f: F) -> Fs<F> {
    Fs { n, events, f }
}
fn osc() -> impl System {
    fs(2, false, |_, y, d| {
        d[0] = y[1];
        d[1] = -y[0];
    })
}
fn decay() -> impl System {
    fs(1, false, |_, y, d| d[0] = -y[0])
}
/// y' = 2(t-1), g = y: y = (t-1)^2 + y(0) - 1 touches or dips just below zero.
fn graze() -> impl System {
    fs(1, true, |t, _, d| d[0] = 2.0 * (t - 1.0))
}

struct Ball {
    e: f64,
    dir: i8,
    stop: bool,
}
impl System for Ball {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -G;
    }
    fn n_events(&self) -> usize {
        1
    }
    fn switching(&self, _i: usize) -> Affine {
        Affine::new(0.0, &[(0, 1.0)])
    }
    fn event_direction(&self, _i: usize) -> i8 {
        self.dir
    }
    fn on_event(&mut self, _i: usize, _d: i8, _t: f64, y: &mut [f64]) -> EventAction {
        y[1] *= -self.e;
        if self.stop {
            EventAction::Stop
        } else {
            EventAction::Continue
        }
    }
}

type Samples = Vec<(f64, f64)>;

/// Solve from t = 0 to t1 on y; returns outcome, events and (t, y[0]) samples.
fn run<S: System>(
    sys: &mut S,
    y: &mut [f64],
    t1: f64,
    o: &Options,
    dt: Option<f64>,
) -> (Outcome, Vec<Event>, Samples) {
    let mut s = Integrator::new(sys.dim(), sys.n_events());
    let (mut ev, mut smp) = (Vec::new(), Vec::new());
    let mut observer = |t: f64, y: &[f64]| smp.push((t, y[0]));
    let req = SolveRequest {
        t0: 0.0,
        y,
        t_end: t1,
        opts: o,
        events: &mut ev,
        sample_dt: dt,
        sample_origin: 0.0,
        observer: &mut observer,
    };
    let r = s.solve(sys, req);
    (r, ev, smp)
}

fn tol(rtol: f64) -> Options {
    let atol = rtol;
    Options {
        rtol,
        atol,
        ..Options::default()
    }
}

fn ball(e: f64, dir: i8, stop: bool) -> Ball {
    Ball { e, dir, stop }
}

/// First impact time (s) of the ball dropped from 1 m.
fn t1() -> f64 {
    (2.0 / G).sqrt()
}

#[test]
fn harmonic_oscillator_accuracy_and_convergence() {
    for method in METHODS {
        let mut errs = Vec::new();
        for rtol in [1e-6, 1e-8, 1e-10] {
            let mut y = [1.0, 0.0];
            let (r, _, _) = run(
                &mut osc(),
                &mut y,
                20.0,
                &Options {
                    pair: method,
                    ..tol(rtol)
                },
                None,
            );
            assert_eq!((r.termination, r.t), (Termination::ReachedEnd, 20.0));
            errs.push((y[0] - 20f64.cos()).abs().max((y[1] + 20f64.sin()).abs()));
        }
        assert!(errs[2] < 1e-8, "{errs:?}");
        assert!(errs[0] > errs[1] && errs[1] > errs[2], "{errs:?}");
    }
}

#[test]
fn exponential_decay_and_dense_samples() {
    for method in METHODS {
        let mut y = [1.0];
        let (r, _, smp) = run(
            &mut decay(),
            &mut y,
            5.0,
            &Options {
                pair: method,
                ..tol(1e-10)
            },
            Some(0.1),
        );
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert!((y[0] - (-5f64).exp()).abs() < 1e-10);
        assert_eq!(smp.len(), 51);
        for (k, &(t, v)) in smp.iter().enumerate() {
            assert_eq!(t, k as f64 * 0.1, "sample times must be exact");
            assert!((v - (-t).exp()).abs() < 1e-8, "t={t}: {}", v - (-t).exp());
        }
        let st = r.stats;
        // 5(4): six per attempt; 8(5,3): eleven per attempt, one per accepted step,
        // three for the dense output (on every step: the sampler reads it).
        let want = match method {
            Pair::Dopri5 => 2 + 6 * (st.accepted + st.rejected),
            Pair::Dop853 => 2 + 11 * (st.accepted + st.rejected) + 4 * st.accepted,
        };
        assert_eq!(st.rhs_calls, want);
    }
}

/// One accepted step of size h of y' = -y from y = 1 with `method`; returns the
/// full continuous extension and the new state.
fn one_step(method: Pair, h: f64) -> (Dense, f64) {
    let (mut s, sys) = (Integrator::new(1, 0), decay());
    let opts = Options::default();
    let y0 = [1.0];
    let c = &mut s.core;
    sys.rhs(0.0, &y0, &mut c.k1);
    match method {
        Pair::Dopri5 => {
            s.dopri5.attempt(c, &sys, 0.0, h, &y0, &opts);
            s.dopri5.finish_accepted(c, &sys, h);
            s.dopri5.build_dense(c, &sys, 0.0, h, h, &y0);
        }
        Pair::Dop853 => {
            s.dop853.attempt(c, &sys, 0.0, h, &y0, &opts);
            s.dop853.finish_accepted(c, &sys, h);
            s.dop853.build_dense(c, &sys, 0.0, h, h, &y0);
        }
    }
    (c.dense.clone(), c.y_new[0])
}

/// Both extensions return the step's ends bit for bit and have their local order:
/// O(h^5) for 5(4) (halving h divides the error by ~32), O(h^8) for 8(5,3) (~256).
#[test]
fn dense_output_exact_at_ends_and_of_its_order() {
    for (method, hs, ratio) in [
        (Pair::Dopri5, [0.4, 0.2, 0.1], 20.0),
        (Pair::Dop853, [1.6, 0.8, 0.4], 150.0),
    ] {
        let mut errs = Vec::new();
        for h in hs {
            let (d, y_new) = one_step(method, h);
            let mut o = [0.0];
            d.eval(0.0, &mut o);
            assert_eq!(o[0], 1.0);
            d.eval(h, &mut o);
            assert_eq!(o[0], y_new);
            let mut e: f64 = 0.0;
            for th in [0.2, 0.4, 0.6, 0.8] {
                d.eval(th * h, &mut o);
                e = e.max((o[0] - (-th * h).exp()).abs());
            }
            errs.push(e);
        }
        assert!(
            errs[0] / errs[1] > ratio && errs[1] / errs[2] > ratio,
            "{method:?}: {errs:?}"
        );
    }
}

/// 8(5,3) converges with order 8 on the oscillator at fixed steps (errors fall by
/// ~256 per halving), 5(4) with order 5 (~32): checks the tableaux as used.
#[test]
fn fixed_step_orders() {
    for (method, ratio, steps) in [(Pair::Dopri5, 25.0, 20), (Pair::Dop853, 180.0, 4)] {
        let mut errs = Vec::new();
        for k in [1, 2, 4] {
            let n_steps = steps * k;
            let h = 4.0 / n_steps as f64;
            let sys = osc();
            let mut s = Integrator::new(2, 0);
            let opts = Options::default();
            let mut y = [1.0, 0.0];
            let mut t = 0.0;
            for _ in 0..n_steps {
                let c = &mut s.core;
                sys.rhs(t, &y, &mut c.k1);
                match method {
                    Pair::Dopri5 => {
                        s.dopri5.attempt(c, &sys, t, h, &y, &opts);
                    }
                    Pair::Dop853 => {
                        s.dop853.attempt(c, &sys, t, h, &y, &opts);
                    }
                }
                y.copy_from_slice(&c.y_new);
                t += h;
            }
            errs.push((y[0] - t.cos()).abs().max((y[1] + t.sin()).abs()));
        }
        assert!(
            errs[0] / errs[1] > ratio && errs[1] / errs[2] > ratio,
            "{method:?}: {errs:?}"
        );
    }
}

#[test]
fn bouncing_ball_impact_times() {
    for method in METHODS {
        let mut y = [1.0, 0.0];
        let t_end = t1() * (1.0 + 1.6 + 1.28) - 0.01; // just before the third impact
        let (r, ev, _) = run(
            &mut ball(0.8, -1, false),
            &mut y,
            t_end,
            &Options {
                pair: method,
                ..Options::default()
            },
            None,
        );
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert_eq!((ev.len(), r.stats.events), (2, 2));
        assert!((ev[0].t - t1()).abs() <= 1e-12, "{}", ev[0].t - t1());
        assert!(
            (ev[1].t - 2.6 * t1()).abs() <= 1e-10,
            "{}",
            ev[1].t - 2.6 * t1()
        );
        assert!(ev.iter().all(|e| e.direction == -1 && e.index == 0));
    }
}

/// The oscillator `y'' = -y` with `g = y[0]` and both directions reported: every zero of
/// the cosine is one event, with alternating directions; the restart sits provably past
/// each crossing, so no function re-fires at its restart point.
#[test]
fn a_fired_function_does_not_refire_at_its_restart_point() {
    for method in METHODS {
        let mut sys = fs(2, true, |_, y, d| {
            d[0] = y[1];
            d[1] = -y[0];
        });
        let mut y = [1.0, 0.0];
        let o = Options {
            pair: method,
            ..tol(1e-12)
        };
        let (r, ev, _) = run(&mut sys, &mut y, 20.0, &o, None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert_eq!(ev.len(), 6, "{ev:?}");
        for (k, e) in ev.iter().enumerate() {
            let exact = (k as f64 + 0.5) * std::f64::consts::PI;
            assert!((e.t - exact).abs() < 1e-9, "zero {k}: {}", e.t - exact);
            assert_eq!(e.direction, if k % 2 == 0 { -1 } else { 1 });
        }
    }
}

/// An elastic ball reverses its motion at each impact, so the height crosses back
/// upward right after: falling events only, and every impact is found exactly.
#[test]
fn elastic_ball_reports_every_impact() {
    for method in METHODS {
        let mut y = [1.0, 0.0];
        let o = Options {
            pair: method,
            ..Options::default()
        };
        let (r, ev, _) = run(&mut ball(1.0, -1, false), &mut y, 20.0 * t1(), &o, None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert_eq!(ev.len(), 10, "{ev:?}");
        for (k, e) in ev.iter().enumerate() {
            let exact = (2 * k + 1) as f64 * t1();
            assert!((e.t - exact).abs() < 1e-10, "bounce {k}: {}", e.t - exact);
        }
    }
}

/// `y = t^2` from `y(0) = 0`: the function starts exactly at zero with zero slope and
/// moves to its side (the bit speed at a slip instant does this): a touch within
/// round-off, no event.
#[test]
fn a_start_at_zero_with_zero_slope_is_silent() {
    for method in METHODS {
        let mut sys = fs(1, true, |t, _, d| d[0] = 2.0 * t);
        let mut y = [0.0];
        let o = Options {
            pair: method,
            ..Options::default()
        };
        let (r, ev, _) = run(&mut sys, &mut y, 2.0, &o, None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert!(ev.is_empty(), "{ev:?}");
        assert!((y[0] - 4.0).abs() < 1e-12);
    }
}

/// `y = (t-1)^2` as integrated: the computed solution touches zero at t = 1 up to the
/// rounding accumulated over the run, so it either stays non-negative (no event) or
/// dips by a rounding error (one bounce and its return, within 1e-7 s of the touch);
/// never chatter, never a hang.
#[test]
fn a_grazing_touch_fires_nothing_or_one_pair_at_the_touch() {
    for method in METHODS {
        let mut y = [1.0];
        let (r, ev, _) = run(
            &mut graze(),
            &mut y,
            3.0,
            &Options {
                pair: method,
                ..Options::default()
            },
            None,
        );
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert!(ev.is_empty() || ev.len() == 2, "{ev:?}");
        for e in &ev {
            assert!((e.t - 1.0).abs() < 1e-7, "{ev:?}");
        }
        assert!(r.stats.accepted + r.stats.rejected < 50, "{:?}", r.stats);
        assert!((y[0] - 4.0).abs() < 1e-12);
    }
}

#[test]
fn grazing_just_below_zero_does_not_chatter() {
    for method in METHODS {
        // y = (t-1)^2 - 1e-14; steps of 0.25 put a step end inside the dip at t = 1.
        let o = Options {
            h0: Some(0.25),
            h_max: 0.25,
            pair: method,
            ..Options::default()
        };
        let mut y = [1.0 - 1e-14];
        let (r, ev, _) = run(&mut graze(), &mut y, 3.0, &o, None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert_eq!(ev.len(), 2, "{ev:?}");
        assert_eq!((ev[0].direction, ev[1].direction), (-1, 1));
        // The integrated y carries up to 1e-14 of rounding (a few steps of increments
        // ~1 with weights up to 6), which moves roots 1e-7 from the minimum by up to
        // (rounding) / (2e-7).
        for (e, exact) in ev.iter().zip([1.0 - 1e-7, 1.0 + 1e-7]) {
            assert!((e.t - exact).abs() < 5e-8, "{ev:?}");
        }
        assert!(r.stats.accepted < 100, "{:?}", r.stats);
    }
}

/// A dip below zero inside one long step (steps of 0.5 s, the dip centred inside a
/// step) is found at every depth down to 1e-12, with both crossings located.
#[test]
fn a_dip_inside_one_step_is_found_at_any_depth() {
    for method in METHODS {
        for depth in [1e-2, 1e-4, 1e-6, 1e-9, 1e-12] {
            let o = Options {
                h0: Some(0.4),
                h_max: 0.4,
                pair: method,
                ..tol(1e-12)
            };
            let mut y = [1.0 - depth];
            let (r, ev, _) = run(&mut graze(), &mut y, 2.0, &o, None);
            assert_eq!(r.termination, Termination::ReachedEnd);
            assert_eq!(ev.len(), 2, "depth {depth}: {ev:?}");
            let s = depth.sqrt();
            for (e, exact) in ev.iter().zip([1.0 - s, 1.0 + s]) {
                // y is exact up to the rounding of a few steps (<= 1e-14 here), which
                // moves the roots by at most 1e-14 / (2 sqrt(depth)).
                let allowed = 1e-11 + 0.5e-14 / s;
                assert!((e.t - exact).abs() < allowed, "depth {depth}: {ev:?}");
            }
        }
    }
}

/// A linear system with an exact observables chain, shaped like the drill string:
/// `p0' = p1`, `p1' = -p0 + z.q`, `q' = M q + p0 b` (q of dimension 5): then
/// `l_k = z_k.q` with `z_{k+1} = M^T z_k` is a chain over the direct `p0, p1`.
struct Chain {
    m: [[f64; 5]; 5],
    b: [f64; 5],
    z: [f64; 15],
    zb: [f64; 3],
}
impl Chain {
    fn new() -> Self {
        let mut m = [[0.0; 5]; 5];
        for i in 0..5 {
            for j in 0..5 {
                m[i][j] =
                    ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5 - if i == j { 2.0 } else { 0.0 };
            }
        }
        let b = [0.3, -0.2, 0.5, 0.1, -0.4];
        let mut z = [0.0; 15];
        let mut cur = [1.0, 0.5, -0.25, 0.75, 0.2];
        let mut zb = [0.0; 3];
        for k in 0..3 {
            z[5 * k..5 * k + 5].copy_from_slice(&cur);
            zb[k] = (0..5).map(|i| cur[i] * b[i]).sum();
            let mut next = [0.0; 5];
            for j in 0..5 {
                next[j] = (0..5).map(|i| m[i][j] * cur[i]).sum();
            }
            cur = next;
        }
        // Level k's derivative needs z_{k+1} = M^T z_k, for k up to 2: stored z_1..z_3.
        Chain { m, b, z, zb }
    }
}
impl System for Chain {
    fn dim(&self) -> usize {
        7
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        d[1] = -y[0] + (0..5).map(|i| self.z[i] * y[2 + i]).sum::<f64>();
        for i in 0..5 {
            d[2 + i] = (0..5).map(|j| self.m[i][j] * y[2 + j]).sum::<f64>() + y[0] * self.b[i];
        }
    }
    fn n_events(&self) -> usize {
        1
    }
    fn switching(&self, _i: usize) -> Affine {
        Affine::new(0.0, &[(0, 1.0), (1, 0.1)])
    }
    fn on_event(&mut self, _i: usize, _d: i8, _t: f64, _y: &mut [f64]) -> EventAction {
        EventAction::Continue
    }
    fn observables(&self) -> Option<Observables<'_>> {
        Some(Observables {
            direct: &[0, 1],
            start: 2,
            len: 5,
            weights: &self.z,
        })
    }
    fn observable_rhs(&self, _t: f64, o: &[f64], levels: usize, d: &mut [f64]) {
        // o = (p0, p1, l1, l2, l3): l_k' = (M^T z_k).q + p0 (z_k.b) = l_{k+1} + p0 zb_k.
        d[0] = o[1];
        d[1] = -o[0] + o[2];
        for k in 1..levels {
            d[1 + k] = o[2 + k] + o[0] * self.zb[k - 1];
        }
    }
}

/// The extension of the switching inputs from the observables chain equals the full
/// 7th-order extension (three more right-hand sides) to rounding, on steps of every
/// size, and a run with it finds the same events as one with the full extension.
#[test]
fn reduced_dense_output_matches_the_full_extension() {
    let sys = Chain::new();
    let mut s = Integrator::new(7, 1);
    let opts = Options::default();
    let y0 = [0.3, -0.1, 0.2, -0.4, 0.1, 0.5, -0.3];
    for h in [1e-3, 1e-2, 0.1, 0.5] {
        let c = &mut s.core;
        c.loc.start(&y0, |i| sys.switching(i));
        c.refresh_inputs();
        assert!(reducible::<dop853::Dop853, _>(&sys, c, &opts));
        sys.rhs(0.0, &y0, &mut c.k1);
        s.dop853.attempt(c, &sys, 0.0, h, &y0, &opts);
        s.dop853.finish_accepted(c, &sys, h);
        assert!(s.dop853.switching_rows(c, &sys, 0.0, h, &y0));
        let rows = c.rows.clone();
        s.dop853.build_dense(c, &sys, 0.0, h, h, &y0);
        for (&i, row) in c.inputs.iter().zip(&rows) {
            // The rows are sums of stages times coefficients up to ~20 that cancel to a
            // high power of h: both are exact to the rounding of those terms, ~eps h
            // times the terms of f (here of the size of the state).
            let scale = h * y0.iter().map(|v| v.abs()).sum::<f64>();
            assert_eq!((row[0], row[1]), (c.dense.y0[i], c.dense.y1[i]));
            for k in 0..6 {
                let (a, b) = (row[2 + k], c.dense.r[k][i]);
                assert!(
                    (a - b).abs() <= 1e-13 * scale,
                    "h {h} comp {i} r{}: {a} vs {b}",
                    k + 3
                );
                if k < 2 {
                    assert_eq!(a, b, "the Hermite part is the same formula");
                }
            }
        }
    }
    let go = |lazy_dense: bool| {
        let mut y = y0;
        let o = Options {
            lazy_dense,
            ..tol(1e-10)
        };
        let (r, ev, _) = run(&mut Chain::new(), &mut y, 20.0, &o, None);
        (r, ev)
    };
    let ((lazy, ev_lazy), (full, ev_full)) = (go(true), go(false));
    assert!(ev_lazy.len() >= 4, "{ev_lazy:?}");
    assert_eq!(ev_lazy.len(), ev_full.len());
    for (a, b) in ev_lazy.iter().zip(&ev_full) {
        assert_eq!((a.index, a.direction), (b.index, b.direction));
        // Both are located to the event tolerance (1e-12 s) on polynomials that agree to
        // rounding.
        assert!((a.t - b.t).abs() < 2e-12, "{a:?} {b:?}");
    }
    assert_eq!(lazy.stats.dense_builds, lazy.stats.events);
    assert_eq!(full.stats.dense_builds, full.stats.accepted);
    assert!(lazy.stats.rhs_calls < full.stats.rhs_calls);
}

#[test]
fn blowup_ends_cleanly_near_singularity() {
    for method in METHODS {
        let mut y = [1.0];
        let mut sys = fs(1, false, |_, y, d| d[0] = y[0] * y[0]);
        let (r, _, _) = run(
            &mut sys,
            &mut y,
            2.0,
            &Options {
                pair: method,
                ..Options::default()
            },
            None,
        );
        match r.termination {
            Termination::NonFinite { t } | Termination::StepTooSmall { t, .. } => {
                assert!((t - 1.0).abs() < 1e-6 && t == r.t, "t = {t}")
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(y[0].is_finite());
    }
}

#[test]
fn nan_in_rhs_is_reported_not_panicked() {
    for method in METHODS {
        let mut sqrt = fs(1, false, |t, _, d| d[0] = (0.5 - t).sqrt());
        let mut y = [0.0];
        let (r, _, _) = run(
            &mut sqrt,
            &mut y,
            1.0,
            &Options {
                pair: method,
                ..Options::default()
            },
            None,
        );
        let ok = matches!(r.termination, Termination::NonFinite { t } if t <= 0.5);
        assert!(ok && y[0].is_finite(), "{r:?}");
    }
}

#[test]
fn atol_scale_is_per_component() {
    for method in METHODS {
        // y0 ~ 1 is controlled by atol = 1e-6; the faster y1 ~ 1e-9 sits far below atol
        // and is uncontrolled, unless its atol is scaled down to 1e-18.
        let sys = || {
            fs(2, false, |_, y, d| {
                d[0] = -y[0];
                d[1] = -3.0 * y[1];
            })
        };
        let o = Options {
            rtol: 1e-14,
            atol: 1e-6,
            pair: method,
            ..Options::default()
        };
        let mut solver = Integrator::new(2, 0);
        let run = |s: &mut Integrator| {
            let mut y = [1.0, 1e-9];
            let (mut ev, mut obs) = (Vec::new(), |_: f64, _: &[f64]| {});
            let req = SolveRequest {
                t0: 0.0,
                y: &mut y,
                t_end: 1.0,
                opts: &o,
                events: &mut ev,
                sample_dt: None,
                sample_origin: 0.0,
                observer: &mut obs,
            };
            let r = s.solve(&mut sys(), req);
            let e1 = ((y[1] - 1e-9 * (-3f64).exp()) / 1e-9).abs();
            (r.stats.accepted, e1)
        };
        let (steps_plain, e1_plain) = run(&mut solver);
        solver.set_atol_scale(Some(&[1.0, 1e-12]));
        let (steps_scaled, e1) = run(&mut solver);
        assert!(
            steps_scaled > 2 * steps_plain,
            "{steps_scaled} vs {steps_plain}"
        );
        assert!(e1 < 1e-8 && e1 < 1e-3 * e1_plain, "{e1} vs {e1_plain}");
        solver.set_atol_scale(None);
        assert_eq!(run(&mut solver), (steps_plain, e1_plain));
    }
}

#[test]
fn max_steps_is_reported() {
    for method in METHODS {
        let mut y = [1.0, 0.0];
        let o = Options {
            max_steps: 5,
            pair: method,
            ..Options::default()
        };
        let (r, _, _) = run(&mut osc(), &mut y, 20.0, &o, None);
        let ok = matches!(r.termination, Termination::MaxSteps { t } if t < 20.0);
        assert!(ok && r.stats.accepted + r.stats.rejected == 5, "{r:?}");
    }
}

#[test]
fn stop_action_ends_at_event_and_samples_up_to_it() {
    for method in METHODS {
        let mut y = [1.0, 0.0];
        let o = Options {
            pair: method,
            ..Options::default()
        };
        let (r, ev, smp) = run(&mut ball(0.8, -1, true), &mut y, 10.0, &o, Some(0.1));
        assert_eq!(r.termination, Termination::Stopped);
        assert_eq!((ev.len(), r.t), (1, ev[0].t));
        assert!((r.t - t1()).abs() <= 1e-12);
        assert!(
            y[0].abs() < 1e-9 && y[1] > 0.0,
            "on_event's state is returned: {y:?}"
        );
        assert_eq!(smp.len(), 5); // t = 0.0 ..= 0.4 < 0.4515
    }
}

#[test]
fn observer_samples_exact_times_across_events() {
    for method in METHODS {
        let mut y = [1.0, 0.0];
        let o = Options {
            pair: method,
            ..Options::default()
        };
        let (r, ev, smp) = run(&mut ball(0.8, -1, false), &mut y, 1.5, &o, Some(0.01));
        assert_eq!((r.termination, ev.len()), (Termination::ReachedEnd, 2));
        assert_eq!(smp.len(), 151);
        let (ta, tb) = (t1(), 2.6 * t1());
        for (k, &(t, h)) in smp.iter().enumerate() {
            assert_eq!(t, k as f64 * 0.01);
            let exact = if t <= ta {
                1.0 - 0.5 * G * t * t
            } else if t <= tb {
                0.8 * G * ta * (t - ta) - 0.5 * G * (t - ta).powi(2)
            } else {
                continue;
            };
            assert!((h - exact).abs() < 1e-8, "t={t}: {}", h - exact);
        }
    }
}
