//! The settings of a branch ([`BranchOptions`], with their rules) and the early stop
//! ([`StopAfter`]).

use super::{Orbit, Special};
use crate::criticality::{CriticalityError, CriticalityOptions};
use serde::{Deserialize, Serialize};

/// Settings of a branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BranchOptions {
    /// The window of the continued parameter the branch may visit (its unit; N for
    /// W0): it ends when it leaves it.
    pub window: (f64, f64),
    /// First arclength step (-, orbit-scaled units; see the module docs).
    pub step: f64,
    /// Smallest step: a corrector that fails below it ends the branch (-).
    pub min_step: f64,
    /// Largest step (-).
    pub max_step: f64,
    /// Rows at most, the Hopf row included (>= 2); the special points located in the
    /// last step may add to it.
    pub max_points: usize,
    /// Relative tolerance of every flow (the absolute one is `rtol` times the state
    /// scales of `simulate`).
    pub rtol: f64,
    /// The corrector stops when the residual (see [`Orbit::residual`]) is below this.
    pub newton_tol: f64,
    /// Corrector iterations per step at most.
    pub newton_max_iter: u32,
    /// Bit-speed amplitude of the first orbit, a fraction of Omega0 (-).
    pub start_amplitude: f64,
    /// Samples per period for the amplitudes and minima (>= 64).
    pub samples: usize,
    /// The criticality analysis at the start.
    pub criticality: CriticalityOptions,
    /// Whether the branch goes on through grazing and stick touch as orbits of the
    /// switched system (bit-bounce and stick segments; module docs). If not, it ends at
    /// the first of them, as an orbit of the cutting field alone.
    pub through_switches: bool,
    /// When the branch stops before `max_points` or the end of the window.
    pub stop_after: StopAfter,
}

/// A rule that stops a branch early, once it has found what a study needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopAfter {
    /// No early stop.
    None,
    /// Once the branch has a fold row and a grazing or stick-touch row, after the next
    /// orbit: the bistable range and which of bit-bounce and stick-slip comes first.
    FoldAndTouch,
}

impl StopAfter {
    /// The name in specs and files.
    pub fn as_str(self) -> &'static str {
        match self {
            StopAfter::None => "none",
            StopAfter::FoldAndTouch => "fold_and_touch",
        }
    }

    /// Whether `rows` meet the rule.
    pub(super) fn met(self, rows: &[Orbit]) -> bool {
        let has = |f: fn(Special) -> bool| rows.iter().any(|r| f(r.special));
        match self {
            StopAfter::None => false,
            StopAfter::FoldAndTouch => {
                has(|s| s == Special::Fold)
                    && has(|s| matches!(s, Special::Grazing | Special::StickTouch))
            }
        }
    }
}

impl Default for BranchOptions {
    fn default() -> Self {
        BranchOptions {
            window: (1.0, 1e9),
            step: 0.01,
            min_step: 1e-7,
            max_step: 0.1,
            max_points: 500,
            rtol: 1e-12,
            newton_tol: 1e-11,
            newton_max_iter: 16,
            start_amplitude: 0.01,
            samples: 2048,
            criticality: CriticalityOptions::default(),
            through_switches: true,
            stop_after: StopAfter::None,
        }
    }
}

/// Bad settings or a bad starting point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrbitError {
    /// A setting breaks its rule.
    #[error("orbit setting `{field}` = {} {rule}", crate::params::Num(*value))]
    Setting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// The criticality analysis refused its input.
    #[error(transparent)]
    Criticality(#[from] CriticalityError),
}

impl BranchOptions {
    /// Checks every setting against its rule.
    pub fn validate(&self) -> Result<(), OrbitError> {
        let bad = |field, value, rule| Err(OrbitError::Setting { field, value, rule });
        let (lo, hi) = self.window;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi) {
            return bad("window", lo, "must be a range with 0 < from < to");
        }
        for (field, v) in [
            ("step", self.step),
            ("min_step", self.min_step),
            ("max_step", self.max_step),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v, "must be finite and > 0");
            }
        }
        if !(self.min_step <= self.step && self.step <= self.max_step) {
            return bad("step", self.step, "must lie in [min_step, max_step]");
        }
        if self.max_points < 2 {
            return bad("max_points", self.max_points as f64, "must be >= 2");
        }
        if !(self.rtol >= 1e-14 && self.rtol <= 1e-6) {
            return bad("rtol", self.rtol, "must be in [1e-14, 1e-6]");
        }
        if !(self.newton_tol > 0.0 && self.newton_tol < 1e-3) {
            return bad("newton_tol", self.newton_tol, "must be in (0, 1e-3)");
        }
        if self.newton_max_iter < 1 {
            return bad("newton_max_iter", 0.0, "must be >= 1");
        }
        if !(self.start_amplitude > 0.0 && self.start_amplitude < 0.5) {
            return bad(
                "start_amplitude",
                self.start_amplitude,
                "must be in (0, 0.5)",
            );
        }
        if self.samples < 64 {
            return bad("samples", self.samples as f64, "must be >= 64");
        }
        self.criticality.validate().map_err(OrbitError::from)
    }
}
