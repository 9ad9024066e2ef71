//! The branch of cycles born at a Hopf point, continued in W0 (or any continuous
//! parameter, [`continue_along`]) by pseudo-arclength.
//!
//! # Unknowns and equations
//! The unknowns are `z = (u0 / sigma_u, T / sigma_T, W0 / sigma_p)`, scaled by the
//! *orbit scales*: for each state component its amplitude in the Hopf eigenvector `q`
//! when the bit-speed amplitude is `Omega0` (`sigma_i = Omega0 |q_i| / |q_w|`, floored
//! at its tolerance scale in `simulate`, below which a component is integration
//! noise), `2 pi / omega` for `T` and
//! `W0* / 100` for W0 (`omega` the Hopf frequency). So one unit of arclength is about
//! the way from the Hopf point to stick touch, or 1 % of W0. The equations are
//! `(u(T; u0, W0) - u0) / sigma_u = 0`, the phase condition `(z_u - z_u^k) . g_k = 0`
//! (`g_k` the unit field at the previous orbit, scaled: the section through it
//! orthogonal to the flow) and the arclength condition `(z - z_pred) . t_k = 0`.
//!
//! # Corrector
//! A chord iteration: the Jacobian is the one of the previous orbit (its monodromy
//! matrix, `f(u(T))` and `du(T)/dW0` from the variational equations), bordered by the
//! tangent and factored once per step; each iteration costs one plain flow. A
//! variational flow is run once per accepted orbit: it gives the multipliers, the new
//! tangent and the next step's Jacobian.
//!
//! # Special points
//! Along the branch the test functions are watched from orbit to orbit: the W0
//! component of the tangent (fold), `|mu| - 1` of the largest real negative and complex
//! multipliers (period doubling, torus), `min_chip` (grazing) and `min_speed` (stick
//! touch). A sign change is located by the Illinois method on the arclength from the
//! previous orbit, each evaluation one corrector solve, and written as its own row.
//!
//! # Through the switches
//! Past the first grazing or stick touch the orbit of the cutting field is no longer one
//! of the drill string. With [`BranchOptions::through_switches`] the branch goes on as
//! fixed points of the switched system's return map: the flows watch the switching
//! functions of `simulate`, and the derivatives jump by the saltation matrix of each
//! event (see the `shoot` module). The touch is a kink of the return map, which the walk
//! crosses (or turns back at: a nonsmooth fold) with the far side's Jacobian
//! (docs/model.md section 8).

use super::floquet::Multipliers;
pub use super::options::{BranchOptions, OrbitError, StopAfter};
use super::shoot::{
    flow, variational, FlowFailure, Linearised, PhaseLog, Sensitivity, DERIVATIVE_SCALE,
};
use super::{Orbit, OrbitStats};
use crate::criticality::{
    hopf_normal_form_along, CriticalityStatus, HopfCriticality, HopfNormalForm,
};
use crate::integrate::Options;
use crate::parameter::Parameter;
use crate::params::Params;
use crate::simulate::state_scales;
use crate::system::{Model, Phase, W};
use crate::Galerkin;
use faer::linalg::solvers::Solve;
use faer::{Col, Mat};
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::f64::consts::PI;
use std::sync::Arc;

/// Why a branch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchEnd {
    /// `max_points` rows were written.
    MaxPoints,
    /// The branch left the parameter's window.
    LeftRange,
    /// The orbit grazed (its last row): bit-bounce comes first on this branch. Only
    /// without [`BranchOptions::through_switches`].
    Grazing,
    /// The orbit touched stick (its last row): stick-slip comes first on this branch.
    /// Only without [`BranchOptions::through_switches`].
    StickTouch,
    /// The corrector failed at the smallest step.
    StepTooSmall,
    /// The criticality analysis at the Hopf point failed (its status is in
    /// [`Branch::criticality`]), or it has no amplitude law to start from.
    NoStart,
    /// An integration failed (step too small, non-finite state, step limit, or an
    /// event surface crossed tangentially).
    IntegrationFailed,
    /// On an orbit through the switches the bit speed fell through 0 in flight
    /// (docs/model.md section 7): the model ends there.
    ReverseRotation,
    /// The bordered Jacobian or the multipliers could not be computed.
    LinearAlgebraFailed,
    /// The rule of [`BranchOptions::stop_after`] was met.
    Stopped,
}

impl BranchEnd {
    /// The label in tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            BranchEnd::MaxPoints => "max_points",
            BranchEnd::LeftRange => "left_range",
            BranchEnd::Grazing => "grazing",
            BranchEnd::StickTouch => "stick_touch",
            BranchEnd::StepTooSmall => "step_too_small",
            BranchEnd::NoStart => "no_start",
            BranchEnd::IntegrationFailed => "integration_failed",
            BranchEnd::ReverseRotation => "reverse_rotation",
            BranchEnd::LinearAlgebraFailed => "linear_algebra_failed",
            BranchEnd::Stopped => "stopped",
        }
    }
}

/// A branch: the criticality at its Hopf point, its rows in arclength order (the Hopf
/// row first), why it ended, and its work.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// The analysis at the Hopf point (the amplitude law the branch starts on).
    pub criticality: HopfCriticality,
    /// The rows.
    pub rows: Vec<Orbit>,
    /// Why it ended.
    pub end: BranchEnd,
    /// Work done.
    pub stats: OrbitStats,
}

/// A failure inside the continuation: it ends the branch with this reason.
pub(super) type Fail = BranchEnd;

/// The fixed data of one continuation.
pub(super) struct Problem<'a> {
    /// The parameters; the continued one is set from the unknowns.
    pub(super) base: Params,
    /// The parameter continued.
    pub(super) param: Parameter,
    pub(super) galerkin: &'a Arc<Galerkin>,
    pub(super) opts: &'a BranchOptions,
    pub(super) flow_opts: Options,
    /// Orbit scales: the state's, then T, then the parameter.
    pub(super) sigma: Vec<f64>,
    pub(super) d: usize,
    /// Whether the flows go through the switches: from the first grazing or stick
    /// touch on, with [`BranchOptions::through_switches`].
    pub(super) switched: Cell<bool>,
}

/// The phase section through the previous orbit.
pub(super) struct Section {
    pub(super) z_ref: Vec<f64>,
    pub(super) g: Vec<f64>,
}

/// An accepted orbit with what the next step needs.
pub(super) struct Point {
    pub(super) z: Vec<f64>,
    /// `[dG/dz]` without the phase row: `(d) x (d + 2)`, from the variational flow.
    pub(super) jac: Mat<f64>,
    pub(super) mult: Multipliers,
    pub(super) tangent: Vec<f64>,
    pub(super) row: Orbit,
    pub(super) iterations: u32,
    /// The branch's curvature here, `d tangent / ds` from the previous point (none at
    /// the first orbit): it bends the corrector's start off the tangent line.
    pub(super) curvature: Option<Vec<f64>>,
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(super) fn normalise(v: &mut [f64]) {
    let n = dot(v, v).sqrt();
    v.iter_mut().for_each(|x| *x /= n);
}

impl Problem<'_> {
    /// The model at the parameter's value `v`.
    pub(super) fn model(&self, v: f64) -> Result<Model, Fail> {
        Model::new(self.param.set(&self.base, v), self.galerkin.clone())
            .map_err(|_| BranchEnd::LeftRange)
    }

    pub(super) fn scale(&self, u: &[f64], period: f64, v: f64) -> Vec<f64> {
        let d = self.d;
        let mut z: Vec<f64> = (0..d).map(|i| u[i] / self.sigma[i]).collect();
        z.push(period / self.sigma[d]);
        z.push(v / self.sigma[d + 1]);
        z
    }

    pub(super) fn unscale(&self, z: &[f64]) -> (Vec<f64>, f64, f64) {
        let d = self.d;
        let u = (0..d).map(|i| z[i] * self.sigma[i]).collect();
        (u, z[d] * self.sigma[d], z[d + 1] * self.sigma[d + 1])
    }

    /// The section through the orbit at `z`: its start and the scaled unit field there.
    pub(super) fn section(&self, z: &[f64]) -> Result<Section, Fail> {
        let (u, _, w0) = self.unscale(z);
        let m = self.model(w0)?;
        let mut f = vec![0.0; self.d];
        m.rhs(Phase::Cutting, &u, &mut f);
        let mut g: Vec<f64> = (0..self.d).map(|i| f[i] / self.sigma[i]).collect();
        normalise(&mut g);
        Ok(Section {
            z_ref: z[..self.d].to_vec(),
            g,
        })
    }

    /// `G(z)`: the scaled periodicity defect (d values) and its max norm.
    pub(super) fn defect(
        &self,
        z: &[f64],
        stats: &mut OrbitStats,
    ) -> Result<(Vec<f64>, f64), Fail> {
        let (u0, period, w0) = self.unscale(z);
        if !(period > 0.0) {
            return Err(BranchEnd::StepTooSmall);
        }
        let m = self.model(w0)?;
        let mut u = u0.clone();
        self.start_is_cutting(&m, &u0)?;
        flow(
            &m,
            &mut u,
            (period, self.switched.get()),
            &self.flow_opts,
            None,
            stats,
        )
        .map_err(flow_end)?;
        let g: Vec<f64> = (0..self.d)
            .map(|i| (u[i] - u0[i]) / self.sigma[i])
            .collect();
        let r = g.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        Ok((g, r))
    }

    /// The variational flow at `z`: `dG/dz` (d x (d + 2)) and the flow's results.
    pub(super) fn linearise(
        &self,
        z: &[f64],
        stats: &mut OrbitStats,
    ) -> Result<(Mat<f64>, Linearised, PhaseLog), Fail> {
        let d = self.d;
        let (u0, period, v) = self.unscale(z);
        let m = self.model(v)?;
        self.start_is_cutting(&m, &u0)?;
        let dp = 1e-4 * self.sigma[d + 1];
        let (plus, minus) = (self.model(v + dp)?, self.model(v - dp)?);
        let (lin, log) = variational(
            &m,
            Sensitivity {
                plus: &plus,
                minus: &minus,
                dp,
                constant: self.param.enters_as_a_constant(),
            },
            &u0,
            (period, self.switched.get()),
            &self.flow_opts,
            if self.switched.get() {
                SWITCHED_SCALE
            } else {
                DERIVATIVE_SCALE
            },
            stats,
        )
        .map_err(flow_end)?;
        let s = &self.sigma;
        let jac = Mat::from_fn(d, d + 2, |i, j| {
            if j < d {
                let mij = lin.monodromy[j * d + i] - if i == j { 1.0 } else { 0.0 };
                mij * s[j] / s[i]
            } else if j == d {
                lin.field[i] * s[d] / s[i]
            } else {
                lin.psi[i] * s[d + 1] / s[i]
            }
        });
        Ok((jac, lin, log))
    }

    /// Orbits through the switches start in the interior of the cutting phase (the
    /// branch starts at the bit speed's maximum, and the phase section keeps it near
    /// there); a corrector iterate outside it is a failed step.
    fn start_is_cutting(&self, m: &Model, u0: &[f64]) -> Result<(), Fail> {
        let inside = Model::contact(u0) > 0.0 && m.params.omega0 + u0[W] > 0.0;
        if self.switched.get() && !inside {
            return Err(BranchEnd::StepTooSmall);
        }
        Ok(())
    }

    /// The bordered matrix `[dG/dz; phase row; border]`, square of size d + 2.
    pub(super) fn bordered(&self, jac: &Mat<f64>, sec: &Section, border: &[f64]) -> Mat<f64> {
        let d = self.d;
        Mat::from_fn(d + 2, d + 2, |i, j| {
            if i < d {
                jac[(i, j)]
            } else if i == d {
                if j < d {
                    sec.g[j]
                } else {
                    0.0
                }
            } else {
                border[j]
            }
        })
    }

    /// Chord iteration from `start` on the hyperplane `(z - z_pred) . t = 0`, with the
    /// matrix of `jac`; where it contracts by less than half per iteration (a strongly
    /// unstable orbit, whose map bends fast, or a far predictor), the matrix is
    /// refreshed at the current iterate (one variational flow, at most
    /// [`MAX_REFRESH`] times). Returns the orbit, its residual and the iterations.
    pub(super) fn correct(
        &self,
        (z_pred, start): (&[f64], &[f64]),
        t: &[f64],
        jac: &Mat<f64>,
        sec: &Section,
        stats: &mut OrbitStats,
    ) -> Result<(Vec<f64>, f64, u32), Fail> {
        let d = self.d;
        let mut lu = self.bordered(jac, sec, t).partial_piv_lu();
        let mut refreshes = 0;
        let mut z = start.to_vec();
        let mut last_step = f64::INFINITY;
        for it in 1..=self.opts.newton_max_iter {
            stats.newton_iterations += 1;
            let (g, r) = self.defect(&z, stats)?;
            if r <= self.opts.newton_tol && last_step <= 1e-7 {
                return Ok((z, r, it));
            }
            let diff: Vec<f64> = z.iter().zip(z_pred).map(|(a, b)| a - b).collect();
            let phase = dot(&z[..d], &sec.g) - dot(&sec.z_ref, &sec.g);
            let rhs = Col::from_fn(d + 2, |i| {
                if i < d {
                    g[i]
                } else if i == d {
                    phase
                } else {
                    dot(&diff, t)
                }
            });
            let mut dz = lu.solve(&rhs);
            let mut step = (0..d + 2).fold(0.0f64, |a, i| a.max(dz[i].abs()));
            // Slow contraction: a fresh matrix, then the step.
            // Far from the tolerance on the smooth branch; anywhere through the
            // switches, where a chord matrix from the other side of a switch (the
            // stick changes the monodromy's rank) stalls near it.
            let far = r > 1e3 * self.opts.newton_tol || self.switched.get();
            if step > 0.5 * last_step && far && refreshes < MAX_REFRESH {
                refreshes += 1;
                let (fresh, ..) = self.linearise(&z, stats)?;
                lu = self.bordered(&fresh, sec, t).partial_piv_lu();
                dz = lu.solve(&rhs);
                step = (0..d + 2).fold(0.0f64, |a, i| a.max(dz[i].abs()));
            }
            if !(0..d + 2).all(|i| dz[i].is_finite()) {
                return Err(BranchEnd::LinearAlgebraFailed);
            }
            // A chord step that grows with a fresh matrix: the predictor is too far.
            if step > 4.0 * last_step && it > 2 {
                return Err(BranchEnd::StepTooSmall);
            }
            last_step = step;
            for i in 0..d + 2 {
                z[i] -= dz[i];
            }
        }
        Err(BranchEnd::StepTooSmall)
    }
}

/// The end of a branch whose flow failed.
pub(super) fn flow_end(f: FlowFailure) -> Fail {
    match f {
        FlowFailure::ReverseRotation => BranchEnd::ReverseRotation,
        FlowFailure::Integration(_) | FlowFailure::Tangential => BranchEnd::IntegrationFailed,
    }
}

/// [`DERIVATIVE_SCALE`] through the switches: tighter, since the saltation near
/// grazing makes multipliers of 20 to 200, and at `1e6` the trivial one was off by
/// 2.2e-8 there (5e-9 at `1e4`; the 40-Omega0 bistable run took 30.7 s instead of
/// 29.7-30.3 s).
const SWITCHED_SCALE: f64 = 1e4;
/// Jacobian refreshes per corrector solve at most.
const MAX_REFRESH: u32 = 3;

impl<'a> Problem<'a> {
    /// The problem at the Hopf point of `nf` (Hopf frequency `omega`, rad/s).
    fn new(
        (base, param): (Params, Parameter),
        galerkin: &'a Arc<Galerkin>,
        opts: &'a BranchOptions,
        nf: &HopfNormalForm,
        omega: f64,
    ) -> Self {
        let m = &nf.model;
        let d = m.dim();
        let q = &nf.lyapunov.pair.q;
        let mut floor = vec![0.0; d];
        state_scales(m, &mut floor);
        let (om0, qw) = (m.params.omega0, q[W].norm());
        let mut sigma: Vec<f64> = (0..d)
            .map(|i| (om0 * q[i].norm() / qw).max(floor[i]))
            .collect();
        sigma.push(2.0 * PI / omega);
        sigma.push(0.01 * param.of(&m.params));
        let flow_opts = Options {
            rtol: opts.rtol,
            atol: opts.rtol,
            ..Options::default()
        };
        Problem {
            base,
            param,
            galerkin,
            opts,
            flow_opts,
            sigma,
            d,
            switched: Cell::new(false),
        }
    }
}

/// The branch of cycles born at the Hopf point `(W0*, omega*) = (w0_exact,
/// omega_exact)` of `det Delta` at `omega0` (from [`crate::boundary`] or
/// [`crate::lobes`]), for the Galerkin ODE of `galerkin`'s N, continued in W0 (module
/// docs). Bad settings are an error; every numerical failure ends the branch with its
/// reason in [`Branch::end`], keeping the rows found.
pub fn continue_from_hopf(
    base: &Params,
    galerkin: &Arc<Galerkin>,
    omega0: f64,
    w0_exact: f64,
    omega_exact: f64,
    opts: &BranchOptions,
) -> Result<Branch, OrbitError> {
    let base = Params { omega0, ..*base };
    continue_along(
        &base,
        galerkin,
        Parameter::W0,
        (w0_exact, omega_exact),
        opts,
    )
}

/// The branch of cycles born at the Hopf point `(p*, omega*) = hopf` of `det Delta`
/// along the parameter `param` (from [`crate::hopf::hopf_points_along`]), the others
/// those of `base`, continued in `param`: [`continue_from_hopf`] for any parameter.
/// [`BranchOptions::window`] is the window of `param` (its unit); the rows carry its
/// value in [`Orbit::value`].
pub fn continue_along(
    base: &Params,
    galerkin: &Arc<Galerkin>,
    param: Parameter,
    (value_exact, omega_exact): (f64, f64),
    opts: &BranchOptions,
) -> Result<Branch, OrbitError> {
    opts.validate()?;
    let (crit, nf) = hopf_normal_form_along(
        base,
        galerkin,
        param,
        value_exact,
        omega_exact,
        &opts.criticality,
    )?;
    let mut branch = Branch {
        criticality: crit,
        rows: Vec::new(),
        end: BranchEnd::NoStart,
        stats: OrbitStats::default(),
    };
    let Some(nf) = nf else {
        return Ok(branch);
    };
    if crit.status != CriticalityStatus::Converged || !(crit.k_w.is_finite() && crit.k_w != 0.0) {
        return Ok(branch);
    }
    let problem = Problem::new((*base, param), galerkin, opts, &nf, crit.omega);
    branch.end = match problem.walk(&crit, &nf, &mut branch.rows, &mut branch.stats) {
        Ok(end) | Err(end) => end,
    };
    Ok(branch)
}
