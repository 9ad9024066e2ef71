//! The walk along a branch (see [`super::branch`]): the Hopf row, the first orbit on
//! the amplitude law, predictor-corrector steps, and the special points located between
//! two orbits.

use super::branch::flow_end;
use super::branch::{dot, normalise, Fail, Point, Problem, Section};
use super::floquet::{eigenvalues, Multipliers};
use super::shoot::flow;
use super::{BranchEnd, Orbit, OrbitStats, Special};
use crate::criticality::{HopfCriticality, HopfNormalForm};
use crate::system::{Model, W, X};
use faer::linalg::solvers::Solve;
use faer::{Col, Mat};
use std::f64::consts::PI;

/// Half of max - min and the min of a periodic sequence, each extremum refined by the
/// parabola through it and its two neighbours.
fn extremes(y: &[f64]) -> (f64, f64) {
    let n = y.len();
    let refine = |k: usize| vertex(y, k).1;
    let arg = |better: fn(f64, f64) -> bool| {
        (0..n).fold(0, |k, j| if better(y[j], y[k]) { j } else { k })
    };
    let (hi, lo) = (refine(arg(|a, b| a > b)), refine(arg(|a, b| a < b)));
    (0.5 * (hi - lo), lo)
}

/// The vertex of the parabola through the samples `k - 1, k, k + 1` of the periodic
/// sequence `y`: its offset from `k` (in samples) and its value (`(0, y[k])` on a line).
pub(super) fn vertex(y: &[f64], k: usize) -> (f64, f64) {
    let n = y.len();
    let (a, b, c) = (y[(k + n - 1) % n], y[k], y[(k + 1) % n]);
    let curv = a - 2.0 * b + c;
    if curv == 0.0 {
        (0.0, b)
    } else {
        (0.5 * (a - c) / curv, b - (c - a) * (c - a) / (8.0 * curv))
    }
}

/// A test function along the branch: its sign changes at a special point.
type Test<'a> = &'a dyn Fn(&Point) -> f64;

/// Which side of zero (for sign changes of test functions).
pub(super) fn side(x: f64) -> bool {
    x > 0.0
}

impl Problem<'_> {
    /// The row of the orbit at `z`: its amplitudes and minima from `samples` points of
    /// one period, with the multipliers.
    fn row(
        &self,
        z: &[f64],
        residual: f64,
        mult: &Multipliers,
        special: Special,
        stats: &mut OrbitStats,
    ) -> Result<Orbit, Fail> {
        let (u0, period, value) = self.unscale(z);
        let m = self.model(value)?;
        let n = self.opts.samples;
        let (mut x, mut w, mut chip) = (
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
        );
        let mut obs = |_: f64, u: &[f64]| {
            x.push(u[X]);
            w.push(u[W]);
            chip.push(Model::contact(u));
        };
        let mut u = u0.clone();
        let log = flow(
            &m,
            &mut u,
            (period, self.switched.get()),
            &self.flow_opts,
            Some((n, &mut obs)),
            stats,
        )
        .map_err(flow_end)?;
        let seg = log.segments(period);
        // The sample at t = T repeats the one at 0.
        for v in [&mut x, &mut w, &mut chip] {
            v.truncate(n);
        }
        let (amp_x, _) = extremes(&x);
        let (mut amp_w, min_w) = extremes(&w);
        let (_, min_chip) = extremes(&chip);
        let omega0 = m.params.omega0;
        if seg.stick > 0.0 {
            // Stuck, w is -Omega0 exactly: the parabola through a sample at the edge of
            // the plateau would dip below it and make the amplitude too large.
            amp_w -= 0.5 * (-omega0 - min_w);
        }
        Ok(Orbit {
            omega0,
            w0: m.params.w0,
            value,
            period,
            amp_x,
            amp_w,
            min_chip: min_chip / m.derived.c0,
            // Stuck is exactly 0 (the parabola through a sample at the plateau's edge
            // would dip below it).
            min_speed: if seg.stick > 0.0 {
                0.0
            } else {
                (omega0 + min_w) / omega0
            },
            floquet_max: mult.max_modulus(),
            stable: mult.n_unstable() == 0,
            n_unstable: mult.n_unstable(),
            special,
            phases: seg.phases,
            stick_fraction: seg.stick,
            interrupted_fraction: seg.interrupted,
            residual,
            trivial_error: if special == Special::Fold {
                mult.fold_trivial_error()
            } else {
                mult.trivial_error()
            },
            start: u0,
            newton_iterations: 0,
            steps: 0,
        })
    }

    /// The orbit `z` (corrected on `sec`, with `border` the previous tangent) made a
    /// point: its variational flow, multipliers, tangent and row.
    pub(super) fn accept(
        &self,
        z: Vec<f64>,
        (residual, iterations): (f64, u32),
        sec: &Section,
        border: &[f64],
        special: Special,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        let d = self.d;
        let (jac, lin, _) = self.linearise(&z, stats)?;
        let mult = Multipliers::of(&lin.monodromy, d).ok_or(BranchEnd::LinearAlgebraFailed)?;
        let e = Col::from_fn(d + 2, |i| if i == d + 1 { 1.0 } else { 0.0 });
        let t = self.bordered(&jac, sec, border).partial_piv_lu().solve(e);
        let mut tangent: Vec<f64> = (0..d + 2).map(|i| t[i]).collect();
        if !tangent.iter().all(|x| x.is_finite()) {
            return Err(BranchEnd::LinearAlgebraFailed);
        }
        normalise(&mut tangent);
        let row = self.row(&z, residual, &mult, special, stats)?;
        Ok(Point {
            z,
            jac,
            mult,
            tangent,
            row,
            iterations,
            curvature: None,
        })
    }

    /// The corrected orbit at arclength `s` from `k` along its tangent.
    pub(super) fn step_to(
        &self,
        k: &Point,
        s: f64,
        sec: &Section,
        special: Special,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        let z_pred: Vec<f64> = k.z.iter().zip(&k.tangent).map(|(z, t)| z + s * t).collect();
        // Start on the hyperplane, bent by the curvature's part across the tangent.
        let mut start = z_pred.clone();
        if let Some(c) = &k.curvature {
            let along = dot(c, &k.tangent);
            for ((x, ci), ti) in start.iter_mut().zip(c).zip(&k.tangent) {
                *x += 0.5 * s * s * (ci - along * ti);
            }
        }
        let (z, r, it) = self.correct((&z_pred, &start), &k.tangent, &k.jac, sec, stats)?;
        let mut p = self.accept(z, (r, it), sec, &k.tangent, special, stats)?;
        p.curvature = Some(
            p.tangent
                .iter()
                .zip(&k.tangent)
                .map(|(a, b)| (a - b) / s)
                .collect(),
        );
        Ok(p)
    }

    /// The point between `k` (arclength 0) and `far` (arclength `s_hi`, along `k`'s
    /// tangent) where `test` (of opposite signs there) vanishes: the Illinois method.
    /// Each trial is corrected on the hyperplane of its arclength from the
    /// interpolation of the bracket's ends, with the Jacobian of the nearer end.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate(
        &self,
        (k, far, s_hi): (&Point, &Point, f64),
        sec: &Section,
        test: &dyn Fn(&Point) -> f64,
        tol: f64,
        special: Special,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        // A bracket end: arclength, test value, orbit, Jacobian.
        type End = (f64, f64, Vec<f64>, Mat<f64>);
        let mut lo: End = (0.0, test(k), k.z.clone(), k.jac.clone());
        let mut hi: End = (s_hi, test(far), far.z.clone(), far.jac.clone());
        let before = *stats;
        let mut last = 0i8;
        let mut best: Option<Point> = None;
        for _ in 0..60 {
            let s = (lo.0 * hi.1 - hi.0 * lo.1) / (hi.1 - lo.1);
            let frac = (s - lo.0) / (hi.0 - lo.0);
            let start: Vec<f64> =
                lo.2.iter()
                    .zip(&hi.2)
                    .map(|(a, b)| a + frac * (b - a))
                    .collect();
            let z_pred: Vec<f64> = k.z.iter().zip(&k.tangent).map(|(z, t)| z + s * t).collect();
            let jac = if frac < 0.5 { &lo.3 } else { &hi.3 };
            stats.locate_solves += 1;
            let (z, r, it) = self.correct((&z_pred, &start), &k.tangent, jac, sec, stats)?;
            let p = self.accept(z, (r, it), sec, &k.tangent, special, stats)?;
            let f = test(&p);
            let done = f.abs() <= tol || (hi.0 - lo.0) <= 1e-12 * s_hi;
            let end = (s, f, p.z.clone(), p.jac.clone());
            best = Some(p);
            if done {
                break;
            }
            if side(f) == side(lo.1) {
                lo = end;
                if last == -1 {
                    hi.1 *= 0.5;
                }
                last = -1;
            } else {
                hi = end;
                if last == 1 {
                    lo.1 *= 0.5;
                }
                last = 1;
            }
        }
        let mut p = best.ok_or(BranchEnd::LinearAlgebraFailed)?;
        p.row.charge(&before, stats);
        Ok(p)
    }

    /// The Hopf row of `crit` (amplitude 0; multipliers `exp(lambda T)` of the other
    /// eigenvalues).
    fn hopf_row(&self, crit: &HopfCriticality, nf: &HopfNormalForm) -> Result<Orbit, Fail> {
        let period = 2.0 * PI / crit.omega;
        let mut eig = eigenvalues(&nf.jacobian).ok_or(BranchEnd::LinearAlgebraFailed)?;
        for _ in 0..2 {
            let k = (0..eig.len())
                .min_by(|&a, &b| {
                    let da = (eig[a].re.abs() + (eig[a].im.abs() - crit.omega).abs()).abs();
                    let db = (eig[b].re.abs() + (eig[b].im.abs() - crit.omega).abs()).abs();
                    da.total_cmp(&db)
                })
                .ok_or(BranchEnd::LinearAlgebraFailed)?;
            eig.remove(k);
        }
        let n_unstable = eig.iter().filter(|l| l.re > 0.0).count() as u32;
        let floquet_max = eig
            .iter()
            .map(|l| (l.re * period).exp())
            .fold(0.0, f64::max);
        Ok(Orbit {
            omega0: nf.model.params.omega0,
            w0: nf.model.params.w0,
            value: crit.value,
            period,
            amp_x: 0.0,
            amp_w: 0.0,
            min_chip: 1.0,
            min_speed: 1.0,
            floquet_max,
            stable: n_unstable == 0,
            n_unstable,
            special: Special::Hopf,
            phases: "cutting".into(),
            stick_fraction: 0.0,
            interrupted_fraction: 0.0,
            residual: crit.re_lambda.abs() / crit.omega,
            trivial_error: 0.0,
            start: nf.model.steady_state(),
            newton_iterations: 0,
            steps: 0,
        })
    }

    /// The first orbit: from the linear prediction `u_ss + 2 r Re (q e^{-i arg q_w})`
    /// (`r = A_w / (2 |q_w|)`, `A_w` the start amplitude) at the W0 of the amplitude
    /// law `A_w^2 = k_w (W0 - W0*)`, corrected at its amplitude. The phase puts the
    /// start at the bit speed's maximum, the point of the cycle farthest from stick.
    fn first(
        &self,
        crit: &HopfCriticality,
        nf: &HopfNormalForm,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        let a_w = self.opts.start_amplitude * nf.model.params.omega0;
        let w1 = crit.value + a_w * a_w / crit.k_w;
        let (lo, hi) = self.opts.window;
        if !(lo..=hi).contains(&w1) {
            return Err(BranchEnd::LeftRange);
        }
        let q = &nf.lyapunov.pair.q;
        let r = a_w / (2.0 * q[W].norm());
        let mut u = self.model(w1)?.steady_state();
        let (qw, qn) = (q[W], q[W].norm());
        for (ui, qi) in u.iter_mut().zip(q) {
            *ui += 2.0 * r * (qi.re * qw.re + qi.im * qw.im) / qn;
        }
        let z_guess = self.scale(&u, 2.0 * PI / crit.omega, w1);
        let sec = self.section(&z_guess)?;
        // The correction keeps the distance from the Hopf point along the prediction
        // (the amplitude), not W0: at fixed W0 the amplitude direction is nearly
        // singular near the Hopf point (its multiplier tends to 1).
        let z_hopf = self.scale(&nf.model.steady_state(), 2.0 * PI / crit.omega, crit.value);
        let mut away: Vec<f64> = z_guess.iter().zip(&z_hopf).map(|(a, b)| a - b).collect();
        normalise(&mut away);
        let (jac, ..) = self.linearise(&z_guess, stats)?;
        let (z, res, it) = self.correct((&z_guess, &z_guess), &away, &jac, &sec, stats)?;
        self.accept(z, (res, it), &sec, &away, Special::None, stats)
    }

    /// Walks the branch from the Hopf point of `crit`, pushing its rows; returns why it
    /// ended (`Err` for a failure, `Ok` for a regular end).
    pub(super) fn walk(
        &self,
        crit: &HopfCriticality,
        nf: &HopfNormalForm,
        rows: &mut Vec<Orbit>,
        stats: &mut OrbitStats,
    ) -> Result<BranchEnd, Fail> {
        let o = self.opts;
        rows.push(self.hopf_row(crit, nf)?);
        let before = *stats;
        let mut k = self.first(crit, nf, stats)?;
        k.row.charge(&before, stats);
        let mut before = *stats;
        let mut ds = o.step;
        // Every end keeps the last accepted orbit `k`.
        loop {
            if rows.len() + 1 >= o.max_points {
                rows.push(k.row);
                return Ok(BranchEnd::MaxPoints);
            }
            if o.stop_after.met(rows) {
                rows.push(k.row);
                return Ok(BranchEnd::Stopped);
            }
            let sec = match self.section(&k.z) {
                Ok(sec) => sec,
                Err(e) => {
                    rows.push(k.row);
                    return Err(e);
                }
            };
            // A location that fails (a corrector across a sharp turn of the branch)
            // refuses the step, as a corrector that fails does: a shorter step
            // brackets the point more tightly.
            let (new, end, between) = match self.try_step(&k, ds, &sec, &mut before, stats) {
                Ok(Some(found)) => found,
                Ok(None) => {
                    rows.push(k.row);
                    return Ok(BranchEnd::LeftRange);
                }
                Err(BranchEnd::LeftRange) if ds <= o.min_step => {
                    rows.push(k.row);
                    return Ok(BranchEnd::LeftRange);
                }
                Err(e) if ds * 0.5 < o.min_step => {
                    rows.push(k.row);
                    return Err(e);
                }
                Err(_) => {
                    stats.refused_steps += 1;
                    ds *= 0.5;
                    continue;
                }
            };
            if let Some(end) = end {
                rows.push(k.row);
                rows.extend(between.into_iter().map(|(_, r)| r));
                if !o.through_switches {
                    rows.push(new.row);
                    return Ok(end);
                }
                // The first touch: the branch goes on through the switches.
                k = self.pass_touch(new, ds, rows, stats)?;
                k.row.charge(&before, stats);
                before = *stats;
                continue;
            }
            let iterations = new.iterations;
            rows.push(std::mem::replace(&mut k, new).row);
            rows.extend(between.into_iter().map(|(_, r)| r));
            // A chord iteration (one plain flow) costs a twentieth of the variational
            // flow of an orbit: longer steps that need a few more iterations pay.
            ds = match iterations {
                0..=6 => (ds * 1.5).min(o.max_step),
                7..=9 => ds,
                _ => (ds * 0.6).max(o.min_step),
            };
        }
    }

    /// One step of arclength `ds` from `k`: the new orbit (its work charged since
    /// `before`), or `None` when it lies outside the W0 window; then what lies between,
    /// as [`Problem::locate_in_step`].
    #[allow(clippy::type_complexity)]
    fn try_step(
        &self,
        k: &Point,
        ds: f64,
        sec: &Section,
        before: &mut OrbitStats,
        stats: &mut OrbitStats,
    ) -> Result<Option<(Point, Option<BranchEnd>, Vec<(f64, Orbit)>)>, Fail> {
        let mut p = self.step_to(k, ds, sec, Special::None, stats)?;
        p.row.charge(before, stats);
        *before = *stats;
        let (lo, hi) = self.opts.window;
        if !(lo..=hi).contains(&p.row.value) {
            return Ok(None);
        }
        self.locate_in_step(k, p, sec, stats).map(Some)
    }

    /// What lies between `k` and `new`, in arclength order: the
    /// grazing and stick touches, and the fold, period-doubling and torus points on
    /// each side of them (the multipliers and the tangent jump at a touch, so their
    /// tests are not watched across one). On the smooth branch the first touch
    /// replaces `new`, with the end it stands for.
    #[allow(clippy::type_complexity)]
    fn locate_in_step(
        &self,
        k: &Point,
        mut new: Point,
        sec: &Section,
        stats: &mut OrbitStats,
    ) -> Result<(Point, Option<BranchEnd>, Vec<(f64, Orbit)>), Fail> {
        let mut between = Vec::new();
        let mut from: Option<(Point, f64, Special)> = None;
        loop {
            let (base, s0, skip) = match &from {
                Some((p, s, special)) => (p, *s, Some(*special)),
                None => (k, 0.0, None),
            };
            let s_new = self.arclength(base, &new);
            let Some(t) = self.touch_between(base, &new, s_new, skip, sec, stats)? else {
                let rest = self.specials_between(base, &new, s_new, sec, stats)?;
                between.extend(rest.into_iter().map(|(s, r)| (s0 + s, r)));
                if from.is_some() {
                    // A kink of the branch: its curvature is not a guide across it.
                    new.curvature = None;
                }
                return Ok((new, None, between));
            };
            let s_t = self.arclength(base, &t);
            let rest = self.specials_between(base, &t, s_t, sec, stats)?;
            between.extend(rest.into_iter().map(|(s, r)| (s0 + s, r)));
            if !self.switched.get() {
                let end = self.touch(&t);
                return Ok((t, end, between));
            }
            between.push((s0 + s_t, t.row.clone()));
            let special = t.row.special;
            from = Some((t, s0 + s_t, special));
        }
    }

    /// The fold, period-doubling and torus points between `k` and `new` (at arclength
    /// `s_new`), located, with their arclengths, in arclength order.
    fn specials_between(
        &self,
        k: &Point,
        new: &Point,
        s_new: f64,
        sec: &Section,
        stats: &mut OrbitStats,
    ) -> Result<Vec<(f64, Orbit)>, Fail> {
        let d = self.d;
        let mut between = Vec::new();
        let tests: [(Special, Test<'_>, f64); 3] = [
            (Special::Fold, &|p: &Point| p.tangent[d + 1], 1e-9),
            (
                Special::PeriodDoubling,
                &|p: &Point| p.mult.period_doubling_test(),
                1e-9,
            ),
            (Special::Torus, &|p: &Point| p.mult.torus_test(), 1e-9),
        ];
        for (special, test, tol) in tests {
            let (f0, f1) = (test(k), test(new));
            if side(f0) != side(f1) && Self::crossing_is_real(special, k, new) {
                let p = self.locate((k, new, s_new), sec, test, tol, special, stats)?;
                between.push((self.arclength(k, &p), p.row));
            }
        }
        between.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(between)
    }

    /// Whether the multipliers of `a` and `b` differ in the class that `special` is
    /// about (so that a sign change of its test is a crossing, not two multipliers
    /// meeting on the real axis).
    fn crossing_is_real(special: Special, a: &Point, b: &Point) -> bool {
        let (ca, cb) = (a.mult.unstable_classes(), b.mult.unstable_classes());
        match special {
            Special::Fold => true,
            Special::PeriodDoubling => ca.1 != cb.1,
            Special::Torus => ca.2 != cb.2,
            _ => false,
        }
    }

    /// The arclength from `k` to `p` along `k`'s tangent (exact for a point corrected
    /// on the hyperplane of that step).
    fn arclength(&self, k: &Point, p: &Point) -> f64 {
        let diff: Vec<f64> = p.z.iter().zip(&k.z).map(|(a, b)| a - b).collect();
        dot(&diff, &k.tangent)
    }
}
