//! The settings of one analysis as given, in a spec or on the command line: a
//! stability analysis, a simulation and its perturbation, each resolved into the
//! model's options with the model's own validator.

use super::{InvalidSetting, Setting};
use drillsweep_model::integrate::Method;
use drillsweep_model::simulate::{Perturbation, SimOptions};
use drillsweep_model::stability::{StabilityMethod, StabilityOptions};

/// The settings of a stability analysis as given (a spec's `[stability]`, the flags of
/// `drillsweep stability`); `None` takes the default of [`StabilityOptions`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StabilityInput {
    /// Real-part tolerance (1/s).
    pub tolerance: Option<f64>,
    /// Verification radius, a fraction of the root-chain spacing `2 pi / tau0` (-).
    pub verify_radius: Option<f64>,
    /// How the roots are found.
    pub method: Option<StabilityMethod>,
}

impl StabilityInput {
    /// The options, each value checked by `StabilityOptions::validate`.
    pub fn options(&self) -> Result<StabilityOptions, InvalidSetting> {
        let mut o = StabilityOptions::default();
        // The defaults pass, so the first failure after setting a field is that field's.
        if let Some(t) = self.tolerance {
            o.tolerance = t;
            o.validate()
                .map_err(|m| InvalidSetting::from_message(Setting::Tolerance, "tolerance", t, m))?;
        }
        if let Some(r) = self.verify_radius {
            o.verify_radius = r;
            o.validate().map_err(|m| {
                InvalidSetting::from_message(Setting::VerifyRadius, "verify_radius", r, m)
            })?;
        }
        if let Some(m) = self.method {
            o.method = m;
        }
        Ok(o)
    }
}

/// The real-part tolerance (1/s) of a lobe diagram's `on_boundary`: the rule and
/// default of a stability verdict's tolerance.
pub fn lobes_tolerance(value: Option<f64>) -> Result<f64, InvalidSetting> {
    let input = StabilityInput {
        tolerance: value,
        ..StabilityInput::default()
    };
    input
        .options()
        .map(|o| o.tolerance)
        .map_err(|e| InvalidSetting {
            setting: Setting::LobesTolerance,
            ..e
        })
}

/// The settings of a simulation as given (a spec's `[simulation]`, the flags of
/// `drillsweep simulate`); `None` takes the default of [`SimOptions`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulationInput {
    /// End time (s).
    pub horizon: Option<f64>,
    /// Relative tolerance (-).
    pub rtol: Option<f64>,
    /// The integrator (`dop853`, `dopri5` or `expo`).
    pub method: Option<Method>,
    /// Trajectory sampling interval (s), for a run that records its trajectory.
    pub sample_dt: Option<f64>,
    /// The step budget (attempted steps, >= 1); a run that uses it up ends with the
    /// termination `max_steps`.
    pub max_steps: Option<i64>,
    /// Where the run stops (default: the horizon).
    pub until: Option<drillsweep_model::simulate::Until>,
    /// The analysis window, a fraction of the horizon (default 0.5).
    pub window: Option<f64>,
}

impl SimulationInput {
    /// The options, checked by `SimOptions::validate`.
    pub fn options(&self) -> Result<SimOptions, InvalidSetting> {
        let d = SimOptions::default();
        let max_steps = match self.max_steps {
            None => d.max_steps,
            Some(m) if m >= 0 => m as u64,
            Some(m) => {
                return Err(InvalidSetting::new(
                    Setting::MaxSteps,
                    m,
                    "must be a whole number >= 1",
                ))
            }
        };
        let o = SimOptions {
            horizon: self.horizon.unwrap_or(d.horizon),
            rtol: self.rtol.unwrap_or(d.rtol),
            method: self.method.unwrap_or(d.method),
            sample_dt: self.sample_dt,
            max_steps,
            until: self.until.unwrap_or(d.until),
            window: self.window.unwrap_or(d.window),
            ..d
        };
        o.validate()
            .map_err(|e| InvalidSetting::of_simulation(&e))?;
        Ok(o)
    }
}

/// An initial perturbation as given: offsets or an eigenvector amplitude.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PerturbationInput {
    /// Axial position offset (m).
    pub dx: Option<f64>,
    /// Axial speed offset (m/s).
    pub dv: Option<f64>,
    /// Bit speed offset (rad/s).
    pub dw: Option<f64>,
    /// Amplitude of the leading eigenvector, relative to the chip per blade c0 (-),
    /// nonzero; negative starts along `-Re(z)`.
    pub eigenvector: Option<f64>,
}

impl PerturbationInput {
    /// Whether nothing is given.
    pub fn is_empty(&self) -> bool {
        *self == PerturbationInput::default()
    }

    /// The perturbation, checked by `Perturbation::validate`: an eigenvector start, or
    /// the offsets (each 0 when absent), or `default` when nothing is given.
    pub fn resolve(&self, default: Perturbation) -> Result<Perturbation, InvalidSetting> {
        let any_offset = self.dx.is_some() || self.dv.is_some() || self.dw.is_some();
        let p = match (self.eigenvector, any_offset) {
            (Some(a), true) => {
                return Err(InvalidSetting::new(
                    Setting::Perturbation,
                    a,
                    "must give either `eigenvector` or dx/dv/dw, not both",
                ))
            }
            (Some(amplitude), false) => Perturbation::Eigenvector { amplitude },
            (None, true) => Perturbation::Offsets {
                dx: self.dx.unwrap_or(0.0),
                dv: self.dv.unwrap_or(0.0),
                dw: self.dw.unwrap_or(0.0),
            },
            (None, false) => default,
        };
        p.validate()
            .map_err(|e| InvalidSetting::of_simulation(&e))?;
        Ok(p)
    }
}
