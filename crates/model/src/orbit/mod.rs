//! Periodic orbits of the cutting phase (docs/model.md section 8): one orbit found by
//! shooting, its Floquet multipliers, and the branch of orbits continued in W0 (or any
//! continuous parameter) from a Hopf point by pseudo-arclength ([`branch`]).
//!
//! # Why shooting
//! The field is a stiff-ish ODE of dimension N + 4 whose surface modes are fast and
//! weakly damped, and the rest of the engine integrates it with an adaptive 8(5,3) pair
//! whose events are exact on its dense output. Shooting reuses that integrator: the
//! orbit is a zero of `u(T; u0) - u0` (N + 4 equations, with one phase condition and one
//! arclength condition), its monodromy matrix comes from the variational equations
//! integrated under the same error control, and the same step loop will carry the
//! orbit through bounce and stick by its events and saltation matrices. Collocation
//! would need a mesh fine enough for the fast surface modes (their multipliers sit near
//! 0, so shooting is well conditioned: `M - I` is dominated by `-I` there) and a
//! second description of every switch.
//!
//! # What a row reports
//! Amplitudes come from the orbit sampled at [`BranchOptions::samples`] points per
//! period on the integrator's dense output, each extremum refined by a parabola
//! through its three samples (error about `(2 pi / samples)^4` relative).

#[cfg(test)]
mod along_tests;
pub mod branch;
mod floquet;
mod graze;
mod options;
mod shoot;
#[cfg(test)]
mod switched_tests;
#[cfg(test)]
mod tests;
mod touch;
mod walk;

pub use branch::{
    continue_along, continue_from_hopf, Branch, BranchEnd, BranchOptions, OrbitError, StopAfter,
};
pub use floquet::{eigenvalues, Multipliers};

use serde::{Deserialize, Serialize};

/// What is special about a row of a branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Special {
    /// An ordinary orbit.
    None,
    /// The Hopf point the branch starts from (amplitude 0).
    Hopf,
    /// Fold of cycles: the branch turns back in the parameter (a multiplier through +1).
    Fold,
    /// A real multiplier through -1.
    PeriodDoubling,
    /// A complex pair of multipliers through the unit circle.
    Torus,
    /// `min g_c` over the orbit reaches 0: the orbit starts to lose contact.
    Grazing,
    /// `min (Omega0 + w)` reaches 0: the orbit starts to stick.
    StickTouch,
}

impl Special {
    /// The label in tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            Special::None => "none",
            Special::Hopf => "hopf",
            Special::Fold => "fold",
            Special::PeriodDoubling => "period_doubling",
            Special::Torus => "torus",
            Special::Grazing => "grazing",
            Special::StickTouch => "stick_touch",
        }
    }
}

/// One periodic orbit (or the Hopf point) of a branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Orbit {
    /// Top-drive speed (rad/s).
    pub omega0: f64,
    /// Weight on bit (N).
    pub w0: f64,
    /// The value of the continued parameter (its unit): `w0` on a branch in W0,
    /// `omega0` on one in Omega0.
    pub value: f64,
    /// Period (s).
    pub period: f64,
    /// Half of max - min of `x` over the orbit (m).
    pub amp_x: f64,
    /// Half of max - min of `w` over the orbit (rad/s).
    pub amp_w: f64,
    /// `min (a1 + x) / c0` over the orbit (-): 1 at the Hopf point, 0 at grazing,
    /// negative on an orbit with bit-bounce (the bit's height above the cut).
    pub min_chip: f64,
    /// `min (Omega0 + w) / Omega0` over the orbit (-): 1 at the Hopf point, 0 at stick
    /// touch and on every orbit with stick segments.
    pub min_speed: f64,
    /// Largest modulus of the nontrivial Floquet multipliers (-). At the Hopf row:
    /// `max |exp(lambda T)|` over the eigenvalues other than the crossing pair.
    pub floquet_max: f64,
    /// No nontrivial multiplier outside the unit circle.
    pub stable: bool,
    /// Nontrivial multipliers outside the unit circle (at the Hopf row: eigenvalues
    /// other than the pair with `Re > 0`).
    pub n_unstable: u32,
    /// What is special about the row.
    pub special: Special,
    /// The phases of one period, in order from the start (which is cutting), each
    /// switch once: `cutting` on the smooth branch, `cutting,stick` for stick-slip,
    /// `cutting,interrupted` for bit-bounce, and so on.
    pub phases: String,
    /// Fraction of the period spent stuck (-).
    pub stick_fraction: f64,
    /// Fraction of the period spent out of contact (-).
    pub interrupted_fraction: f64,
    /// `max_i |u_i(T) - u_i(0)| / sigma_i` with the orbit scales `sigma` of
    /// [`branch`] (-); at the Hopf row `|Re lambda| / omega` of the Galerkin pair.
    pub residual: f64,
    /// `|mu_trivial - 1|`, the distance of the multiplier nearest 1 from 1 (-): a check
    /// of the monodromy matrix (0 at the Hopf row; at a fold, where 1 is double, see
    /// [`Multipliers::fold_trivial_error`]).
    pub trivial_error: f64,
    /// The shooting vector `u(0)` (SI state, N + 4 values), on the phase section of the
    /// previous orbit: a start for `simulate`.
    pub start: Vec<f64>,
    /// Corrector iterations spent on this row (for a located special point, on all the
    /// trials of its location; refused steps count for the orbit that followed them).
    pub newton_iterations: u32,
    /// Integrator steps spent on this row, counted as `newton_iterations`.
    pub steps: u64,
}

impl Orbit {
    /// Charges the work done since `before` to this row.
    pub(crate) fn charge(&mut self, before: &OrbitStats, now: &OrbitStats) {
        self.newton_iterations = (now.newton_iterations - before.newton_iterations) as u32;
        self.steps = now.steps - before.steps;
    }
}

/// Work of a branch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OrbitStats {
    /// Corrector iterations (one plain flow each).
    pub newton_iterations: u64,
    /// Variational flows (monodromy matrices).
    pub variational_runs: u64,
    /// Plain flows (corrector iterations and amplitude samples).
    pub flow_runs: u64,
    /// Attempted integrator steps of all flows.
    pub steps: u64,
    /// Right-hand sides of all flows (a variational one counts once).
    pub rhs_calls: u64,
    /// Continuation steps refused (corrector did not converge) and retried shorter.
    pub refused_steps: u64,
    /// Corrector solves spent locating special points.
    pub locate_solves: u64,
}
