//! What a stability analysis returns: the verified and spurious [`Root`]s, their
//! [`RootKind`] and [`RootSource`], the [`StabilityStatus`] and the verdict
//! ([`Stability`]).

use super::StabilityMethod;
#[cfg(doc)]
use super::{suggested_modes, Workspace};
use crate::locate::{ExactStats, LocateFailure};
use serde::{Deserialize, Serialize};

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

/// Where a root comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootSource {
    /// A Galerkin eigenvalue (polished on `det Delta` when verified).
    Galerkin,
    /// Located on `det Delta` alone: exact mode, or a root the Galerkin spectrum
    /// missed that the count found.
    Exact,
}

impl RootSource {
    /// The label used in tables and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            RootSource::Galerkin => "galerkin",
            RootSource::Exact => "exact",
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
    /// The Galerkin eigenvalue's real part (1/s); NaN for a root of source `exact`.
    pub galerkin_re: f64,
    /// The Galerkin eigenvalue's imaginary part (rad/s); NaN for source `exact`.
    pub galerkin_im: f64,
    /// Whether the value is a true root of `det Delta` (always, for source `exact`).
    pub verified: bool,
    /// Distance (1/s) between the Galerkin eigenvalue and the polished root, or, for a
    /// spurious root, how far Newton got before it stopped; for source `exact`, the
    /// last Newton step (the error to first order).
    pub error: f64,
    /// Relative residual of `det Delta` at `(re, im)`.
    pub residual: f64,
    /// Where the eigenvector's energy lies (for source `exact`: the null vector's).
    pub kind: RootKind,
    /// Where the root comes from.
    pub source: RootSource,
}

/// How the analysis of one point ended; a failure is a value, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilityStatus {
    /// Eigenvalues computed; the verdict below is meaningful.
    Converged,
    /// The eigenvalue iteration did not converge (or the Jacobian was not finite).
    EigenNoConvergence,
    /// No candidate could be verified, so there is no verdict (raise N). Not produced
    /// since the exact count locates missing roots itself; kept for old files.
    NoVerifiedRoot,
    /// The roots could not be certified by the exact count (see
    /// [`Stability::failure`]), so there is no verdict.
    Uncertified,
}

impl StabilityStatus {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            StabilityStatus::Converged => "converged",
            StabilityStatus::EigenNoConvergence => "eigen_no_convergence",
            StabilityStatus::NoVerifiedRoot => "no_verified_root",
            StabilityStatus::Uncertified => "uncertified",
        }
    }
}

/// The verdict of one stability analysis; the roots themselves stay in the
/// [`Workspace`] (see [`Workspace::roots`]) so that a sweep allocates nothing per point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stability {
    /// How the analysis ended; only `converged` carries a verdict.
    pub status: StabilityStatus,
    /// `n_unstable == 0`, certified (false without a verdict).
    pub stable: bool,
    /// Number of roots with `Re > tolerance`, conjugates counted separately, by the
    /// exact count (0 without a verdict).
    pub n_unstable: usize,
    /// The rightmost root's real part (1/s), certified; NaN without a verdict.
    pub spectral_abscissa: f64,
    /// The verified root with the largest real part (`im >= 0` of a pair); without a
    /// verdict, the best one known.
    pub rightmost: Option<Root>,
    /// Number of verified roots (source `exact` included).
    pub n_verified: usize,
    /// Number of spurious roots.
    pub n_spurious: usize,
    /// The tolerance used (1/s).
    pub tolerance: f64,
    /// Roots with `Re > tolerance` by the argument principle, independent of N; `None`
    /// when the count itself failed (a root within round-off of the line).
    pub n_unstable_exact: Option<usize>,
    /// Whether the located roots account for every root the count finds (then
    /// `status` is `converged`).
    pub certified: bool,
    /// Every root with `Re > complete_right_of` (1/s) is in [`Workspace::roots`]
    /// (NaN when not certified); it is at most the tolerance, just left of the
    /// rightmost root.
    pub complete_right_of: f64,
    /// How the roots were found.
    pub method: StabilityMethod,
    /// Why the roots are not certified.
    #[serde(skip)]
    pub failure: Option<LocateFailure>,
    /// A number of Galerkin modes whose spectrum would resolve the missing roots, when
    /// not certified in the `galerkin` method (see [`suggested_modes`]).
    pub suggested_modes: Option<usize>,
    /// The work of the exact count, the Newton polishes and the subdivision.
    pub work: ExactStats,
}
