//! Linear stability of the steady cutting state (MODEL.md section 4).
//!
//! The Galerkin Jacobian's eigenvalues (faer, sequential) are candidates. Each one is
//! Newton-polished on the exact `det Delta` ([`CharMatrix`]); it is *verified* when
//! Newton converges to a root within the verification radius of where it started,
//! and that distance is its error. The others are *spurious* (the high-frequency
//! surface modes of the Galerkin model that are no physics). Stability is read from
//! the verified roots only, with an explicit tolerance on the real part.

use crate::charmat::{CharMatrix, C64};
use crate::system::{Model, Phase, A1, B, THETA, V, W, X};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
use faer::{Col, Mat, Par, Spec};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Options of a stability analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StabilityOptions {
    /// A verified root with `Re > tolerance` (1/s) counts as unstable; roots with
    /// `|Re| <= tolerance` are neutral to this tolerance and do not.
    pub tolerance: f64,
    /// A candidate is verified when Newton converges within `verify_radius * 2 pi /
    /// tau0` of the Galerkin eigenvalue (-, a fraction of the spacing of the delay
    /// equation's root chains). Converging within a quarter of the spacing means Newton
    /// found the candidate's own root, not a neighbour; the spurious surface modes lie
    /// several spacings from any true root.
    pub verify_radius: f64,
    /// Newton stops when its step is below `newton_tol * max(1, |l|)` (relative, -).
    pub newton_tol: f64,
    /// Newton iteration limit per candidate.
    pub newton_max_iter: u32,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        StabilityOptions {
            tolerance: 1e-9,
            verify_radius: 0.25,
            newton_tol: 1e-14,
            newton_max_iter: 30,
        }
    }
}

impl StabilityOptions {
    /// Checks that every option is finite and in range; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(format!(
                "`tolerance` = {} must be finite and >= 0",
                self.tolerance
            ));
        }
        if !(self.verify_radius.is_finite() && self.verify_radius > 0.0) {
            return Err(format!(
                "`verify_radius` = {} must be finite and > 0",
                self.verify_radius
            ));
        }
        if !(self.newton_tol.is_finite() && self.newton_tol > 0.0) {
            return Err(format!(
                "`newton_tol` = {} must be finite and > 0",
                self.newton_tol
            ));
        }
        if self.newton_max_iter == 0 {
            return Err("`newton_max_iter` must be >= 1".to_string());
        }
        Ok(())
    }
}

/// Where an eigenvector's weight lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootKind {
    /// Most of the mode's energy is axial: `K_a |x|^2 + M |v|^2`.
    Axial,
    /// Most of it is torsional: `K_t |theta|^2 + I |w|^2`.
    Torsional,
    /// Most of it is in the cut surface: `K_a int_0^1 |Lbar(s)|^2 ds`.
    Surface,
}

impl RootKind {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            RootKind::Axial => "axial",
            RootKind::Torsional => "torsional",
            RootKind::Surface => "surface",
        }
    }
}

/// One characteristic root.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Root {
    /// Real part (1/s): the polished root if verified, else the Galerkin eigenvalue.
    pub re: f64,
    /// Imaginary part (rad/s), likewise.
    pub im: f64,
    /// The Galerkin eigenvalue's real part (1/s).
    pub galerkin_re: f64,
    /// The Galerkin eigenvalue's imaginary part (rad/s).
    pub galerkin_im: f64,
    /// Whether Newton on `det Delta` confirmed a true root nearby.
    pub verified: bool,
    /// Distance (1/s) between the Galerkin eigenvalue and the polished root, or, for a
    /// spurious root, how far Newton got before it stopped.
    pub error: f64,
    /// Relative residual of `det Delta` at `(re, im)`.
    pub residual: f64,
    /// Where the Galerkin eigenvector's energy lies.
    pub kind: RootKind,
}

/// How the analysis of one point ended; a failure is a value, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilityStatus {
    /// Eigenvalues computed; the verdict below is meaningful.
    Converged,
    /// The eigenvalue iteration did not converge (or the Jacobian was not finite).
    EigenNoConvergence,
    /// No candidate could be verified, so there is no verdict (raise N).
    NoVerifiedRoot,
}

impl StabilityStatus {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            StabilityStatus::Converged => "converged",
            StabilityStatus::EigenNoConvergence => "eigen_no_convergence",
            StabilityStatus::NoVerifiedRoot => "no_verified_root",
        }
    }
}

/// The verdict of one stability analysis; the roots themselves stay in the
/// [`Workspace`] (see [`Workspace::roots`]) so that a sweep allocates nothing per point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stability {
    /// How the analysis ended.
    pub status: StabilityStatus,
    /// `n_unstable == 0` (and a verdict exists).
    pub stable: bool,
    /// Number of verified roots with `Re > tolerance`, conjugates counted separately.
    pub n_unstable: usize,
    /// Largest real part among verified roots (1/s); NaN without a verdict.
    pub spectral_abscissa: f64,
    /// The verified root with the largest real part (`im >= 0` of a pair).
    pub rightmost: Option<Root>,
    /// Number of verified roots.
    pub n_verified: usize,
    /// Number of spurious roots.
    pub n_spurious: usize,
    /// The tolerance used (1/s).
    pub tolerance: f64,
}

/// faer's eigen parameters for these matrices: the multishift QR with aggressive early
/// deflation from dimension 40 on (faer's default switches at 75). Measured on the
/// N = 64 Jacobian (68 x 68): 1.19 ms against 1.30 ms with the default; no change at
/// N = 16 (see BENCHMARKS.md).
pub fn evd_params() -> Spec<EvdParams, f64> {
    let mut p: Spec<EvdParams, f64> = Default::default();
    p.schur.blocking_threshold = 40;
    p
}

/// Reusable buffers for stability analyses at one N. One per thread; after the first
/// call, [`Workspace::analyze`] allocates nothing.
pub struct Workspace {
    dim: usize,
    jac: Mat<f64>,
    s_re: Col<f64>,
    s_im: Col<f64>,
    vecs: Mat<f64>,
    mem: MemBuffer,
    params: Spec<EvdParams, f64>,
    roots: Vec<Root>,
    order: Vec<usize>,
}

impl Workspace {
    /// Buffers for `modes` Galerkin modes (state dimension `modes + 4`).
    pub fn new(modes: usize) -> Self {
        let dim = modes + 4;
        let params = evd_params();
        let req = evd::evd_scratch::<f64>(
            dim,
            ComputeEigenvectors::No,
            ComputeEigenvectors::Yes,
            Par::Seq,
            params,
        );
        Workspace {
            dim,
            jac: Mat::zeros(dim, dim),
            s_re: Col::zeros(dim),
            s_im: Col::zeros(dim),
            vecs: Mat::zeros(dim, dim),
            mem: MemBuffer::new(req),
            params,
            roots: Vec::with_capacity(dim),
            order: Vec::with_capacity(dim),
        }
    }

    /// State dimension these buffers serve.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The roots of the last analysis, rightmost first (by real part, then `im >= 0`
    /// before its conjugate). Verified and spurious roots are interleaved in that order.
    pub fn roots(&self) -> &[Root] {
        &self.roots
    }

    /// The Galerkin eigenvector of `root` (one of [`Workspace::roots`] of the last
    /// analysis), written as real and imaginary parts into `re` and `im` (length
    /// N + 4, state order of [`crate::system`]). Returns false if `root` is not one of
    /// the last analysis's roots. The vector is as faer returns it (unit 2-norm of the
    /// packed real pair, arbitrary phase).
    pub fn eigenvector(&self, root: &Root, re: &mut [f64], im: &mut [f64]) -> bool {
        let n = self.dim;
        let mut k = 0;
        while k < n {
            let pair = self.s_im[k] != 0.0 && k + 1 < n;
            let hit =
                |kk: usize| self.s_re[kk] == root.galerkin_re && self.s_im[kk] == root.galerkin_im;
            if hit(k) || (pair && hit(k + 1)) {
                let sign = if pair && hit(k + 1) { -1.0 } else { 1.0 };
                for i in 0..n {
                    re[i] = self.vecs[(i, k)];
                    im[i] = if pair {
                        sign * self.vecs[(i, k + 1)]
                    } else {
                        0.0
                    };
                }
                return true;
            }
            k += if pair { 2 } else { 1 };
        }
        false
    }

    /// The Jacobian at the steady state, as filled by the last analysis (row, column).
    pub fn jacobian(&self) -> &Mat<f64> {
        &self.jac
    }

    /// Analyses the steady state of `model`.
    ///
    /// # Panics
    /// If `model.dim()` differs from the workspace's dimension.
    pub fn analyze(&mut self, model: &Model, opts: &StabilityOptions) -> Stability {
        assert_eq!(model.dim(), self.dim, "workspace built for another N");
        let n = self.dim;
        let mut u = [0.0; 4 + crate::params::MAX_MODES];
        let u = &mut u[..n];
        model.steady_state_into(u);
        let jac = &mut self.jac;
        model.jacobian(Phase::Cutting, u, |i, j, v| jac[(i, j)] = v);

        self.roots.clear();
        let no_verdict = |status| Stability {
            status,
            stable: false,
            n_unstable: 0,
            spectral_abscissa: f64::NAN,
            rightmost: None,
            n_verified: 0,
            n_spurious: 0,
            tolerance: opts.tolerance,
        };
        let stack = MemStack::new(&mut self.mem);
        let ok = evd::evd_real(
            self.jac.as_ref(),
            self.s_re.as_diagonal_mut(),
            self.s_im.as_diagonal_mut(),
            None,
            Some(self.vecs.as_mut()),
            Par::Seq,
            stack,
            self.params,
        );
        if ok.is_err() {
            return no_verdict(StabilityStatus::EigenNoConvergence);
        }

        let cm = CharMatrix::new(model);
        let mut k = 0;
        while k < n {
            let (re, im) = (self.s_re[k], self.s_im[k]);
            // faer packs a conjugate pair (im > 0 first) as the real and imaginary
            // parts of the eigenvector in columns k, k+1.
            let pair = im != 0.0 && k + 1 < n;
            let kind = classify(model, &self.vecs, k, pair, C64::new(re, im));
            let root = polish(&cm, C64::new(re, im.abs()), kind, opts);
            self.roots.push(root);
            if pair {
                self.roots.push(Root {
                    im: -root.im,
                    galerkin_im: -root.galerkin_im,
                    ..root
                });
                k += 2;
            } else {
                k += 1;
            }
        }
        dedupe(&mut self.roots, &mut self.order);
        self.roots
            .sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));

        let mut n_unstable = 0;
        let mut n_verified = 0;
        let mut rightmost: Option<Root> = None;
        for r in &self.roots {
            if !r.verified {
                continue;
            }
            n_verified += 1;
            if r.re > opts.tolerance {
                n_unstable += 1;
            }
            if rightmost.is_none() && r.im >= 0.0 {
                rightmost = Some(*r);
            }
        }
        let Some(rm) = rightmost else {
            let mut s = no_verdict(StabilityStatus::NoVerifiedRoot);
            s.n_spurious = self.roots.len();
            return s;
        };
        Stability {
            status: StabilityStatus::Converged,
            stable: n_unstable == 0,
            n_unstable,
            spectral_abscissa: rm.re,
            rightmost: Some(rm),
            n_verified,
            n_spurious: self.roots.len() - n_verified,
            tolerance: opts.tolerance,
        }
    }
}

/// Newton-polishes one candidate (with `im >= 0`) and decides whether it is verified.
fn polish(cm: &CharMatrix, l0: C64, kind: RootKind, opts: &StabilityOptions) -> Root {
    let radius = opts.verify_radius * 2.0 * PI / cm.tau0();
    // Near a simple root Newton's first step is about the distance to it, so an
    // iterate that leaves the radius means no root nearby: stop there (most spurious
    // modes stop after one step, which keeps the verification nearly free).
    let out = cm.newton(l0, opts.newton_tol, opts.newton_max_iter, radius);
    let dist = (out.root - l0).norm();
    let verified = out.converged && dist <= radius && out.root.re.is_finite();
    let best = if verified { out.root } else { l0 };
    Root {
        re: best.re,
        im: if verified && l0.im == 0.0 {
            0.0
        } else {
            best.im
        },
        galerkin_re: l0.re,
        galerkin_im: l0.im,
        verified,
        error: dist,
        residual: if verified {
            out.residual
        } else {
            cm.relative_residual(l0)
        },
        kind,
    }
}

/// When two candidates polish to the same root, only the nearer one stays verified:
/// a true root is reported once.
fn dedupe(roots: &mut [Root], order: &mut Vec<usize>) {
    order.clear();
    order.extend((0..roots.len()).filter(|&i| roots[i].verified));
    order.sort_by(|&a, &b| roots[a].error.total_cmp(&roots[b].error));
    for x in 0..order.len() {
        let i = order[x];
        if !roots[i].verified {
            continue;
        }
        for &j in &order[x + 1..] {
            let (a, b) = (&roots[i], &roots[j]);
            let same = (a.re - b.re).abs() + (a.im - b.im).abs()
                <= 1e-8 * (a.re.abs() + a.im.abs()).max(1.0);
            if same && roots[j].verified {
                let r = &mut roots[j];
                r.verified = false;
                r.re = r.galerkin_re;
                r.im = r.galerkin_im;
            }
        }
    }
}

/// Labels an eigenvector by where its weight lies.
///
/// A physical mode's surface is the transport image of the bit's motion: for `e^{lt}`
/// the linearised PDE gives exactly `Lbar*(s) = -X e^{-l tau0 s} - (d0/2pi) Theta
/// (1 - e^{-l tau0 s})`. The part of the Galerkin surface that is *not* this image is
/// the surface's own weight; when it exceeds the image, the mode is `surface`.
/// Otherwise the axial (`K_a |x|^2 + M |v|^2`) and torsional (`K_t |theta|^2 + I |w|^2`)
/// energies decide. All integrals are in closed form, so this costs O(N) per root.
fn classify(model: &Model, vecs: &Mat<f64>, k: usize, pair: bool, l: C64) -> RootKind {
    let comp = |i: usize| -> C64 {
        if pair {
            C64::new(vecs[(i, k)], vecs[(i, k + 1)])
        } else {
            C64::new(vecs[(i, k)], 0.0)
        }
    };
    let p = &model.params;
    let n = model.modes();
    let (x, th) = (comp(X), comp(THETA));
    let e_ax = p.ka * x.norm_sqr() + p.mass * comp(V).norm_sqr();
    let e_tor = p.kt * th.norm_sqr() + p.inertia * comp(W).norm_sqr();

    // Galerkin surface: a0 (1-s) + a1 s + sum b_k sin(k pi s), a0 = -x (cutting).
    let a0 = -x;
    let a1 = comp(A1);
    // Image: D e^{alpha s} + C with alpha = -l tau0.
    let alpha = -l * model.derived.tau0;
    let c = -th * (model.derived.d0 / (2.0 * PI));
    let dd = -x - c;
    let ex = alpha.exp();
    let one = C64::new(1.0, 0.0);
    let (i0, i1) = if alpha.norm() < 1e-4 {
        (one + alpha / 2.0, C64::new(0.5, 0.0) + alpha / 3.0)
    } else {
        (
            (ex - one) / alpha,
            (ex * (alpha - one) + one) / (alpha * alpha),
        )
    };
    let two_re = 2.0 * alpha.re;
    let i_abs = if two_re.abs() < 1e-4 {
        1.0 + two_re / 2.0
    } else {
        (two_re.exp() - 1.0) / two_re
    };
    // int |G|^2, int conj(G) Lbar*, int |Lbar*|^2.
    let alpha2 = alpha * alpha;
    let mut gg = (a0.norm_sqr() + a1.norm_sqr()) / 3.0 + (a0.conj() * a1).re / 3.0;
    let mut g_img = a0.conj() * (dd * (i0 - i1) + c * 0.5) + a1.conj() * (dd * i1 + c * 0.5);
    for kk in 1..n {
        let b = comp(B + kk - 1);
        let kp = kk as f64 * PI;
        let alt = if kk % 2 == 0 { 1.0 } else { -1.0 };
        gg += 2.0 * (a0.conj() * b).re / kp - 2.0 * alt * (a1.conj() * b).re / kp;
        gg += b.norm_sqr() / 2.0;
        // int_0^1 sin(k pi s) e^{alpha s} ds, with the division done as one real one.
        let z = alpha2 + kp * kp;
        let s_k = (one - ex * alt) * z.conj() * (kp / z.norm_sqr());
        g_img += b.conj() * (dd * s_k + c * ((1.0 - alt) / kp));
    }
    let img = dd.norm_sqr() * i_abs + 2.0 * (c.conj() * dd * i0).re + c.norm_sqr();
    let own = (gg - 2.0 * g_img.re + img).max(0.0);
    if !(own.is_finite() && img.is_finite()) || own > img {
        RootKind::Surface
    } else if e_ax >= e_tor {
        RootKind::Axial
    } else {
        RootKind::Torsional
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn model(w0: f64, omega0: f64, n: usize) -> Model {
        Model::with_modes(
            Params {
                w0,
                omega0,
                ..Params::default()
            },
            n,
        )
        .unwrap()
    }

    #[test]
    fn eigenvector_packing_is_what_classify_assumes() {
        let m = model(30e3, 9.425, 8);
        let mut ws = Workspace::new(8);
        ws.analyze(&m, &StabilityOptions::default());
        let n = ws.dim;
        let mut k = 0;
        while k < n {
            let l = C64::new(ws.s_re[k], ws.s_im[k]);
            let pair = l.im != 0.0;
            let v: Vec<C64> = (0..n)
                .map(|i| {
                    C64::new(
                        ws.vecs[(i, k)],
                        if pair { ws.vecs[(i, k + 1)] } else { 0.0 },
                    )
                })
                .collect();
            let vn: f64 = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            for i in 0..n {
                let jv: C64 = (0..n).map(|j| v[j] * ws.jac[(i, j)]).sum();
                assert!(
                    (jv - v[i] * l).norm() < 1e-8 * vn * l.norm().max(1.0),
                    "row {i} of pair {k}"
                );
            }
            if pair {
                assert_eq!(ws.s_im[k + 1], -l.im);
                assert!(l.im > 0.0);
            }
            k += if pair { 2 } else { 1 };
        }
    }
}
