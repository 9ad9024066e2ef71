//! The settings of a simulation: [`SimOptions`], the initial [`Perturbation`], the
//! tolerance scales of the state, and the setup errors ([`SimError`]).

#[cfg(doc)]
use super::{Outcome, SimTermination};
use crate::integrate::{Method, Options};
use crate::system::{Model, THETA, V, W};
use serde::{Deserialize, Serialize};

/// Largest number of trajectory samples a run may request (`horizon / sample_dt`).
pub const MAX_SAMPLES: f64 = 1e7;

/// The initial perturbation of the steady cutting state (docs/model.md section 6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Perturbation {
    /// State offsets added to the steady state.
    Offsets {
        /// Axial position offset `dx` (m, positive downward).
        dx: f64,
        /// Axial speed offset `dv` (m/s).
        dv: f64,
        /// Bit speed offset `dw` (rad/s); must keep `Omega0 + dw > 0`.
        dw: f64,
    },
    /// The real part of the leading eigenvector (the rightmost verified root of the
    /// stability analysis), with its phase fixed so that the larger of its `x` and
    /// `a theta` components is real and positive, and scaled so that
    /// `max(|dx|, a |dtheta|) = amplitude * c0`.
    Eigenvector {
        /// Amplitude relative to the chip per blade `c0` (-), nonzero; a negative one
        /// starts on the other side of the steady state, along `-Re(z)`.
        amplitude: f64,
    },
}

impl Perturbation {
    /// Speed offsets only: `dv` (m/s) and `dw` (rad/s), no position jump.
    pub fn speeds(dv: f64, dw: f64) -> Self {
        Perturbation::Offsets { dx: 0.0, dv, dw }
    }

    /// Checks that the perturbation is finite (and a nonzero amplitude for an
    /// eigenvector); the error names the field, the value and the rule.
    pub fn validate(&self) -> Result<(), SimError> {
        let check = |field: &'static str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(SimError::Perturbation {
                    field,
                    value: v,
                    rule: "must be finite",
                })
            }
        };
        match *self {
            Perturbation::Offsets { dx, dv, dw } => {
                check("dx", dx)?;
                check("dv", dv)?;
                check("dw", dw)
            }
            Perturbation::Eigenvector { amplitude } => {
                check("eigenvector", amplitude)?;
                if amplitude == 0.0 {
                    return Err(SimError::Perturbation {
                        field: "eigenvector",
                        value: amplitude,
                        rule: "must be nonzero (use dx = dv = dw = 0 for the unperturbed state)",
                    });
                }
                Ok(())
            }
        }
    }
}

/// Settings of one simulation.
/// Where a run stops (docs/model.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Until {
    /// At the first stick, as the paper's model must: the first-event study (outcome,
    /// first bounce, first stick), bit for bit as before the stick phase existed.
    FirstStick,
    /// On through stick and slip to the horizon (or to a reverse rotation), with the
    /// long-run statistics of the analysis window.
    #[default]
    Horizon,
}

impl std::str::FromStr for Until {
    type Err = String;

    /// Parses `first_stick` or `horizon`; the error states the rule.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "first_stick" => Ok(Until::FirstStick),
            "horizon" => Ok(Until::Horizon),
            _ => Err("use \"horizon\" (on through stick-slip, the default) or \"first_stick\" (stop at the first stick)".to_string()),
        }
    }
}

impl Until {
    /// The name in specs, flags and files.
    pub fn as_str(self) -> &'static str {
        match self {
            Until::FirstStick => "first_stick",
            Until::Horizon => "horizon",
        }
    }
}

/// Shortest run accepted (s): far below any mechanical period of the model (30 ms at
/// the defaults), so a shorter one is a mistake.
pub const MIN_HORIZON: f64 = 1e-6;
/// Longest run accepted (s): events are located to 1e-10 s or better (docs/model.md
/// section 5), and a time `t` is itself resolved to its round-off, 1.5e-11 s at 1e5 s.
pub const MAX_HORIZON: f64 = 1e5;
/// Largest step budget of a run: 1e9 steps are about an hour of one core at N = 64.
pub const MAX_STEPS: u64 = 1_000_000_000;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// End time of the run (s), in [[`MIN_HORIZON`], [`MAX_HORIZON`]]; the run starts at
    /// t = 0.
    pub horizon: f64,
    /// Relative tolerance of the integrator (-), in `[1e-14, 1e-2]`.
    pub rtol: f64,
    /// Absolute tolerance relative to the state scales of [`state_scales`] (-, a
    /// fraction of the chip per blade `c0`); `None` uses `rtol`.
    pub atol: Option<f64>,
    /// Trajectory sampling interval (s) from the dense output; used when a trajectory
    /// is requested, and required then.
    pub sample_dt: Option<f64>,
    /// Maximum number of attempted (accepted + rejected) steps, in 1..=[`MAX_STEPS`].
    pub max_steps: u64,
    /// Width of the final root bracket of an event (s), in `(0, 1e-6]`.
    pub event_tol: f64,
    /// Largest step as a fraction of the blade-passing delay `tau0` (-), in `(0, 1]`;
    /// `None` takes the method's default ([`default_h_max_tau0`]). Events do not need it
    /// (they are found exactly on every step); it bounds the step by the time scale of
    /// the regenerative delay. The stability limit of the surface modes is usually
    /// smaller; it is not at small N and high Omega0.
    pub h_max_tau0: Option<f64>,
    /// The integrator: `dop853` (the default), `dopri5` or `expo` (the exponential
    /// method of [`crate::expo`], see [`crate::simulate`]).
    pub method: Method,
    /// For `dop853`: the 7th-order continuous extension of the switching inputs from the
    /// observables chain on every step, the full one (three more right-hand sides) only
    /// at events and samples (the default, `true`); `false` builds the full extension on
    /// every step and takes the switching inputs from it. The two are the same
    /// polynomial up to rounding (for checks).
    pub lazy_dense: bool,
    /// Where the run stops: at the first stick, or at the horizon (the default).
    pub until: Until,
    /// The analysis window of the long-run statistics, as a fraction of the horizon
    /// (-, in (0, 1]): the window is the last `window * horizon` seconds.
    pub window: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            horizon: 100.0,
            rtol: 1e-8,
            atol: None,
            sample_dt: None,
            max_steps: 10_000_000,
            event_tol: 1e-12,
            h_max_tau0: None,
            method: Method::default(),
            lazy_dense: true,
            until: Until::Horizon,
            window: 0.5,
        }
    }
}

impl SimOptions {
    /// The integrator's settings for a run of `model` (the step cap in s from
    /// `h_max_tau0` and the model's `tau0`).
    pub(super) fn integrator_options(&self, model: &Model) -> Options {
        Options {
            rtol: self.rtol,
            atol: self.atol_or_default(),
            h_max: self
                .h_max_tau0
                .unwrap_or_else(|| default_h_max_tau0(self.method))
                * model.derived.tau0,
            max_steps: self.max_steps,
            event_tol: self.event_tol,
            pair: self.method.pair(),
            lazy_dense: self.lazy_dense,
            ..Options::default()
        }
    }

    /// Checks every field; the error names the field, the value and the rule.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &'static str, value: f64, rule: &'static str| {
            Err(SimError::Option { field, value, rule })
        };
        if !(self.horizon.is_finite() && (MIN_HORIZON..=MAX_HORIZON).contains(&self.horizon)) {
            return bad(
                "horizon",
                self.horizon,
                "must be in [1e-6, 1e5] (s): events are located to 1e-10 s, which the time \
                 t itself resolves only below 1e5 s (its round-off there is 1.5e-11 s)",
            );
        }
        if !(self.rtol.is_finite() && (1e-14..=1e-2).contains(&self.rtol)) {
            return bad("rtol", self.rtol, "must be in [1e-14, 1e-2]");
        }
        if let Some(a) = self.atol {
            if !(a.is_finite() && a > 0.0 && a <= 0.1) {
                return bad(
                    "atol",
                    a,
                    "must be in (0, 0.1] (relative to the state scales)",
                );
            }
        }
        if let Some(dt) = self.sample_dt {
            if !(dt.is_finite() && dt > 0.0) {
                return bad("sample_dt", dt, "must be finite and > 0 (s)");
            }
            if self.horizon / dt > MAX_SAMPLES {
                return bad(
                    "sample_dt",
                    dt,
                    "gives more than 1e7 samples over the horizon",
                );
            }
        }
        if self.max_steps == 0 || self.max_steps > MAX_STEPS {
            return bad(
                "max_steps",
                self.max_steps as f64,
                "must be in 1..=1e9 (1e9 steps are about an hour of one core at N = 64)",
            );
        }
        if !(self.event_tol.is_finite() && self.event_tol > 0.0 && self.event_tol <= 1e-6) {
            return bad("event_tol", self.event_tol, "must be in (0, 1e-6] (s)");
        }
        if let Some(f) = self.h_max_tau0 {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return bad("h_max_tau0", f, "must be in (0, 1]");
            }
        }
        if !(self.window.is_finite() && self.window > 0.0 && self.window <= 1.0) {
            return bad(
                "window",
                self.window,
                "must be in (0, 1] (a fraction of the horizon)",
            );
        }
        Ok(())
    }

    /// The start of the analysis window (s): `(1 - window) * horizon`.
    pub fn window_start(&self) -> f64 {
        (1.0 - self.window) * self.horizon
    }

    /// The absolute tolerance actually used (-).
    pub fn atol_or_default(&self) -> f64 {
        self.atol.unwrap_or(self.rtol)
    }
}

/// The default step cap of [`SimOptions::h_max_tau0`] (-): `tau0 / 4` for dopri5 and
/// `tau0` for dop853 (dop853's longer stability reach pays off at small N too).
pub fn default_h_max_tau0(method: Method) -> f64 {
    match method {
        Method::Dopri5 => 0.25,
        Method::Dop853 | Method::Expo => 1.0,
    }
}

/// Why a simulation could not be set up. Numerical failures during the run are not
/// errors: they are [`Outcome::Failed`] with their [`SimTermination`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The exponential method's modal basis could not be built.
    #[error("method `expo`: {0}")]
    Expo(crate::expo::ExpoError),
    /// A field of [`SimOptions`] is out of range.
    #[error("simulation option `{field}` = {} {rule}", crate::params::Num(*value))]
    Option {
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// The perturbation is invalid.
    #[error("perturbation `{field}` = {} {rule}", crate::params::Num(*value))]
    Perturbation {
        /// `dx`, `dv`, `dw` or `eigenvector`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// The perturbed state has no positive bit speed (`Omega0 + w <= 0`): a stick at t = 0.
    #[error("the perturbed initial bit speed Omega0 + w = {} rad/s must be > 0 (the kick would start the run stuck)", crate::params::Num(*bit_speed))]
    NoInitialRotation {
        /// Initial bit speed (rad/s).
        bit_speed: f64,
    },
    /// An eigenvector perturbation needs a verified rightmost root, and there is none.
    #[error("no leading eigenvector: the stability analysis ended with `{status}`")]
    NoLeadingEigenvector {
        /// The stability status (`eigen_no_convergence` or `no_verified_root`).
        status: &'static str,
    },
    /// A run from a given state in a phase that does not hold there.
    #[error("the state does not belong to the {phase} phase (contact a1 + x = {} m, bit speed {} rad/s)", crate::params::Num(*contact), crate::params::Num(*bit_speed))]
    PhaseMismatch {
        /// The phase asked for.
        phase: &'static str,
        /// `a1 + x` of the state (m).
        contact: f64,
        /// `Omega0 + w` of the state (rad/s).
        bit_speed: f64,
    },
    /// The model's N differs from the simulator's.
    #[error("simulator built for N = {simulator} modes, model has N = {model}")]
    ModesMismatch {
        /// The simulator's N.
        simulator: usize,
        /// The model's N.
        model: usize,
    },
}

/// The per-component scales of the absolute tolerance (units of each component):
/// `c0` (m) for `x`, `a1`, `b_k`; `V0 = c0 / tau0` (m/s) for `v`; `c0 / a` (rad) for
/// `theta`; `V0 / a` (rad/s) for `w`. Writes `model.dim()` values.
pub fn state_scales(model: &Model, out: &mut [f64]) {
    let d = &model.derived;
    let a = model.params.a;
    let c0 = d.c0;
    let vs = c0 / d.tau0;
    out.fill(c0);
    out[V] = vs;
    out[THETA] = c0 / a;
    out[W] = vs / a;
}
