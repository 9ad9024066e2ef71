//! Criticality of the Hopf bifurcations of the steady cutting state (docs/model.md
//! section 8): the first Lyapunov coefficient `l1` of the Galerkin ODE at its Hopf
//! point, the verdict (supercritical, subcritical, degenerate) and the amplitude law of
//! the emerging cycle.
//!
//! # The quadratic form
//! In the cutting phase the only nonlinearity of [`Model::rhs`] is the transport speed
//! `omega = n (Omega0 + w) / (2 pi)` times the surface terms: the surface rows are
//! `q' = v M^-1 P + V0 M^-1 Q - omega ((a1 + x) M^-1 Q + M^-1 T b)` (the contact
//! `max(a1 + x, 0)` is linear while cutting). With `h(u) = (a1 + x) M^-1 Q + M^-1 T b`
//! (linear in `u`), the field is quadratic and its second derivative is constant:
//!
//! ```text
//! B(p, q) = D^2 f [p, q] = -(n / 2 pi) (p_w h(q) + q_w h(p))   (surface rows; 0 elsewhere)
//! C = D^3 f = 0.
//! ```
//!
//! # The Hopf point of the Galerkin ODE
//! [`crate::boundary::refine_hopf`] gives the exact point `(W0*, omega*)` of the delay
//! equation (a root of `det Delta`). The Galerkin eigenvalue pair there is off the axis
//! by the truncation error (`~N^-2`), and `l1` is a property of the ODE at *its* Hopf
//! point, so `W0` is refined by Newton on `Re lambda(W0)` of the Galerkin Jacobian,
//! with `lambda` tracked by proximity to the linear prediction and
//! `d lambda / d W0 = <p, (dA/dW0) q>` (`<p, q> = 1`). `A` depends on `W0` only
//! through the steady chip `c0` in the column of `w`:
//! `dA/dW0 = -(n / 2 pi) (dc0/dW0) M^-1 Q e_w^T`, `dc0/dW0 = c0 / (W0 - F_f)`.
//!
//! Along any other parameter `p` ([`hopf_normal_form_along`], for a branch continued
//! in `p`) the same Newton runs on `Re lambda(p)`, with `dA/dp` by a central difference
//! of the steady-state Jacobians at `p (1 +- 1e-6)`: it sets the Newton step only, the
//! residual `Re lambda` is the eigenvalue's own. `alpha'`, `omega'` and `k_w` are then
//! per unit of `p`.
//!
//! # Normalisation and units
//! `l1` is Kuznetsov's (see [`lyapunov`]): `A q = i w q`, `<q, q> = 1` in the Euclidean
//! norm of the state vector *in its SI components* (m, m/s, rad, rad/s, m, ...), phase
//! such that the largest component of `q` is real and positive; `<p, q> = 1`. With
//! `u = u0 + z q + conj(z q) + O(|z|^2)` the normal form is `z' = (mu + i w) z + c1 z
//! |z|^2` with `Re c1 = w l1`. So `l1` has the unit `s^-1 [z]^-2`, where `[z]` is the
//! unit of the components that dominate `q`: for the torsional Hopf, `q` is almost all
//! `(theta, w)` (rad, rad/s), so the value depends on that choice of norm, and only its
//! sign is intrinsic. Two normalisation-free numbers go with it:
//!
//! - `l1_w = l1 / (4 |q_w|^2)` (s^2): the coefficient of the bit-speed amplitude
//!   `A_w = 2 |z| |q_w|` (half of max - min of `w`, rad/s) in the phase-averaged normal
//!   form `A_w' = mu A_w + w l1_w A_w^3`;
//! - `k_w = -alpha' / (w l1_w) = -4 |q_w|^2 alpha' / (w l1)` (rad^2 s^-2 N^-1) with
//!   `alpha' = d Re lambda / d W0` (1/(s N)): the cycle has `A_w^2 = k_w (W0 - W0_G)`
//!   to first order in `W0 - W0_G` (`mu ~ alpha' (W0 - W0_G)`; the `O(|z|^2)` terms of
//!   `u` are a mean shift and a second harmonic, which change `max - min` of `w` only
//!   at `O(|z|^3)`). `k_w < 0` for a cycle below `W0_G` (subcritical with a
//!   destabilising crossing).
//!
//! # Degenerate
//! `l1` is the real part of a sum of three terms; the verdict is `degenerate` when
//! `|l1| <= degenerate_tol * l1_scale`, `l1_scale` the size of those terms (see
//! [`lyapunov::Lyapunov::term_scale`]). The terms come from backward-stable LU solves
//! with `A` and `2 i w I - A`, whose 1-norm conditions at the torsional Hopf points are
//! 6e5 .. 4e6 for N = 16 .. 64 (test `solve_matrices_are_well_conditioned`) and 5e7 at
//! N = 512 (measured once, Omega0 = 12 rad/s), and from eigenvectors of eigenvalue
//! condition `|p| |q| ~ 1e2`. So each term carries a relative error of about
//! `kappa eps`, below 1e-9 at N <= 64 and 1.2e-8 at `MAX_MODES`; the default
//! `degenerate_tol = 1e-6` leaves two to three decades of margin: a verdict other than
//! `degenerate` has a certain sign. (At the NW2013 torsional points `|l1| / l1_scale` is
//! 0.26 .. 0.47: far from degenerate.)

pub mod lyapunov;

use crate::charmat::C64;
use crate::parameter::Parameter;
use crate::params::{ParamError, Params};
use crate::stability::evd_params;
use crate::system::{Model, Phase, A1, B, W, X};
use crate::Galerkin;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Col, Mat, Par};
use lyapunov::{EigenPair, LinearAlgebraWork, Lyapunov, LyapunovFailure};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// `B(p, q) = D^2 f[p, q]` of the cutting-phase field of `model` (see the module docs),
/// complex-bilinear, written into `out` (length N + 4). `p`, `q` in the state's SI
/// units; `out` in SI units per second. Allocation-free.
pub fn quadratic_form(model: &Model, p: &[C64], q: &[C64], out: &mut [C64]) {
    let g = &*model.galerkin;
    let n = g.modes();
    let nb = n - 1;
    let k = -model.derived.blades_per_rad;
    let h = |u: &[C64], j: usize| -> C64 {
        let row = &g.cut_t[j * nb..(j + 1) * nb];
        let tb: C64 = row.iter().zip(&u[B..B + nb]).map(|(t, b)| b * t).sum();
        (u[A1] + u[X]) * g.cut_q[j] + tb
    };
    out[..A1].fill(C64::new(0.0, 0.0));
    for j in 0..n {
        out[A1 + j] = (p[W] * h(q, j) + q[W] * h(p, j)) * k;
    }
}

/// `<p, (dA/dW0) q>` (1/(s N)): the derivative of the eigenvalue with right and left
/// vectors `q`, `p` (`<p, q> = 1`) in the weight on bit.
fn eigenvalue_w0_derivative(model: &Model, p: &[C64], q: &[C64]) -> C64 {
    let d = &model.derived;
    let dc0 = d.c0 / (model.params.w0 - d.f_f);
    let k = -d.blades_per_rad * dc0;
    let g = &*model.galerkin;
    let s: C64 = (0..g.modes()).map(|j| p[A1 + j].conj() * g.cut_q[j]).sum();
    s * q[W] * k
}

/// Settings of a criticality analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CriticalityOptions {
    /// Newton iterations on `Re lambda(W0)` at most (>= 1).
    pub newton_max_iter: u32,
    /// The Galerkin pair must lie within `pair_radius * omega*` of `i omega*` (-, > 0):
    /// the Galerkin roots are `~N^-2` from the exact ones, so a pair farther away is
    /// not the one that crosses (N too small).
    pub pair_radius: f64,
    /// Relative size below which `l1` is `degenerate` (-, in `[0, 1)`; see the module
    /// docs for why `1e-6`).
    pub degenerate_tol: f64,
}

impl Default for CriticalityOptions {
    fn default() -> Self {
        CriticalityOptions {
            newton_max_iter: 20,
            pair_radius: 0.05,
            degenerate_tol: 1e-6,
        }
    }
}

impl CriticalityOptions {
    /// Checks every field; the error names the field, the value and the rule.
    pub fn validate(&self) -> Result<(), CriticalityError> {
        let bad = |field, value, rule| Err(CriticalityError::Option { field, value, rule });
        if self.newton_max_iter == 0 {
            return bad("newton_max_iter", 0.0, "must be >= 1");
        }
        if !(self.pair_radius.is_finite() && self.pair_radius > 0.0) {
            return bad("pair_radius", self.pair_radius, "must be finite and > 0");
        }
        if !(self.degenerate_tol >= 0.0 && self.degenerate_tol < 1.0) {
            return bad("degenerate_tol", self.degenerate_tol, "must be in [0, 1)");
        }
        Ok(())
    }
}

/// Bad input to a criticality analysis (found before any work).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriticalityError {
    /// The parameters at the exact Hopf point are invalid.
    #[error("Hopf point parameters: {0}")]
    Params(#[from] ParamError),
    /// The Hopf point itself is not finite and positive.
    #[error("Hopf point `{field}` = {} must be finite and > 0", crate::params::Num(*value))]
    Point {
        /// `w0` or `omega`.
        field: &'static str,
        /// Value given.
        value: f64,
    },
    /// An option is out of range.
    #[error("criticality option `{field}` = {} {rule}", crate::params::Num(*value))]
    Option {
        /// Option name.
        field: &'static str,
        /// Value given.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
}

/// The verdict from the sign of `l1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criticality {
    /// `l1 < 0`: small stable cycles on the unstable side.
    Supercritical,
    /// `l1 > 0`: small unstable cycles on the stable side (bistability).
    Subcritical,
    /// `|l1|` below the threshold of [`CriticalityOptions::degenerate_tol`].
    Degenerate,
}

impl Criticality {
    /// The label in tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            Criticality::Supercritical => "supercritical",
            Criticality::Subcritical => "subcritical",
            Criticality::Degenerate => "degenerate",
        }
    }
}

/// How the analysis ended; a failure is a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CriticalityStatus {
    /// The Galerkin Hopf point was found and `l1`, `k_w` are meaningful.
    Converged,
    /// No Galerkin pair within the radius of `i omega*`, or it does not cross
    /// (`alpha' = 0`), or Newton left the valid region (`W0 <= F_f`).
    NoPairOnAxis,
    /// Newton on `Re lambda(W0)` did not converge within its iterations.
    NoConvergence,
    /// The eigenvalue iteration of faer did not converge.
    EigenNoConvergence,
    /// A linear solve was singular (zero eigenvalue or 1:2 resonance at the point).
    SingularSolve,
    /// Inverse iteration did not reach the eigenvectors.
    EigenvectorNotConverged,
    /// A non-finite intermediate (e.g. `<p, q> = 0`: a non-simple eigenvalue).
    NotFinite,
}

impl CriticalityStatus {
    /// The label in tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            CriticalityStatus::Converged => "converged",
            CriticalityStatus::NoPairOnAxis => "no_pair_on_axis",
            CriticalityStatus::NoConvergence => "no_convergence",
            CriticalityStatus::EigenNoConvergence => "eigen_no_convergence",
            CriticalityStatus::SingularSolve => "singular_solve",
            CriticalityStatus::EigenvectorNotConverged => "eigenvector_not_converged",
            CriticalityStatus::NotFinite => "not_finite",
        }
    }
}

impl From<LyapunovFailure> for CriticalityStatus {
    fn from(f: LyapunovFailure) -> Self {
        match f {
            LyapunovFailure::SingularSolve => CriticalityStatus::SingularSolve,
            LyapunovFailure::EigenvectorNotConverged => CriticalityStatus::EigenvectorNotConverged,
            LyapunovFailure::NotFinite => CriticalityStatus::NotFinite,
        }
    }
}

/// The work of one analysis.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CriticalityStats {
    /// Newton iterations on `Re lambda(W0)` (each one Jacobian and one eigenvalue solve).
    pub newton_iterations: u32,
    /// Dense real eigenvalue decompositions (faer, no vectors).
    pub eigen_decompositions: u32,
    /// Complex LU factorisations (dimension N + 4).
    pub factorizations: u32,
    /// Solves with those factorisations (one right-hand side each).
    pub solves: u32,
}

/// Criticality of one Hopf point. On a failed status the numbers that were not reached
/// are NaN and `criticality` is `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HopfCriticality {
    /// How the analysis ended.
    pub status: CriticalityStatus,
    /// Top-drive speed (rad/s).
    pub omega0: f64,
    /// Galerkin modes N (-).
    pub modes: usize,
    /// The exact Hopf point `W0*` of `det Delta` it started from (N). The amplitude law
    /// is about `w0`; `w0 - w0_exact` is the Galerkin truncation error (`~N^-2`: 0.18 N
    /// at N = 16 and 0.010 N at N = 64 for Omega0 = 12 rad/s).
    pub w0_exact: f64,
    /// The exact crossing frequency (rad/s).
    pub omega_exact: f64,
    /// `W0_G`, the Hopf point of the Galerkin ODE (N); on an analysis along another
    /// parameter, the fixed W0.
    pub w0: f64,
    /// The exact Hopf point's value of the parameter the analysis is along (its unit):
    /// `w0_exact` along W0.
    pub value_exact: f64,
    /// The Galerkin Hopf point's value of that parameter: `w0` along W0.
    pub value: f64,
    /// The Galerkin crossing frequency `w = Im lambda` there (rad/s).
    pub omega: f64,
    /// `Re lambda` of the Galerkin pair at `w0` (1/s): the Newton residual.
    pub re_lambda: f64,
    /// First Lyapunov coefficient (`s^-1 [z]^-2`, Kuznetsov's normalisation
    /// `<q, q> = 1` on the SI state; see the module docs).
    pub l1: f64,
    /// Size of the terms that sum to `l1` (same unit); the verdict's certificate is
    /// `|l1| / l1_scale` against [`CriticalityOptions::degenerate_tol`].
    pub l1_scale: f64,
    /// `l1 / (4 |q_w|^2)` (s^2): `A_w' = mu A_w + w l1_w A_w^3` for the bit-speed
    /// amplitude `A_w` (rad/s).
    pub l1_w: f64,
    /// The verdict.
    pub criticality: Option<Criticality>,
    /// `alpha' = d Re lambda / d W0` at `w0` (1/(s N)), from `<p, (dA/dW0) q>`; along
    /// another parameter, per unit of it.
    pub alpha_prime: f64,
    /// `d Im lambda / d W0` at `w0` (rad/(s N)); along another parameter, per unit of
    /// it.
    pub omega_prime: f64,
    /// `|q_w|`, the bit-speed component of the normalised `q` (-, in the units of the
    /// normalisation).
    pub q_w: f64,
    /// `k_w = -4 |q_w|^2 alpha' / (w l1)` (rad^2 s^-2 N^-1): `A_w^2 = k_w (W0 - w0)`;
    /// along another parameter `A_w^2 = k_w (p - value)`, per unit of `p`.
    pub k_w: f64,
    /// Relative residual of the eigenvectors (-).
    pub eigen_residual: f64,
    /// Work done.
    pub stats: CriticalityStats,
}

/// What [`hopf_normal_form`] returns beside the row: the model at the Galerkin Hopf
/// point, its Jacobian and the coefficient with its vectors (`q`, `p`, `w20`, `w11`).
#[derive(Debug, Clone)]
pub struct HopfNormalForm {
    /// The model at the Galerkin Hopf point.
    pub model: Model,
    /// The Jacobian of the steady state there (1/s).
    pub jacobian: Mat<f64>,
    /// The coefficient and the vectors of the centre manifold.
    pub lyapunov: Lyapunov,
}

/// Eigenvalues of `a` (sequential faer).
struct Spectrum {
    re: Col<f64>,
    im: Col<f64>,
    mem: MemBuffer,
}

impl Spectrum {
    fn new(dim: usize) -> Self {
        let req = evd::evd_scratch::<f64>(
            dim,
            ComputeEigenvectors::No,
            ComputeEigenvectors::No,
            Par::Seq,
            evd_params(),
        );
        Spectrum {
            re: Col::zeros(dim),
            im: Col::zeros(dim),
            mem: MemBuffer::new(req),
        }
    }

    /// The eigenvalue with `Im > 0` nearest to `target`, or `None` if faer fails.
    fn nearest(&mut self, a: &Mat<f64>, target: C64) -> Option<C64> {
        evd::evd_real(
            a.as_ref(),
            self.re.as_diagonal_mut(),
            self.im.as_diagonal_mut(),
            None,
            None,
            Par::Seq,
            MemStack::new(&mut self.mem),
            evd_params(),
        )
        .ok()?;
        (0..a.nrows())
            .map(|k| C64::new(self.re[k], self.im[k]))
            .filter(|l| l.im > 0.0)
            .min_by(|x, y| (x - target).norm().total_cmp(&(y - target).norm()))
    }
}

/// The steady-state Jacobian of `model` (cutting phase) as a faer matrix.
pub fn steady_jacobian(model: &Model) -> Mat<f64> {
    let n = model.dim();
    let mut a = Mat::zeros(n, n);
    model.jacobian(Phase::Cutting, &model.steady_state(), |i, j, v| {
        a[(i, j)] = v
    });
    a
}

/// [`hopf_normal_form`] without the vectors: the row of one Hopf point.
pub fn hopf_criticality(
    base: &Params,
    galerkin: &Arc<Galerkin>,
    omega0: f64,
    w0_exact: f64,
    omega_exact: f64,
    opts: &CriticalityOptions,
) -> Result<HopfCriticality, CriticalityError> {
    hopf_normal_form(base, galerkin, omega0, w0_exact, omega_exact, opts).map(|(row, _)| row)
}

/// Criticality at the Hopf point `(W0*, omega*) = (w0_exact, omega_exact)` of
/// `det Delta` at `omega0` (from [`crate::boundary::refine_hopf`] or
/// [`crate::boundary::hopf_points`]), for the Galerkin ODE of `galerkin`'s N: finds the
/// Galerkin Hopf point near it and evaluates `l1`, the verdict, `alpha'` and `k_w`
/// there (module docs). Bad input is an error; numerical failures are a status.
pub fn hopf_normal_form(
    base: &Params,
    galerkin: &Arc<Galerkin>,
    omega0: f64,
    w0_exact: f64,
    omega_exact: f64,
    opts: &CriticalityOptions,
) -> Result<(HopfCriticality, Option<HopfNormalForm>), CriticalityError> {
    let base = Params { omega0, ..*base };
    hopf_normal_form_along(&base, galerkin, Parameter::W0, w0_exact, omega_exact, opts)
}

/// [`hopf_normal_form`] at the Hopf point `(p*, omega*) = (value_exact, omega_exact)`
/// of `det Delta` along the parameter `param`, the others those of `base` (from
/// [`crate::hopf::hopf_points_along`]): the Galerkin Hopf point is found along `param`
/// (module docs).
pub fn hopf_normal_form_along(
    base: &Params,
    galerkin: &Arc<Galerkin>,
    param: Parameter,
    value_exact: f64,
    omega_exact: f64,
    opts: &CriticalityOptions,
) -> Result<(HopfCriticality, Option<HopfNormalForm>), CriticalityError> {
    opts.validate()?;
    for (field, value) in [(param.name(), value_exact), ("omega", omega_exact)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CriticalityError::Point { field, value });
        }
    }
    let at = param.set(base, value_exact);
    at.validate()?;
    let mut row = HopfCriticality::unreached(at.omega0, galerkin.modes(), at.w0, omega_exact);
    row.value_exact = value_exact;
    let mut work = LinearAlgebraWork::default();
    let found = galerkin_hopf(base, param, galerkin, opts, &mut row, &mut work);
    let lya = found.and_then(|(model, a, pair, dlambda)| {
        let b = |p: &[C64], q: &[C64], out: &mut [C64]| quadratic_form(&model, p, q, out);
        let lya = lyapunov::first_lyapunov_with(&a, pair, &b, None, &mut work)?;
        Ok((model, a, lya, dlambda))
    });
    row.stats.factorizations = work.factorizations;
    row.stats.solves = work.solves;
    let (model, a, lya, dlambda) = match lya {
        Ok(found) => found,
        Err(status) => {
            row.status = status;
            return Ok((row, None));
        }
    };
    row.fill(&lya, dlambda, opts.degenerate_tol);
    Ok((
        row,
        Some(HopfNormalForm {
            model,
            jacobian: a,
            lyapunov: lya,
        }),
    ))
}

/// `<p, (dA/dv) q>` along `param` at the parameters `at` (value `v`), with `dA/dv` by
/// a central difference of the steady-state Jacobians (module docs); `None` where a
/// neighbour is not valid.
fn eigenvalue_derivative_along(
    at: &Params,
    param: Parameter,
    galerkin: &Arc<Galerkin>,
    p: &[C64],
    q: &[C64],
) -> Option<C64> {
    let v = param.of(at);
    let h = 1e-6 * v.abs();
    let jac = |x: f64| {
        Model::new(param.set(at, x), galerkin.clone())
            .ok()
            .map(|m| steady_jacobian(&m))
    };
    let (plus, minus) = (jac(v + h)?, jac(v - h)?);
    let n = plus.nrows();
    let mut s = C64::new(0.0, 0.0);
    for i in 0..n {
        let row: C64 = (0..n)
            .map(|j| q[j] * ((plus[(i, j)] - minus[(i, j)]) / (2.0 * h)))
            .sum();
        s += p[i].conj() * row;
    }
    Some(s)
}

/// Newton on `Re lambda(p)` along `param` from the exact value; fills `w0`, `value`,
/// `omega`, `re_lambda`, `eigen_residual` and the Newton counters of `row`. Returns the
/// model, its Jacobian, the eigenpair and `d lambda / d p` at the converged point.
fn galerkin_hopf(
    base: &Params,
    param: Parameter,
    galerkin: &Arc<Galerkin>,
    opts: &CriticalityOptions,
    row: &mut HopfCriticality,
    work: &mut LinearAlgebraWork,
) -> Result<(Model, Mat<f64>, EigenPair, C64), CriticalityStatus> {
    let mut spectrum = Spectrum::new(galerkin.dim());
    let axis = C64::new(0.0, row.omega_exact);
    let (mut v, mut target) = (row.value_exact, axis);
    let radius = opts.pair_radius * row.omega_exact;
    for _ in 0..opts.newton_max_iter {
        row.stats.newton_iterations += 1;
        let at = param.set(base, v);
        let model =
            Model::new(at, galerkin.clone()).map_err(|_| CriticalityStatus::NoPairOnAxis)?;
        let a = steady_jacobian(&model);
        row.stats.eigen_decompositions += 1;
        let lambda = spectrum
            .nearest(&a, target)
            .ok_or(CriticalityStatus::EigenNoConvergence)?;
        if (lambda - axis).norm() > radius {
            return Err(CriticalityStatus::NoPairOnAxis);
        }
        let pair = lyapunov::eigenpair(&a, lambda, work)?;
        let dl = if param.enters_as_a_constant() {
            eigenvalue_w0_derivative(&model, &pair.p, &pair.q)
        } else {
            eigenvalue_derivative_along(&at, param, galerkin, &pair.p, &pair.q)
                .ok_or(CriticalityStatus::NoPairOnAxis)?
        };
        (row.w0, row.value, row.omega, row.re_lambda) = (at.w0, v, lambda.im, lambda.re);
        row.eigen_residual = pair.residual;
        if !(dl.re.is_finite() && dl.re != 0.0) {
            return Err(CriticalityStatus::NoPairOnAxis);
        }
        let step = -lambda.re / dl.re;
        // Re lambda is known to the round-off of the eigenvalue solver (~eps |A|_F), so
        // a step below that resolution (or below 1e-12 relative) ends the iteration.
        let noise = 64.0 * f64::EPSILON * lyapunov::frobenius(&a) / dl.re.abs();
        if step.abs() <= (1e-12 * v).max(noise) {
            return Ok((model, a, pair, dl));
        }
        v += step;
        target = lambda + dl * step;
    }
    Err(CriticalityStatus::NoConvergence)
}

impl HopfCriticality {
    /// A row with nothing computed yet (NaN numbers, no verdict).
    fn unreached(omega0: f64, modes: usize, w0_exact: f64, omega_exact: f64) -> Self {
        let nan = f64::NAN;
        HopfCriticality {
            status: CriticalityStatus::NoConvergence,
            omega0,
            modes,
            w0_exact,
            omega_exact,
            w0: nan,
            value_exact: w0_exact,
            value: nan,
            omega: nan,
            re_lambda: nan,
            l1: nan,
            l1_scale: nan,
            l1_w: nan,
            criticality: None,
            alpha_prime: nan,
            omega_prime: nan,
            q_w: nan,
            k_w: nan,
            eigen_residual: nan,
            stats: CriticalityStats::default(),
        }
    }

    /// Fills the coefficient, the verdict and the amplitude law from `lya` and
    /// `dlambda = d lambda / d W0` (module docs).
    fn fill(&mut self, lya: &Lyapunov, dlambda: C64, degenerate_tol: f64) {
        let q_w = lya.pair.q[W].norm();
        self.l1 = lya.l1;
        self.l1_scale = lya.term_scale;
        self.l1_w = lya.l1 / (4.0 * q_w * q_w);
        self.q_w = q_w;
        self.alpha_prime = dlambda.re;
        self.omega_prime = dlambda.im;
        self.k_w = -4.0 * q_w * q_w * dlambda.re / (lya.omega * lya.l1);
        self.criticality = Some(if lya.l1.abs() <= degenerate_tol * lya.term_scale {
            Criticality::Degenerate
        } else if lya.l1 < 0.0 {
            Criticality::Supercritical
        } else {
            Criticality::Subcritical
        });
        self.status = CriticalityStatus::Converged;
    }
}

#[cfg(test)]
pub(crate) mod tests;
