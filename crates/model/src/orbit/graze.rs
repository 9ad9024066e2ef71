//! Leaving a grazing: the first orbit with a bit-bounce segment.
//!
//! Past grazing the return map has a square-root singularity: the field jumps at contact
//! loss (the friction force and torque drop), and a bounce of depth `delta` lasts a time
//! of order `sqrt(delta)`, so the map's derivatives grow without bound near the grazing
//! orbit and a step along a tangent there does not converge. So the first bounced orbit
//! is solved with its two switching times as unknowns, for a bounce of a fixed duration
//! [`BOUNCE_FRACTION`] of the period: cutting from the start to `t1`, interrupted for
//! `tau`, cutting to `T`, with `g_c = 0` at `t1` and at `t1 + tau`. In these unknowns the
//! orbit is smooth in `tau` down to 0 (the grazing orbit). The result is then corrected
//! by the event-driven shooting of the rest of the branch, at its distance from the
//! grazing orbit, and the walk goes on from there.

use super::branch::{dot, normalise, Fail, Point, Problem};
use super::shoot::{flow, segment};
use super::walk::vertex;
use super::{BranchEnd, OrbitStats, Special};
use crate::system::{Model, Phase};
use faer::linalg::solvers::Solve;
use faer::{Col, Mat};

/// Duration of the first bounce, a fraction of the period (-).
const BOUNCE_FRACTION: f64 = 2e-3;
/// Central-difference step of the Jacobian of the segmented problem (orbit-scaled units).
const FD_STEP: f64 = 1e-7;
/// Newton iterations at most for the segmented problem.
const MAX_ITER: u32 = 20;

impl Problem<'_> {
    /// The first orbit past the grazing orbit `t` (see the module docs).
    pub(super) fn leave_grazing(&self, t: &Point, stats: &mut OrbitStats) -> Result<Point, Fail> {
        let d = self.d;
        let (u_g, period, v) = self.unscale(&t.z);
        let t_min = self.time_of_min_chip(&u_g, (period, v), stats)?;
        let tau = BOUNCE_FRACTION * period;
        let sec = self.section(&t.z)?;
        let mut y = t.z.clone();
        y.push((t_min - 0.5 * tau) / self.sigma[d]);
        let (zg, gg) = (sec.z_ref.clone(), sec.g.clone());
        let residual = |y: &[f64], stats: &mut OrbitStats| -> Result<Vec<f64>, Fail> {
            let mut g = self.bounced_defect(y, tau, stats)?;
            g.push(dot(&y[..d], &gg) - dot(&zg, &gg));
            Ok(g)
        };
        let mut converged = false;
        for _ in 0..MAX_ITER {
            let g = residual(&y, stats)?;
            stats.newton_iterations += 1;
            if g.iter().all(|x| x.abs() <= self.opts.newton_tol) {
                converged = true;
                break;
            }
            let n = y.len();
            let mut jac = Mat::<f64>::zeros(n, n);
            for j in 0..n {
                let (mut up, mut dn) = (y.clone(), y.clone());
                up[j] += FD_STEP;
                dn[j] -= FD_STEP;
                let (gu, gd) = (residual(&up, stats)?, residual(&dn, stats)?);
                for i in 0..n {
                    jac[(i, j)] = (gu[i] - gd[i]) / (2.0 * FD_STEP);
                }
            }
            let rhs = Col::from_fn(n, |i| g[i]);
            let dy = jac.partial_piv_lu().solve(&rhs);
            if !(0..n).all(|i| dy[i].is_finite()) {
                return Err(BranchEnd::LinearAlgebraFailed);
            }
            for i in 0..n {
                y[i] -= dy[i];
            }
        }
        if !converged {
            return Err(BranchEnd::StepTooSmall);
        }
        // The event-driven orbit at the same distance from the grazing orbit.
        let z_b = y[..d + 2].to_vec();
        let mut away: Vec<f64> = z_b.iter().zip(&t.z).map(|(a, b)| a - b).collect();
        normalise(&mut away);
        let (jac, ..) = self.linearise(&z_b, stats)?;
        let (z, r, it) = self.correct((&z_b, &z_b), &away, &jac, &sec, stats)?;
        let p = self.accept(z, (r, it), &sec, &away, Special::None, stats)?;
        if p.row.interrupted_fraction > 0.0 {
            Ok(p)
        } else {
            Err(BranchEnd::StepTooSmall)
        }
    }

    /// The time (s) of the smallest chip on the orbit from `u0` of `period` (s) at the
    /// parameter's value `v`: the smallest sample of the cutting field's flow, refined
    /// by a parabola.
    fn time_of_min_chip(
        &self,
        u0: &[f64],
        (period, v): (f64, f64),
        stats: &mut OrbitStats,
    ) -> Result<f64, Fail> {
        let m = self.model(v)?;
        let n = self.opts.samples;
        let mut chip = Vec::with_capacity(n + 1);
        let mut obs = |_: f64, u: &[f64]| chip.push(Model::contact(u));
        let mut u = u0.to_vec();
        flow(
            &m,
            &mut u,
            (period, false),
            &self.flow_opts,
            Some((n, &mut obs)),
            stats,
        )
        .map_err(|_| BranchEnd::IntegrationFailed)?;
        chip.truncate(n);
        let k = (0..n).fold(0, |k, j| if chip[j] < chip[k] { j } else { k });
        Ok((k as f64 + vertex(&chip, k).0) * period / n as f64)
    }

    /// The periodicity defect (scaled, d values) and the two contact conditions
    /// (`g_c / c0` at the bounce and at the recontact) of the orbit `y = (z, t1 /
    /// sigma_T)` with a bounce of `tau` (s) from `t1`.
    fn bounced_defect(
        &self,
        y: &[f64],
        tau: f64,
        stats: &mut OrbitStats,
    ) -> Result<Vec<f64>, Fail> {
        let d = self.d;
        let (u0, period, v) = self.unscale(&y[..d + 2]);
        let t1 = y[d + 2] * self.sigma[d];
        if !(t1 > 0.0 && t1 + tau < period) {
            return Err(BranchEnd::StepTooSmall);
        }
        let m = self.model(v)?;
        let c0 = m.derived.c0;
        let mut u = u0.clone();
        let fail = |_| BranchEnd::IntegrationFailed;
        segment(&m, &mut u, (Phase::Cutting, t1), &self.flow_opts, stats).map_err(fail)?;
        let g1 = Model::contact(&u) / c0;
        segment(
            &m,
            &mut u,
            (Phase::Interrupted, tau),
            &self.flow_opts,
            stats,
        )
        .map_err(fail)?;
        let g2 = Model::contact(&u) / c0;
        let rest = period - t1 - tau;
        segment(&m, &mut u, (Phase::Cutting, rest), &self.flow_opts, stats).map_err(fail)?;
        let mut g: Vec<f64> = (0..d).map(|i| (u[i] - u0[i]) / self.sigma[i]).collect();
        g.extend([g1, g2]);
        Ok(g)
    }
}
