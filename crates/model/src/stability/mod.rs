//! Linear stability of the steady cutting state (docs/model.md section 4), certified on the
//! exact characteristic equation.
//!
//! Two methods ([`StabilityMethod`]):
//!
//! - `galerkin` (the default): the Galerkin Jacobian's eigenvalues (faer, sequential)
//!   are candidates. Each one is Newton-polished on the exact `det Delta`
//!   ([`CharMatrix`]); it is *verified* when Newton converges to a root within the
//!   verification radius of where it started, and that distance is its error. The
//!   others are *spurious* (the high-frequency surface modes of the Galerkin model that
//!   are no physics).
//! - `exact`: no eigenproblem; the roots come from `det Delta` alone (closed-form
//!   seeds and Newton, [`crate::locate`]), so the answer does not depend on N.
//!
//! Either way the verdict follows the exact count ([`crate::count`]): the known roots
//! are certified by one argument-principle count on a line `sigma_c` just left of the
//! rightmost known root (or at the tolerance, whichever is further left), and roots the
//! count finds but the candidates missed are located on `det Delta` (from the spurious
//! candidates, then by subdividing the region with counts) and reported with source
//! `exact`. `stable` and `n_unstable` are then exact, and so is the rightmost root.
//! When the roots cannot be certified (a contour within round-off of a root, a nearly
//! multiple root), the status is [`StabilityStatus::Uncertified`] and there is no
//! verdict: never `stable` while a counted root has `Re > tolerance`.

use crate::charmat::{CharMatrix, C64};
use crate::locate::{
    certify, exact_roots, Certification, ExactRoot, ExactStats, LocateFailure, Locator,
};
use crate::modeshape::{classify, exact_eigenvector, exact_kind};
use crate::params::{Derived, Params};
use crate::system::{Model, Phase};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
use faer::{Col, Mat, Par, Spec};
use std::f64::consts::PI;

mod options;
mod result;

pub use options::{StabilityMethod, StabilityOptions};
pub use result::{Root, RootKind, RootSource, Stability, StabilityStatus};

/// faer's eigen parameters for these matrices: the multishift QR with aggressive early
/// deflation from dimension 40 on (faer's default switches at 75). Measured on the
/// N = 64 Jacobian (68 x 68): 1.19 ms against 1.30 ms with the default; no change at
/// N = 16 (see BENCHMARKS.md).
pub fn evd_params() -> Spec<EvdParams, f64> {
    let mut p: Spec<EvdParams, f64> = Default::default();
    p.schur.blocking_threshold = 40;
    p
}

/// A number of Galerkin modes whose spectrum resolves the unstable roots of a delay
/// `tau0` (s) up to frequency `omega` (rad/s): `max(|omega| tau0, 12 tau0)` rounded up
/// to a power of two, at most [`crate::params::MAX_MODES`]. Measured on 360 points
/// (W0 10-100 kN, Omega0 0.15-10 rad/s, 3 and 6 blades, N = 4 ... 256): the smallest
/// sufficient power of two never exceeded `0.85 |omega| tau0`, and every point short of
/// roots had `N / tau0 <= 11.5` per second (see BENCHMARKS.md).
pub fn suggested_modes(tau0: f64, omega: f64) -> usize {
    let need = (omega.abs() * tau0).max(12.0 * tau0).max(4.0);
    (need.ceil() as usize)
        .next_power_of_two()
        .min(crate::params::MAX_MODES)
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
    loc: Locator,
    extra: Vec<C64>,
    last: Option<(Params, Derived)>,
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
            roots: Vec::with_capacity(dim + 8),
            order: Vec::with_capacity(dim),
            loc: Locator::new(),
            extra: Vec::with_capacity(dim),
            last: None,
        }
    }

    /// State dimension these buffers serve.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The roots of the last analysis, rightmost first (by real part, then `im >= 0`
    /// before its conjugate). Verified and spurious roots are interleaved in that order;
    /// roots of source `exact` are among them.
    pub fn roots(&self) -> &[Root] {
        &self.roots
    }

    /// The eigenvector of `root` (one of [`Workspace::roots`] of the last analysis),
    /// written as real and imaginary parts into `re` and `im` (length N + 4, state
    /// order of [`crate::system`]). For a Galerkin root, the Galerkin eigenvector as
    /// faer returns it (unit 2-norm of the packed real pair, arbitrary phase); for a
    /// root of source `exact`, the Galerkin state of the exact eigenfunction
    /// ([`exact_eigenvector`]). Returns false if `root` is not one of the last
    /// analysis's roots.
    pub fn eigenvector(&self, root: &Root, re: &mut [f64], im: &mut [f64]) -> bool {
        if root.source == RootSource::Exact {
            // By value: the NaN Galerkin fields make `==` false.
            let known = self
                .roots
                .iter()
                .any(|r| r.source == RootSource::Exact && r.re == root.re && r.im == root.im);
            return match (&self.last, known) {
                (Some((p, d)), true) => {
                    exact_eigenvector(p, d, self.dim - 4, C64::new(root.re, root.im), re, im);
                    true
                }
                _ => false,
            };
        }
        if self.last.is_none() || self.s_re.nrows() != self.dim {
            return false;
        }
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

    /// The Jacobian at the steady state, as filled by the last `galerkin` analysis
    /// (row, column).
    pub fn jacobian(&self) -> &Mat<f64> {
        &self.jac
    }

    /// Analyses the steady state of `model` with `opts.method`.
    ///
    /// # Example
    /// The first reference point of docs/model.md section 4 (the paper's parameters at
    /// W0 = 30 kN, Omega0 = 9.425 rad/s) is stable: its rightmost root, a verified root
    /// of `det Delta`, is -0.051701 +/- 2.185860 i (1/s).
    /// ```
    /// use drillsweep_model::stability::{StabilityOptions, StabilityStatus, Workspace};
    /// use drillsweep_model::{Model, Params};
    ///
    /// let params = Params { w0: 30e3, omega0: 9.425, ..Params::default() };
    /// let model = Model::with_modes(params, 16)?;
    /// let mut ws = Workspace::new(16);
    /// let s = ws.analyze(&model, &StabilityOptions::default());
    /// assert_eq!(s.status, StabilityStatus::Converged);
    /// assert!(s.stable);
    /// assert_eq!(s.n_unstable, 0);
    /// let r = s.rightmost.unwrap();
    /// assert!(r.verified);
    /// assert!((r.re + 0.051701).abs() <= 5e-7 && (r.im - 2.185860).abs() <= 5e-7);
    /// # Ok::<(), drillsweep_model::ParamError>(())
    /// ```
    ///
    /// # Panics
    /// In the `galerkin` method, if `model.dim()` differs from the workspace's
    /// dimension.
    pub fn analyze(&mut self, model: &Model, opts: &StabilityOptions) -> Stability {
        self.roots.clear();
        self.last = Some((model.params, model.derived));
        let cm = CharMatrix::new(model);
        let mut work = ExactStats::default();
        let cert = match opts.method {
            StabilityMethod::Galerkin => match self.galerkin_candidates(model, &cm, opts) {
                Some(()) => self.certify_candidates(&cm, opts, &mut work),
                None => {
                    let n = crate::count::count_right_of(&cm, opts.tolerance, &mut work.count);
                    let mut s = self.verdict(&cm, opts, work, uncertain(None));
                    s.status = StabilityStatus::EigenNoConvergence;
                    s.failure = None;
                    s.n_unstable_exact = n.ok().map(|c| c.roots);
                    return s;
                }
            },
            StabilityMethod::Exact => {
                let c = exact_roots(&cm, opts.tolerance, &mut self.loc, &mut work);
                let from = c.certified.unwrap_or(f64::NEG_INFINITY);
                self.push_located(&cm, from);
                c
            }
        };
        self.roots
            .sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
        self.verdict(&cm, opts, work, cert)
    }

    /// The Galerkin eigenvalues, polished and labelled, into `self.roots`; `None` when
    /// the eigenvalue iteration fails.
    fn galerkin_candidates(
        &mut self,
        model: &Model,
        cm: &CharMatrix,
        opts: &StabilityOptions,
    ) -> Option<()> {
        assert_eq!(model.dim(), self.dim, "workspace built for another N");
        let n = self.dim;
        let mut u = [0.0; 4 + crate::params::MAX_MODES];
        let u = &mut u[..n];
        model.steady_state_into(u);
        let jac = &mut self.jac;
        model.jacobian(Phase::Cutting, u, |i, j, v| jac[(i, j)] = v);
        let stack = MemStack::new(&mut self.mem);
        evd::evd_real(
            self.jac.as_ref(),
            self.s_re.as_diagonal_mut(),
            self.s_im.as_diagonal_mut(),
            None,
            Some(self.vecs.as_mut()),
            Par::Seq,
            stack,
            self.params,
        )
        .ok()?;
        clear_upper_registers();
        let mut k = 0;
        while k < n {
            let (re, im) = (self.s_re[k], self.s_im[k]);
            // faer packs a conjugate pair (im > 0 first) as the real and imaginary
            // parts of the eigenvector in columns k, k+1.
            let pair = im != 0.0 && k + 1 < n;
            let kind = classify(model, &self.vecs, k, pair, C64::new(re, im));
            let root = polish(cm, C64::new(re, im.abs()), kind, opts);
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
        Some(())
    }

    /// Certifies the verified candidates with the exact count; roots it finds that the
    /// candidates missed (from the spurious candidates as starts, or by subdivision)
    /// are added with source `exact`.
    fn certify_candidates(
        &mut self,
        cm: &CharMatrix,
        opts: &StabilityOptions,
        work: &mut ExactStats,
    ) -> Certification {
        self.loc.clear();
        self.extra.clear();
        for r in self.roots.iter().filter(|r| r.im >= 0.0) {
            if r.verified {
                self.loc.add(ExactRoot {
                    root: C64::new(r.re, r.im),
                    step: r.error,
                    residual: r.residual,
                });
            } else {
                self.extra.push(C64::new(r.galerkin_re, r.galerkin_im));
            }
        }
        let known = self.loc.roots().len();
        let cert = certify(cm, opts.tolerance, &mut self.loc, &self.extra, false, work);
        if self.loc.roots().len() > known {
            // The roots the count proved missing (all found, if uncertified).
            self.push_located(cm, cert.certified.unwrap_or(f64::NEG_INFINITY));
        }
        cert
    }

    /// Adds the located roots with `Re > from` that are not among `self.roots` yet, with
    /// source `exact` (both members of a pair).
    fn push_located(&mut self, cm: &CharMatrix, from: f64) {
        for e in self.loc.roots() {
            let z = e.root;
            if !(z.re > from) {
                continue;
            }
            let known = self.roots.iter().any(|r| {
                r.verified
                    && (C64::new(r.re, r.im) - z).norm()
                        <= crate::locate::SAME_ROOT * z.norm().max(1.0)
            });
            if known {
                continue;
            }
            let root = Root {
                re: z.re,
                im: z.im,
                galerkin_re: f64::NAN,
                galerkin_im: f64::NAN,
                verified: true,
                error: e.step,
                residual: e.residual,
                kind: exact_kind(cm, z),
                source: RootSource::Exact,
            };
            self.roots.push(root);
            if z.im > 0.0 {
                self.roots.push(Root { im: -z.im, ..root });
            }
        }
    }

    /// The verdict from the sorted roots and the certification.
    fn verdict(
        &self,
        cm: &CharMatrix,
        opts: &StabilityOptions,
        work: ExactStats,
        cert: Certification,
    ) -> Stability {
        let n_verified = self.roots.iter().filter(|r| r.verified).count();
        let rightmost = self
            .roots
            .iter()
            .find(|r| r.verified && r.im >= 0.0)
            .copied();
        let mut s = Stability {
            status: StabilityStatus::Uncertified,
            stable: false,
            n_unstable: 0,
            spectral_abscissa: f64::NAN,
            rightmost,
            n_verified,
            n_spurious: self.roots.len() - n_verified,
            tolerance: opts.tolerance,
            n_unstable_exact: cert.n_unstable,
            certified: false,
            complete_right_of: f64::NAN,
            method: opts.method,
            failure: None,
            suggested_modes: None,
            work,
        };
        match (cert.certified, cert.n_unstable, rightmost) {
            (Ok(sigma), Some(n), Some(rm)) => {
                s.status = StabilityStatus::Converged;
                s.stable = n == 0;
                s.n_unstable = n;
                s.spectral_abscissa = rm.re;
                s.certified = true;
                s.complete_right_of = sigma;
            }
            (Err(e), _, _) => s.failure = Some(e),
            _ => {}
        }
        let unlocated = matches!(
            s.failure,
            Some(LocateFailure::Mismatch { .. } | LocateFailure::NotIsolated { .. })
        );
        if unlocated && opts.method == StabilityMethod::Galerkin {
            // The fastest root known right of the tolerance sets the resolution needed.
            let omega = self
                .loc
                .roots()
                .iter()
                .filter(|r| r.root.re > opts.tolerance)
                .map(|r| r.root.im)
                .fold(0.0, f64::max);
            s.suggested_modes = Some(suggested_modes(cm.tau0(), omega).max(2 * (self.dim - 4)));
        }
        s
    }
}

/// Clears the upper halves of the AVX registers after faer's eigen call (`vzeroupper`).
///
/// From N = 32 on faer's kernels leave them dirty, and every SSE-encoded instruction
/// that follows (this crate's baseline x86-64 code and libm's) then pays a false
/// dependency on them: the polishing, labelling and count after the eigen call, and
/// `exp`/`sin` everywhere in the thread, ran about 20 times slower (measured: a libm
/// loop 0.039 s before, 0.82 s after an N = 32 analysis, 0.042 s after `vzeroupper`).
/// Never inlined, so that no caller holds values in the upper halves across it (they
/// are caller-saved in the x86-64 calling conventions).
#[inline(never)]
fn clear_upper_registers() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: vzeroupper only zeroes bits 128.. of the vector registers, which no
        // live value occupies at this call boundary; the CPU supports it (checked).
        unsafe { std::arch::asm!("vzeroupper", options(nomem, nostack, preserves_flags)) }
    }
}

/// A certification that did not happen (the eigenvalue iteration failed first).
fn uncertain(n: Option<usize>) -> Certification {
    Certification {
        n_unstable: n,
        certified: Err(LocateFailure::Mismatch {
            found: 0,
            counted: n.unwrap_or(0),
        }),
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
        source: RootSource::Galerkin,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn model(w0: f64, omega0: f64, n: usize) -> Model {
        Model::at(w0, omega0, n).unwrap()
    }

    #[test]
    fn options_validation_names_field_value_rule() {
        assert!(StabilityOptions::default().validate().is_ok());
        for (tolerance, verify_radius, needle) in [
            (-1.0, 0.25, "`tolerance` = -1 must be finite and >= 0"),
            (1e-9, 0.0, "`verify_radius` = 0 must be in (0, 1]"),
            (1e-9, 2.0, "`verify_radius` = 2 must be in (0, 1]"),
        ] {
            let o = StabilityOptions {
                tolerance,
                verify_radius,
                ..StabilityOptions::default()
            };
            assert_eq!(o.validate().unwrap_err(), needle);
        }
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
