//! Simulation of the switched drill-string system (MODEL.md sections 3, 5, 6): the
//! Galerkin state of [`crate::system`] integrated by [`crate::integrate::Integrator`], with
//! the phase switching at located events.
//!
//! # Events
//! Two switching functions are watched on every step, on the dense output:
//! - contact, `g_c = a1 + x` (m). While cutting, `g_c` falling through 0 is a
//!   [`EventKind::Bounce`] and the phase becomes [`Phase::Interrupted`]; while
//!   interrupted, `g_c` rising through 0 is a [`EventKind::Recontact`] and cutting
//!   resumes. The integrator sees the phase-oriented function `+g_c` (cutting) or
//!   `-g_c` (interrupted), so that the event is always a falling crossing; `a0` is
//!   continuous at both switches because `a0 = -x = a1` there, so the state is not
//!   changed at an event.
//! - bit speed, `g_s = Omega0 + w` (rad/s), falling through 0: [`EventKind::Stick`].
//!   The model cannot go past it, so the run ends there with [`SimTermination::Stick`].
//!
//! Both are affine in the state, so on every step they are polynomials of the dense
//! output, and [`crate::events`] finds their zeros exactly (certified root isolation on
//! the Bernstein form; no sampling): a dip below zero by more than the rounding bound
//! is an event however short it is, a touch within round-off is none. Inside a phase the
//! field is that phase's smooth field (the chip is `a1 + x`, unclipped, while cutting),
//! so the dense output of a step that holds an event has no kink, and event times follow
//! `rtol`. The 7th-order dense output of dop853 for `x`, `w`, `a1` comes from the
//! observables chain of [`Model::observables`] on every step (a few dot products of
//! length N); the full extension (three right-hand sides) only at events and samples.
//!
//! # Tolerances
//! The state mixes metres (`x`, `a1`, `b_k`, around `c0 ~ 1e-3 m`), m/s, radians
//! (`theta ~ phi_s ~ 1..5 rad`) and rad/s. The error test of component `i` is
//! `atol * scale_i + rtol * |u_i|` with the scales of [`state_scales`]: `c0` for `x`,
//! `a1` and every `b_k`; `V0 = c0 / tau0` for `v`; `c0 / a` (the twist that moves the
//! cutter by one chip at the bit radius) for `theta`; `V0 / a` for `w`. So `atol` is
//! dimensionless, a fraction of the chip per blade; by default it equals `rtol`.
//!
//! # Cost
//! [`Simulator`] is a per-thread workspace: after [`Simulator::new`], a run without a
//! trajectory allocates nothing (the event list is reused; its capacity only grows).
//! The right-hand side is [`Model::rhs`] itself, the same vector field as the steady
//! state, the Jacobian and the eigenvalues use; its cost is what makes it fast (see
//! there).

use crate::events::Affine;
use crate::integrate::{
    self, EventAction, Integrator, Method, Observables, Options, SolveRequest, StepView, System,
    Termination,
};
use crate::stability::{StabilityOptions, StabilityStatus, Workspace};
use crate::system::{Model, Phase, A1, THETA, V, W, X};
use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// Index of the contact switching function.
const EV_CONTACT: usize = 0;
/// Index of the bit-speed switching function.
const EV_STICK: usize = 1;

/// Largest number of trajectory samples a run may request (`horizon / sample_dt`).
pub const MAX_SAMPLES: f64 = 1e7;

/// The initial perturbation of the steady cutting state (MODEL.md section 6).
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
        /// Amplitude relative to the chip per blade `c0` (-), > 0.
        amplitude: f64,
    },
}

impl Perturbation {
    /// Speed offsets only: `dv` (m/s) and `dw` (rad/s), no position jump.
    pub fn speeds(dv: f64, dw: f64) -> Self {
        Perturbation::Offsets { dx: 0.0, dv, dw }
    }

    /// Checks that the perturbation is finite (and a positive amplitude for an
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
                if !(amplitude > 0.0) {
                    return Err(SimError::Perturbation {
                        field: "eigenvector",
                        value: amplitude,
                        rule: "must be > 0 (use dx = dv = dw = 0 for the unperturbed state)",
                    });
                }
                Ok(())
            }
        }
    }
}

/// Settings of one simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// End time of the run (s), > 0; the run starts at t = 0.
    pub horizon: f64,
    /// Relative tolerance of the integrator (-), in `[1e-14, 1e-2]`.
    pub rtol: f64,
    /// Absolute tolerance relative to the state scales of [`state_scales`] (-, a
    /// fraction of the chip per blade `c0`); `None` uses `rtol`.
    pub atol: Option<f64>,
    /// Trajectory sampling interval (s) from the dense output; used when a trajectory
    /// is requested, and required then.
    pub sample_dt: Option<f64>,
    /// Maximum number of attempted (accepted + rejected) steps, >= 1.
    pub max_steps: u64,
    /// Width of the final root bracket of an event (s), in `(0, 1e-6]`.
    pub event_tol: f64,
    /// Largest step as a fraction of the blade-passing delay `tau0` (-), in `(0, 1]`;
    /// `None` takes the method's default ([`default_h_max_tau0`]). Events do not need it
    /// (they are found exactly on every step); it bounds the step by the time scale of
    /// the regenerative delay. The stability limit of the surface modes is usually
    /// smaller; it is not at small N and high Omega0.
    pub h_max_tau0: Option<f64>,
    /// The Runge-Kutta pair: `dop853` (the default) or `dopri5`.
    pub method: Method,
    /// For `dop853`: the 7th-order continuous extension of the switching inputs from the
    /// observables chain on every step, the full one (three more right-hand sides) only
    /// at events and samples (the default, `true`); `false` builds the full extension on
    /// every step and takes the switching inputs from it. The two are the same
    /// polynomial up to rounding (for checks).
    pub lazy_dense: bool,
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
        }
    }
}

impl SimOptions {
    /// Checks every field; the error names the field, the value and the rule.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &'static str, value: f64, rule: &'static str| {
            Err(SimError::Option { field, value, rule })
        };
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return bad("horizon", self.horizon, "must be finite and > 0 (s)");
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
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be >= 1");
        }
        if !(self.event_tol.is_finite() && self.event_tol > 0.0 && self.event_tol <= 1e-6) {
            return bad("event_tol", self.event_tol, "must be in (0, 1e-6] (s)");
        }
        if let Some(f) = self.h_max_tau0 {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return bad("h_max_tau0", f, "must be in (0, 1]");
            }
        }
        Ok(())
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
        Method::Dop853 => 1.0,
    }
}

/// Why a simulation could not be set up. Numerical failures during the run are not
/// errors: they are [`Outcome::Failed`] with their [`SimTermination`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A field of [`SimOptions`] is out of range.
    #[error("simulation option `{field}` = {value} {rule}")]
    Option {
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// The perturbation is invalid.
    #[error("perturbation `{field}` = {value} {rule}")]
    Perturbation {
        /// `dx`, `dv`, `dw` or `eigenvector`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// The perturbed state has no positive bit speed (`Omega0 + w <= 0`): a stick at t = 0.
    #[error("perturbation `dw`: the initial bit speed Omega0 + w = {bit_speed} rad/s must be > 0")]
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
    /// The model's N differs from the simulator's.
    #[error("simulator built for N = {simulator} modes, model has N = {model}")]
    ModesMismatch {
        /// The simulator's N.
        simulator: usize,
        /// The model's N.
        model: usize,
    },
}

/// The kind of a located event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Contact lost: `g_c = a1 + x` fell through 0 while cutting.
    Bounce,
    /// Contact regained: `g_c` rose through 0 while interrupted.
    Recontact,
    /// Stick-slip onset: the bit speed `Omega0 + w` fell through 0. Ends the run.
    Stick,
}

impl EventKind {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Bounce => "bounce",
            EventKind::Recontact => "recontact",
            EventKind::Stick => "stick",
        }
    }
}

/// One located event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimEvent {
    /// What happened.
    pub kind: EventKind,
    /// When (s), within `event_tol` of the root, on its post-crossing side.
    pub t: f64,
}

/// Which came first within the horizon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A bit-bounce happened, and no stick before it.
    BounceFirst,
    /// The bit stuck before any bounce.
    StickFirst,
    /// Neither happened within the horizon.
    None,
    /// The run failed numerically before either happened (see the termination).
    Failed,
}

impl Outcome {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::BounceFirst => "bounce_first",
            Outcome::StickFirst => "stick_first",
            Outcome::None => "none",
            Outcome::Failed => "failed",
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SimTermination {
    /// The horizon was reached at `t` (s).
    ReachedHorizon {
        /// End time (s).
        t: f64,
    },
    /// The bit stuck at `t` (s); the model cannot continue past it.
    Stick {
        /// Stick time (s).
        t: f64,
    },
    /// The step `h` (s) needed at time `t` (s) fell below the integrator's minimum.
    StepTooSmall {
        /// Time of the last accepted state (s).
        t: f64,
        /// The rejected step (s).
        h: f64,
    },
    /// A NaN or infinity appeared after the last good state at `t` (s).
    NonFinite {
        /// Time of the last finite state (s).
        t: f64,
    },
    /// The step budget `max_steps` was used up at `t` (s).
    MaxSteps {
        /// Time reached (s).
        t: f64,
    },
}

impl SimTermination {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(&self) -> &'static str {
        match self {
            SimTermination::ReachedHorizon { .. } => "reached_horizon",
            SimTermination::Stick { .. } => "stick",
            SimTermination::StepTooSmall { .. } => "step_too_small",
            SimTermination::NonFinite { .. } => "non_finite",
            SimTermination::MaxSteps { .. } => "max_steps",
        }
    }

    /// The time the run ended (s).
    pub fn t(&self) -> f64 {
        match *self {
            SimTermination::ReachedHorizon { t }
            | SimTermination::Stick { t }
            | SimTermination::StepTooSmall { t, .. }
            | SimTermination::NonFinite { t }
            | SimTermination::MaxSteps { t } => t,
        }
    }

    /// True for the numerical failures (`step_too_small`, `non_finite`, `max_steps`).
    pub fn is_failure(&self) -> bool {
        !matches!(
            self,
            SimTermination::ReachedHorizon { .. } | SimTermination::Stick { .. }
        )
    }
}

/// Work counters of one run: the integrator's [`integrate::Stats`] (the name the
/// simulation's results and reports use).
pub type SimStats = integrate::Stats;

/// The summary of one run. The events themselves, in order, are in
/// [`Simulator::events`] until the next run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimResult {
    /// Which came first.
    pub outcome: Outcome,
    /// Time of the first bit-bounce (s), if any.
    pub first_bounce: Option<f64>,
    /// Time of the stick (s), if any.
    pub first_stick: Option<f64>,
    /// Why the run ended.
    pub termination: SimTermination,
    /// Work counters.
    pub stats: SimStats,
    /// Phase at the end of the run.
    pub final_phase: Phase,
}

/// A trajectory sampled at fixed times from the dense output.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// State dimension N + 4 of the samples.
    pub dim: usize,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// States, row-major: sample `k` is `state[k * dim .. (k + 1) * dim]` (SI units, in
    /// the order of [`state_names`]).
    pub state: Vec<f64>,
    /// The phase at each sample (the phase before an event at a sample that falls on it).
    pub phase: Vec<Phase>,
    /// Chip per blade `max(a1 + x, 0)` (m): the physical depth of cut, clipped at zero
    /// for reporting (the cutting field itself uses `a1 + x` unclipped; out of contact the
    /// chip is 0).
    pub chip: Vec<f64>,
    /// Bit speed `Omega0 + w` (rad/s).
    pub bit_speed: Vec<f64>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The state of sample `k` (SI units).
    pub fn sample(&self, k: usize) -> &[f64] {
        &self.state[k * self.dim..(k + 1) * self.dim]
    }

    fn reset(&mut self, dim: usize) {
        self.dim = dim;
        self.t.clear();
        self.state.clear();
        self.phase.clear();
        self.chip.clear();
        self.bit_speed.clear();
    }
}

/// The names of the state variables for `modes` Galerkin modes:
/// `x, v, theta, w, a1, b1 .. b{N-1}` (units: m, m/s, rad, rad/s, m, m...).
pub fn state_names(modes: usize) -> Vec<String> {
    let mut v: Vec<String> = ["x", "v", "theta", "w", "a1"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    v.extend((1..modes).map(|k| format!("b{k}")));
    v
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

/// The switched system as the integrator sees it.
struct Switched<'a, 'b> {
    model: &'a Model,
    omega0: f64,
    phase: &'a Cell<Phase>,
    events: &'a mut Vec<SimEvent>,
    on_step: Option<&'a mut (dyn FnMut(&StepView<'_>) + 'b)>,
    /// Whether the AVX2 copy of the right-hand side runs, decided once per run.
    wide: crate::integrate::Wide,
}

/// A callback that sees every accepted step of a run ([`Simulator::run_observed`]).
pub type StepObserver<'a> = &'a mut dyn FnMut(&StepView<'_>);

impl System for Switched<'_, '_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }

    #[inline(always)]
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.rhs_with(self.wide, self.phase.get(), y, dy);
    }

    fn n_events(&self) -> usize {
        2
    }

    /// `g_c = a1 + x` while cutting, `-g_c` while interrupted (phase-oriented: the event
    /// is always a fall through zero, and after a switch the new form is provably
    /// positive at the restart state); `g_s = Omega0 + w`. Evaluated as `(0 + a1) + x`,
    /// bit for bit [`Model::contact`].
    fn switching(&self, i: usize) -> Affine {
        if i == EV_CONTACT {
            let gc = Affine::new(0.0, &[(A1, 1.0), (X, 1.0)]);
            match self.phase.get() {
                Phase::Cutting => gc,
                Phase::Interrupted => gc.negated(),
            }
        } else {
            Affine::new(self.omega0, &[(W, 1.0)])
        }
    }

    fn event_direction(&self, _i: usize) -> i8 {
        -1
    }

    fn observables(&self) -> Option<Observables<'_>> {
        Some(self.model.observables(self.phase.get()))
    }

    #[inline(always)]
    fn observable_rhs(&self, _t: f64, o: &[f64], levels: usize, d: &mut [f64]) {
        self.model.observable_rhs(self.phase.get(), o, levels, d);
    }

    fn on_step(&mut self, step: &StepView<'_>) {
        if let Some(f) = self.on_step.as_mut() {
            f(step);
        }
    }

    fn on_event(&mut self, i: usize, _dir: i8, t: f64, _y: &mut [f64]) -> EventAction {
        if i == EV_STICK {
            self.events.push(SimEvent {
                kind: EventKind::Stick,
                t,
            });
            return EventAction::Stop;
        }
        let (kind, next) = match self.phase.get() {
            Phase::Cutting => (EventKind::Bounce, Phase::Interrupted),
            Phase::Interrupted => (EventKind::Recontact, Phase::Cutting),
        };
        self.events.push(SimEvent { kind, t });
        self.phase.set(next);
        EventAction::Continue
    }
}

/// A reusable simulation workspace for one N (one per thread). After the first run,
/// runs without a trajectory allocate nothing.
pub struct Simulator {
    modes: usize,
    integrator: Integrator,
    y: Vec<f64>,
    scale: Vec<f64>,
    raw_events: Vec<integrate::Event>,
    events: Vec<SimEvent>,
    stability: Option<Box<Workspace>>,
    ev_re: Vec<f64>,
    ev_im: Vec<f64>,
    phase: Phase,
}

impl std::fmt::Debug for Simulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulator")
            .field("modes", &self.modes)
            .field("events", &self.events)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl Simulator {
    /// A workspace for `modes` Galerkin modes (state dimension `modes + 4`).
    ///
    /// # Panics
    /// If `modes == 0` (validate it first with [`crate::params::validate_modes`]).
    pub fn new(modes: usize) -> Self {
        assert!(modes >= 1, "Simulator needs at least one mode");
        let dim = modes + 4;
        Simulator {
            modes,
            integrator: Integrator::new(dim, 2),
            y: vec![0.0; dim],
            scale: vec![1.0; dim],
            raw_events: Vec::with_capacity(64),
            events: Vec::with_capacity(64),
            stability: None,
            ev_re: vec![0.0; dim],
            ev_im: vec![0.0; dim],
            phase: Phase::Cutting,
        }
    }

    /// Number of Galerkin modes N.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// The events of the last run, in order.
    pub fn events(&self) -> &[SimEvent] {
        &self.events
    }

    /// The state at the end of the last run (SI units, [`state_names`] order); for a
    /// non-finite failure, the last finite state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The initial state of a run from the steady state of `model` with perturbation
    /// `pert`, written into `u` (length N + 4).
    pub fn initial_state(
        &mut self,
        model: &Model,
        pert: &Perturbation,
        u: &mut [f64],
    ) -> Result<(), SimError> {
        self.check_modes(model)?;
        pert.validate()?;
        model.steady_state_into(u);
        match *pert {
            Perturbation::Offsets { dx, dv, dw } => {
                u[X] += dx;
                u[V] += dv;
                u[W] += dw;
            }
            Perturbation::Eigenvector { amplitude } => {
                let ws = self
                    .stability
                    .get_or_insert_with(|| Box::new(Workspace::new(model.modes())));
                let s = ws.analyze(model, &StabilityOptions::default());
                let root = match (s.status, s.rightmost) {
                    (StabilityStatus::Converged, Some(r)) => r,
                    (status, _) => {
                        return Err(SimError::NoLeadingEigenvector {
                            status: status.as_str(),
                        })
                    }
                };
                if !ws.eigenvector(&root, &mut self.ev_re, &mut self.ev_im) {
                    return Err(SimError::NoLeadingEigenvector {
                        status: "no_verified_root",
                    });
                }
                let a = model.params.a;
                // Fix the phase: rotate so that the larger of x and a*theta is real > 0.
                let zx = (self.ev_re[X], self.ev_im[X]);
                let zt = (a * self.ev_re[THETA], a * self.ev_im[THETA]);
                let mag = |z: (f64, f64)| z.0.hypot(z.1);
                let z = if mag(zx) >= mag(zt) { zx } else { zt };
                let m = mag(z);
                if !(m > 0.0 && m.is_finite()) {
                    return Err(SimError::NoLeadingEigenvector {
                        status: "no_verified_root",
                    });
                }
                let (cr, ci) = (z.0 / m, -z.1 / m); // conj(z) / |z|
                let s = amplitude * model.derived.c0 / m;
                for i in 0..u.len() {
                    // Re((re + i im) * (cr + i ci)) = re cr - im ci.
                    u[i] += s * (self.ev_re[i] * cr - self.ev_im[i] * ci);
                }
            }
        }
        let bit_speed = model.bit_speed(u);
        if !(bit_speed > 0.0) {
            return Err(SimError::NoInitialRotation { bit_speed });
        }
        Ok(())
    }

    fn check_modes(&self, model: &Model) -> Result<(), SimError> {
        if model.modes() != self.modes {
            return Err(SimError::ModesMismatch {
                simulator: self.modes,
                model: model.modes(),
            });
        }
        Ok(())
    }

    /// Runs `model` from its steady state plus `pert` up to `opts.horizon`. With
    /// `trajectory`, samples every `opts.sample_dt` (required then) from the dense output
    /// into it (cleared first). Setup problems are errors; numerical failures are a
    /// [`Outcome::Failed`] result.
    pub fn run(
        &mut self,
        model: &Model,
        pert: &Perturbation,
        opts: &SimOptions,
        trajectory: Option<&mut Trajectory>,
    ) -> Result<SimResult, SimError> {
        opts.validate()?;
        if trajectory.is_some() && opts.sample_dt.is_none() {
            return Err(SimError::Option {
                field: "sample_dt",
                value: f64::NAN,
                rule: "must be set when a trajectory is requested",
            });
        }
        let mut y = std::mem::take(&mut self.y);
        let init = self.initial_state(model, pert, &mut y);
        self.y = y;
        init?;
        Ok(self.integrate(model, opts, trajectory, None))
    }

    /// As [`Simulator::run`] without a trajectory, calling `on_step` after every accepted
    /// step with its dense output, forms and sides (for checks of the event location
    /// against the dense output itself).
    pub fn run_observed(
        &mut self,
        model: &Model,
        pert: &Perturbation,
        opts: &SimOptions,
        on_step: StepObserver<'_>,
    ) -> Result<SimResult, SimError> {
        opts.validate()?;
        let mut y = std::mem::take(&mut self.y);
        let init = self.initial_state(model, pert, &mut y);
        self.y = y;
        init?;
        Ok(self.integrate(model, opts, None, Some(on_step)))
    }

    /// Runs from the given initial state `u0` (length N + 4, SI units) instead of a
    /// perturbation of the steady state; the phase starts as cutting if `a1 + x > 0`,
    /// else interrupted. Used for checks against independent solutions.
    pub fn run_from(
        &mut self,
        model: &Model,
        u0: &[f64],
        opts: &SimOptions,
        trajectory: Option<&mut Trajectory>,
    ) -> Result<SimResult, SimError> {
        opts.validate()?;
        self.check_modes(model)?;
        if u0.len() != self.y.len() {
            return Err(SimError::ModesMismatch {
                simulator: self.modes,
                model: u0.len().saturating_sub(4),
            });
        }
        if trajectory.is_some() && opts.sample_dt.is_none() {
            return Err(SimError::Option {
                field: "sample_dt",
                value: f64::NAN,
                rule: "must be set when a trajectory is requested",
            });
        }
        let bit_speed = model.bit_speed(u0);
        if !(bit_speed > 0.0) && bit_speed.is_finite() {
            return Err(SimError::NoInitialRotation { bit_speed });
        }
        self.y.copy_from_slice(u0);
        Ok(self.integrate(model, opts, trajectory, None))
    }

    fn integrate(
        &mut self,
        model: &Model,
        opts: &SimOptions,
        trajectory: Option<&mut Trajectory>,
        on_step: Option<StepObserver<'_>>,
    ) -> SimResult {
        state_scales(model, &mut self.scale);
        self.integrator.set_atol_scale(Some(&self.scale));
        self.events.clear();
        let phase = Cell::new(if Model::contact(&self.y) > 0.0 {
            Phase::Cutting
        } else {
            Phase::Interrupted
        });
        let io = Options {
            rtol: opts.rtol,
            atol: opts.atol_or_default(),
            h_max: opts
                .h_max_tau0
                .unwrap_or_else(|| default_h_max_tau0(opts.method))
                * model.derived.tau0,
            max_steps: opts.max_steps,
            event_tol: opts.event_tol,
            method: opts.method,
            lazy_dense: opts.lazy_dense,
            ..Options::default()
        };
        let mut sys = Switched {
            model,
            omega0: model.params.omega0,
            phase: &phase,
            events: &mut self.events,
            on_step,
            wide: crate::integrate::Wide::now(),
        };
        let omega0 = model.params.omega0;
        let outcome = match trajectory {
            Some(tr) => {
                tr.reset(self.y.len());
                let mut obs = |t: f64, y: &[f64]| {
                    tr.t.push(t);
                    tr.state.extend_from_slice(y);
                    tr.phase.push(phase.get());
                    tr.chip.push(Model::contact(y).max(0.0));
                    tr.bit_speed.push(omega0 + y[W]);
                };
                let req = SolveRequest {
                    t0: 0.0,
                    y: &mut self.y,
                    t_end: opts.horizon,
                    opts: &io,
                    events: &mut self.raw_events,
                    sample_dt: opts.sample_dt,
                    observer: &mut obs,
                };
                self.integrator.solve(&mut sys, req)
            }
            None => {
                let req = SolveRequest {
                    t0: 0.0,
                    y: &mut self.y,
                    t_end: opts.horizon,
                    opts: &io,
                    events: &mut self.raw_events,
                    sample_dt: None,
                    observer: &mut |_, _| {},
                };
                self.integrator.solve(&mut sys, req)
            }
        };
        self.phase = phase.get();
        let termination = match outcome.termination {
            Termination::ReachedEnd => SimTermination::ReachedHorizon { t: outcome.t },
            Termination::Stopped => SimTermination::Stick { t: outcome.t },
            Termination::StepTooSmall { t, h } => SimTermination::StepTooSmall { t, h },
            Termination::NonFinite { t } => SimTermination::NonFinite { t },
            Termination::MaxSteps { t } => SimTermination::MaxSteps { t },
        };
        let first = |k: EventKind| self.events.iter().find(|e| e.kind == k).map(|e| e.t);
        let first_bounce = first(EventKind::Bounce);
        let first_stick = first(EventKind::Stick);
        let outcome_kind = match (first_bounce, first_stick) {
            (Some(b), Some(s)) if s < b => Outcome::StickFirst,
            (Some(_), _) => Outcome::BounceFirst,
            (None, Some(_)) => Outcome::StickFirst,
            (None, None) if termination.is_failure() => Outcome::Failed,
            (None, None) => Outcome::None,
        };
        SimResult {
            outcome: outcome_kind,
            first_bounce,
            first_stick,
            termination,
            stats: outcome.stats,
            final_phase: self.phase,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_validation_names_field_value_rule() {
        let bad = SimOptions {
            rtol: 0.0,
            ..SimOptions::default()
        };
        let e = bad.validate().unwrap_err();
        assert!(e.to_string().contains("`rtol` = 0"), "{e}");
        let bad = SimOptions {
            horizon: f64::INFINITY,
            ..SimOptions::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(SimError::Option {
                field: "horizon",
                ..
            })
        ));
        let bad = SimOptions {
            sample_dt: Some(1e-9),
            ..SimOptions::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(SimError::Option {
                field: "sample_dt",
                ..
            })
        ));
        let bad = SimOptions {
            max_steps: 0,
            ..SimOptions::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(SimError::Option {
                field: "max_steps",
                ..
            })
        ));
        assert!(SimOptions::default().validate().is_ok());
        let e = Perturbation::Offsets {
            dx: 0.0,
            dv: f64::NAN,
            dw: 0.0,
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`dv` = NaN"), "{e}");
        for amplitude in [0.0, -1e-4] {
            let e = Perturbation::Eigenvector { amplitude }
                .validate()
                .unwrap_err();
            assert!(e.to_string().contains("must be > 0"), "{e}");
        }
        let loose = SimOptions {
            rtol: 0.05,
            ..SimOptions::default()
        };
        assert!(matches!(
            loose.validate(),
            Err(SimError::Option { field: "rtol", .. })
        ));
    }

    #[test]
    fn names_and_labels() {
        assert_eq!(
            state_names(3),
            vec!["x", "v", "theta", "w", "a1", "b1", "b2"]
        );
        assert_eq!(
            serde_json::to_string(&Outcome::BounceFirst).unwrap(),
            "\"bounce_first\""
        );
        assert_eq!(
            serde_json::to_string(&Outcome::StickFirst).unwrap(),
            "\"stick_first\""
        );
        assert_eq!(serde_json::to_string(&Outcome::None).unwrap(), "\"none\"");
        assert_eq!(
            serde_json::to_string(&Outcome::Failed).unwrap(),
            "\"failed\""
        );
        assert_eq!(
            serde_json::to_string(&EventKind::Recontact).unwrap(),
            "\"recontact\""
        );
        for (o, s) in [
            (Outcome::BounceFirst, "bounce_first"),
            (Outcome::StickFirst, "stick_first"),
            (Outcome::None, "none"),
            (Outcome::Failed, "failed"),
        ] {
            assert_eq!(o.as_str(), s);
        }
    }
}
