//! Serializable reports of single-point commands (`stability`, `simulate`): the JSON
//! contract and the human-readable tables.

use drillsweep_model::stability::{Root, Stability, StabilityStatus};
use drillsweep_model::{Derived, Model, Params};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The steady cutting state, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct Steady {
    /// Depth of cut per revolution (m).
    pub d0: f64,
    /// Penetration rate (m/s).
    pub v0: f64,
    /// Steady twist (rad).
    pub phi_s: f64,
    /// Blade-passing delay (s).
    pub tau0: f64,
}

impl From<&Derived> for Steady {
    fn from(d: &Derived) -> Self {
        Steady {
            d0: d.d0,
            v0: d.v0,
            phi_s: d.phi_s,
            tau0: d.tau0,
        }
    }
}

/// The rightmost verified root.
#[derive(Debug, Clone, Serialize)]
pub struct Rightmost {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// `axial`, `torsional` or `surface`.
    pub kind: &'static str,
    /// Distance from the Galerkin eigenvalue to the polished root (1/s).
    pub error: f64,
}

/// One eigenvalue of the Galerkin model, polished when verified.
#[derive(Debug, Clone, Serialize)]
pub struct Eigenvalue {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// Whether it is a true root of `det Delta`.
    pub verified: bool,
    /// Distance between the Galerkin value and the polished root (1/s).
    pub error: f64,
    /// `axial`, `torsional` or `surface`.
    pub kind: &'static str,
    /// The Galerkin eigenvalue's real part (1/s).
    pub galerkin_re: f64,
    /// The Galerkin eigenvalue's imaginary part (rad/s).
    pub galerkin_im: f64,
    /// Relative residual of `det Delta` at `(re, im)`.
    pub residual: f64,
}

impl From<&Root> for Eigenvalue {
    fn from(r: &Root) -> Self {
        Eigenvalue {
            re: r.re,
            im: r.im,
            verified: r.verified,
            error: r.error,
            kind: r.kind.as_str(),
            galerkin_re: r.galerkin_re,
            galerkin_im: r.galerkin_im,
            residual: r.residual,
        }
    }
}

/// The JSON object of `drillsweep stability --json`.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityReport {
    /// Every parameter, resolved (SI).
    pub params: BTreeMap<&'static str, f64>,
    /// Number of Galerkin modes N.
    pub modes: usize,
    /// The steady state.
    pub steady: Steady,
    /// `converged`, `eigen_no_convergence` or `no_verified_root`.
    pub status: &'static str,
    /// No verified root with Re > tolerance.
    pub stable: bool,
    /// Number of verified roots with Re > tolerance.
    pub n_unstable: usize,
    /// Largest real part of a verified root (1/s); null without a verdict.
    pub spectral_abscissa: f64,
    /// The tolerance used (1/s).
    pub tolerance: f64,
    /// The rightmost verified root; null without a verdict.
    pub rightmost: Option<Rightmost>,
    /// Number of verified and of spurious roots.
    pub n_verified: usize,
    /// Number of spurious roots.
    pub n_spurious: usize,
    /// All roots, rightmost first.
    pub eigenvalues: Vec<Eigenvalue>,
}

/// The parameters as an ordered name -> value map.
pub fn params_map(p: &Params) -> BTreeMap<&'static str, f64> {
    p.entries().into_iter().collect()
}

impl StabilityReport {
    /// Builds the report of one analysis.
    pub fn new(model: &Model, s: &Stability, roots: &[Root]) -> Self {
        StabilityReport {
            params: params_map(&model.params),
            modes: model.modes(),
            steady: Steady::from(&model.derived),
            status: s.status.as_str(),
            stable: s.stable,
            n_unstable: s.n_unstable,
            spectral_abscissa: s.spectral_abscissa,
            tolerance: s.tolerance,
            rightmost: s.rightmost.map(|r| Rightmost {
                re: r.re,
                im: r.im,
                kind: r.kind.as_str(),
                error: r.error,
            }),
            n_verified: s.n_verified,
            n_spurious: s.n_spurious,
            eigenvalues: roots.iter().map(Eigenvalue::from).collect(),
        }
    }

    /// The readable table of `drillsweep stability`.
    pub fn table(&self) -> String {
        let mut o = String::new();
        let p = &self.params;
        let _ = writeln!(
            o,
            "W0 = {} N, Omega0 = {} rad/s, N = {} modes",
            p["w0"], p["omega0"], self.modes
        );
        let _ = writeln!(
            o,
            "steady: d0 = {:.7} m, V0 = {:.6e} m/s, phi_s = {:.6} rad, tau0 = {:.6} s",
            self.steady.d0, self.steady.v0, self.steady.phi_s, self.steady.tau0
        );
        match (&self.rightmost, self.status) {
            (Some(r), _) => {
                let _ = writeln!(
                    o,
                    "verdict: {} ({} unstable, tolerance {:e} 1/s); rightmost {:.6} {} {:.6} i ({}, error {:.1e})",
                    if self.stable { "STABLE" } else { "UNSTABLE" },
                    self.n_unstable,
                    self.tolerance,
                    r.re,
                    if r.im < 0.0 { "-" } else { "+/-" },
                    r.im.abs(),
                    r.kind,
                    r.error
                );
            }
            (None, status) => {
                let _ = writeln!(o, "verdict: none ({status})");
            }
        }
        let _ = writeln!(
            o,
            "{} roots: {} verified, {} spurious\n",
            self.eigenvalues.len(),
            self.n_verified,
            self.n_spurious
        );
        let _ = writeln!(
            o,
            "{:>14} {:>14}  {:<9} {:>9}  {:<10} {:>14} {:>14}",
            "re (1/s)", "im (rad/s)", "status", "error", "kind", "galerkin re", "galerkin im"
        );
        for e in &self.eigenvalues {
            let _ = writeln!(
                o,
                "{:>14.6} {:>14.6}  {:<9} {:>9.1e}  {:<10} {:>14.6} {:>14.6}",
                e.re,
                e.im,
                if e.verified { "verified" } else { "spurious" },
                e.error,
                e.kind,
                e.galerkin_re,
                e.galerkin_im
            );
        }
        o
    }
}

/// Whether a status has a verdict.
pub fn has_verdict(s: StabilityStatus) -> bool {
    s == StabilityStatus::Converged
}
