//! Integration settings: tolerances, step limits and the Runge-Kutta [`Method`].

#[cfg(doc)]
use super::{Integrator, Observables};
use serde::{Deserialize, Serialize};

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (units of y). Component `i` uses `atol * scale_i`, where the
    /// scales are 1 unless set with [`Integrator::set_atol_scale`] (for states that mix
    /// units, e.g. metres and radians).
    pub atol: f64,
    /// Initial step (s); `None` selects it automatically (Hairer's `hinit`).
    pub h0: Option<f64>,
    /// Largest step (s). Events do not need it: they are found exactly on every step,
    /// however many crossings it holds.
    pub h_max: f64,
    /// Smallest step, relative: the run ends with `StepTooSmall` when the step would drop
    /// below `h_min * max(1, |t|)` (s). Scaling with |t| keeps the check meaningful when
    /// h approaches the spacing of f64 values near t.
    pub h_min: f64,
    /// Maximum number of attempted (accepted + rejected) steps.
    pub max_steps: u64,
    /// Width of the final root bracket for events (s).
    pub event_tol: f64,
    /// The Runge-Kutta pair.
    pub pair: Pair,
    /// For [`Pair::Dop853`] and a system with [`Observables`]: the continuous
    /// extension of the switching inputs from the observables chain on every step, the
    /// full extension (three right-hand sides) only at events and samples (`true`, the
    /// default). `false` builds the full extension on every step that has switching
    /// functions to scan, and takes the switching inputs from it: the same polynomial to
    /// rounding (for checks).
    pub lazy_dense: bool,
}

/// The embedded explicit Runge-Kutta pair an [`Integrator`] steps with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Pair {
    /// Dormand-Prince 5(4) with 4th-order dense output: 6 right-hand sides per step.
    Dopri5,
    /// Dormand-Prince 8(5,3) with 7th-order dense output: 12 right-hand sides per step
    /// (+3 when the full dense output is needed; see [`Observables`]).
    #[default]
    Dop853,
}

/// The method of a simulation: one of the Runge-Kutta pairs of an [`Integrator`], or
/// the exponential method, which steps the angle clock itself and hands the time-clock
/// stretches (stick, slow rotation) to dop853.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Dormand-Prince 5(4) with 4th-order dense output: 6 right-hand sides per step.
    Dopri5,
    /// Dormand-Prince 8(5,3) with 7th-order dense output: 12 right-hand sides per step
    /// (+3 when the full dense output is needed; see [`Observables`]). The default: its longer stability reach
    /// along the imaginary axis pays off on the weakly damped surface modes.
    #[default]
    Dop853,
    /// Exponential collocation in the angle clock ([`crate::expo`]) while the bit turns,
    /// dop853 for the stick phase and slow rotation: steps bounded by the mechanics, not
    /// by the fastest surface mode. A simulation method, not an [`Integrator`]'s: its
    /// time-clock stretches are the [`Pair`] of [`Method::pair`].
    Expo,
}

impl Method {
    /// The Runge-Kutta pair of the time-clock steps: the method itself, or dop853 for
    /// the exponential method's stick and slow-rotation stretches.
    pub fn pair(self) -> Pair {
        match self {
            Method::Dopri5 => Pair::Dopri5,
            Method::Dop853 | Method::Expo => Pair::Dop853,
        }
    }
}

impl Method {
    /// Name as in specs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
            Method::Expo => "expo",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;

    /// Parses `dop853`, `dopri5` or `expo`; the error states the rule.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dop853" => Ok(Method::Dop853),
            "dopri5" => Ok(Method::Dopri5),
            "expo" => Ok(Method::Expo),
            _ => Err(
                "use \"dop853\" (Dormand-Prince 8(5,3), the default), \"dopri5\" (5(4)) or \"expo\" (exponential collocation in the angle clock)"
                    .to_string(),
            ),
        }
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rtol: 1e-8,
            atol: 1e-10,
            h0: None,
            h_max: f64::INFINITY,
            h_min: 1e-14,
            max_steps: 10_000_000,
            event_tol: 1e-12,
            pair: Pair::default(),
            lazy_dense: true,
        }
    }
}
