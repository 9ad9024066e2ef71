//! The settings of a stability analysis: the [`StabilityMethod`] and the
//! [`StabilityOptions`].

use serde::{Deserialize, Serialize};

/// How the characteristic roots are found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilityMethod {
    /// Eigenvalues of the Galerkin Jacobian, verified on `det Delta` and certified by
    /// the exact count.
    #[default]
    Galerkin,
    /// Roots of `det Delta` alone (count, locate, polish), independent of N.
    Exact,
}

impl StabilityMethod {
    /// The name used by `--method` and `[stability] method`.
    pub fn as_str(self) -> &'static str {
        match self {
            StabilityMethod::Galerkin => "galerkin",
            StabilityMethod::Exact => "exact",
        }
    }
}

impl std::str::FromStr for StabilityMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "galerkin" => Ok(StabilityMethod::Galerkin),
            "exact" => Ok(StabilityMethod::Exact),
            _ => Err("must be \"galerkin\" (Galerkin eigenvalues certified by the exact count) or \"exact\" (det Delta alone)".into()),
        }
    }
}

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
    /// several spacings from any true root. In `(0, 1]`: beyond one spacing Newton may
    /// land on a neighbouring root of the chain.
    pub verify_radius: f64,
    /// Newton stops when its step is below `newton_tol * max(1, |l|)` (relative, -).
    pub newton_tol: f64,
    /// Newton iteration limit per candidate.
    pub newton_max_iter: u32,
    /// How the roots are found.
    pub method: StabilityMethod,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        StabilityOptions {
            tolerance: 1e-9,
            verify_radius: 0.25,
            newton_tol: 1e-14,
            newton_max_iter: 30,
            method: StabilityMethod::Galerkin,
        }
    }
}

impl StabilityOptions {
    /// Checks that every option is finite and in range; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(format!(
                "`tolerance` = {} must be finite and >= 0",
                crate::params::Num(self.tolerance)
            ));
        }
        if !(self.verify_radius.is_finite()
            && self.verify_radius > 0.0
            && self.verify_radius <= 1.0)
        {
            return Err(format!(
                "`verify_radius` = {} must be in (0, 1]",
                crate::params::Num(self.verify_radius)
            ));
        }
        if !(self.newton_tol.is_finite() && self.newton_tol > 0.0) {
            return Err(format!(
                "`newton_tol` = {} must be finite and > 0",
                crate::params::Num(self.newton_tol)
            ));
        }
        if self.newton_max_iter == 0 {
            return Err("`newton_max_iter` must be >= 1".to_string());
        }
        Ok(())
    }
}
