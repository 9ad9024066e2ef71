//! Simulation of the switched drill-string system (docs/model.md sections 3, 5, 6, 7):
//! the Galerkin state of [`crate::system`] integrated by [`crate::integrate::Integrator`]
//! (or, with [`crate::integrate::Method::Expo`], by the exponential method of
//! [`crate::expo`] while the bit turns), with the phase switching at located events.
//!
//! # Events
//! Three switching functions are watched on every step, on the dense output; which of
//! them is live, and the phase after each, is the automaton of [`Phase`]:
//! - contact, `g_c = a1 + x` (m). While cutting, `g_c` falling through 0 is a
//!   [`EventKind::Bounce`] and the phase becomes [`Phase::Interrupted`]; while
//!   interrupted, `g_c` rising through 0 is a [`EventKind::Recontact`] and cutting
//!   resumes; while stuck, `g_c` falling through 0 is a [`EventKind::LiftOff`]. The
//!   integrator sees the phase-oriented function `+g_c` (cutting, stuck) or `-g_c`
//!   (interrupted), so that the event is always a falling crossing; `a0` is continuous
//!   at these switches because `a0 = -x = a1` there, so the state is not changed at an
//!   event.
//! - bit speed, `g_s = Omega0 + w` (rad/s), falling through 0 while cutting:
//!   [`EventKind::Stick`], and the stick phase begins (`w = -Omega0` held). With
//!   [`Until::FirstStick`] the run ends there instead ([`SimTermination::Stick`]). While
//!   interrupted, the bit speed falling through 0 is a reverse rotation, which ends the
//!   run ([`SimTermination::ReverseRotation`]).
//! - slip, while stuck: the string torque `-K_t theta` rising through the bit's torque
//!   capacity is an [`EventKind::Slip`], and cutting resumes from zero bit speed.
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

mod hybrid;
mod longrun;
mod options;
mod result;
mod switched;

pub use longrun::{LongRun, Regime, SPEED_PROBES};
pub use options::{
    default_h_max_tau0, state_scales, Perturbation, SimError, SimOptions, Until, MAX_HORIZON,
    MAX_SAMPLES, MAX_STEPS, MIN_HORIZON,
};
pub use result::{
    state_names, EventKind, Outcome, SampleSink, SimEvent, SimResult, SimStats, SimTermination,
    Trajectory,
};
pub use switched::StepObserver;

use crate::integrate::{self, Integrator, SolveRequest};
use crate::stability::{StabilityOptions, StabilityStatus, Workspace};
use crate::system::{Model, Phase, THETA, V, W, X};
use std::cell::Cell;
use switched::Switched;

/// A reusable simulation workspace for one N (one per thread). After the first run,
/// runs without a trajectory allocate nothing.
///
/// # Example
/// The tests' reference run: W0 = 30 kN, Omega0 = 4 rad/s (an unstable steady state),
/// N = 16, the steady state with the axial speed raised by 0.01 m/s. The bit bounces
/// first, at 0.858143 s (to the digits of the reference), then re-contacts, and the
/// first-event run ends on the stick.
/// ```
/// use drillsweep_model::simulate::{
///     EventKind, Outcome, Perturbation, SimOptions, SimTermination, Simulator, Until,
/// };
/// use drillsweep_model::{Model, Params};
///
/// let params = Params { w0: 30e3, omega0: 4.0, ..Params::default() };
/// let model = Model::with_modes(params, 16)?;
/// let mut sim = Simulator::new(16);
/// let opts = SimOptions { horizon: 5.0, until: Until::FirstStick, ..SimOptions::default() };
/// let r = sim.run(&model, &Perturbation::speeds(0.01, 0.0), &opts, None)?;
/// assert_eq!(r.outcome, Outcome::BounceFirst);
/// let bounce = r.first_bounce.unwrap();
/// assert!((bounce - 0.858143).abs() < 1e-5, "first bounce at {bounce} s");
/// let kinds: Vec<EventKind> = sim.events().iter().map(|e| e.kind).collect();
/// assert_eq!(kinds, [EventKind::Bounce, EventKind::Recontact, EventKind::Stick]);
/// assert!(matches!(r.termination, SimTermination::Stick { .. }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
    scratch: Vec<f64>,
    /// The exponential method's workspace and its time-clock integrator (one more
    /// switching function), made at the first run with [`Method::Expo`].
    expo: Option<Box<hybrid::ExpoParts>>,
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
            integrator: Integrator::new(dim, switched::N_EVENTS),
            scratch: vec![0.0; dim],
            y: vec![0.0; dim],
            scale: vec![1.0; dim],
            raw_events: Vec::with_capacity(64),
            events: Vec::with_capacity(64),
            stability: None,
            ev_re: vec![0.0; dim],
            ev_im: vec![0.0; dim],
            phase: Phase::Cutting,
            expo: None,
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
        let out = match trajectory {
            Some(t) => Output::Samples(t),
            None => Output::Nothing,
        };
        self.execute(model, Start::Perturbed(pert), opts, out)
    }

    /// As [`Simulator::run`], handing each sample to `sink` as it is made instead of
    /// collecting a [`Trajectory`] (`opts.sample_dt` required): the same samples, the
    /// same result, with memory that does not grow with the length of the run.
    pub fn run_sampled(
        &mut self,
        model: &Model,
        pert: &Perturbation,
        opts: &SimOptions,
        sink: &mut dyn SampleSink,
    ) -> Result<SimResult, SimError> {
        self.execute(model, Start::Perturbed(pert), opts, Output::Samples(sink))
    }

    /// As [`Simulator::run`] without a trajectory, calling `on_step` after every accepted
    /// step with its dense output, forms and sides (for checks of the event location
    /// against the dense output itself). Runge-Kutta methods only.
    pub fn run_observed(
        &mut self,
        model: &Model,
        pert: &Perturbation,
        opts: &SimOptions,
        on_step: StepObserver<'_>,
    ) -> Result<SimResult, SimError> {
        self.execute(model, Start::Perturbed(pert), opts, Output::Steps(on_step))
    }

    /// Runs from the given initial state `u0` (length N + 4, SI units) in `phase`
    /// instead of a perturbation of the steady state (to continue a run from a stored
    /// state, and for checks against independent solutions). The phase must hold at
    /// `u0`: cutting and stick need `a1 + x > 0`, interrupted `a1 + x <= 0`; stick needs
    /// the bit at rest (`w = -Omega0` exactly), the others a positive bit speed.
    pub fn run_from(
        &mut self,
        model: &Model,
        u0: &[f64],
        phase: Phase,
        opts: &SimOptions,
        trajectory: Option<&mut Trajectory>,
    ) -> Result<SimResult, SimError> {
        let out = match trajectory {
            Some(t) => Output::Samples(t),
            None => Output::Nothing,
        };
        self.execute(model, Start::From(u0, phase), opts, out)
    }

    /// The one set-up of every run: the options, the method's parts, the output, the
    /// initial state and its phase, each checked before any step; then the run.
    fn execute(
        &mut self,
        model: &Model,
        start: Start<'_>,
        opts: &SimOptions,
        out: Output<'_, '_>,
    ) -> Result<SimResult, SimError> {
        opts.validate()?;
        if let Output::Steps(_) = out {
            if opts.method == crate::integrate::Method::Expo {
                return Err(SimError::Option {
                    field: "method",
                    value: f64::NAN,
                    rule: "must be a Runge-Kutta pair (dop853 or dopri5) for observed steps",
                });
            }
        } else {
            self.prepare_expo(model, opts)?;
        }
        if let (Output::Samples(_), None) = (&out, opts.sample_dt) {
            return Err(SimError::Option {
                field: "sample_dt",
                value: f64::NAN,
                rule: "must be set when a trajectory is requested",
            });
        }
        let phase = match start {
            Start::Perturbed(pert) => {
                let mut y = std::mem::take(&mut self.y);
                let init = self.initial_state(model, pert, &mut y);
                self.y = y;
                init?;
                if Model::contact(&self.y) > 0.0 {
                    Phase::Cutting
                } else {
                    Phase::Interrupted
                }
            }
            Start::From(u0, phase) => {
                self.check_start(model, u0, phase)?;
                self.y.copy_from_slice(u0);
                phase
            }
        };
        Ok(match out {
            Output::Nothing => self.run_in(model, opts, None, None, phase),
            Output::Samples(sink) => self.run_in(model, opts, Some(sink), None, phase),
            Output::Steps(on_step) => self.run_in(model, opts, None, Some(on_step), phase),
        })
    }

    /// Checks a given initial state: its length, and that `phase` holds at it.
    fn check_start(&self, model: &Model, u0: &[f64], phase: Phase) -> Result<(), SimError> {
        self.check_modes(model)?;
        if u0.len() != self.y.len() {
            return Err(SimError::ModesMismatch {
                simulator: self.modes,
                model: u0.len().saturating_sub(4),
            });
        }
        let bit_speed = model.bit_speed(u0);
        let contact = Model::contact(u0) > 0.0;
        let holds = match phase {
            Phase::Cutting => contact && bit_speed > 0.0,
            Phase::Interrupted => !contact && bit_speed > 0.0,
            Phase::Stick => contact && bit_speed == 0.0,
        };
        if !holds {
            return Err(SimError::PhaseMismatch {
                phase: phase.as_str(),
                contact: Model::contact(u0),
                bit_speed,
            });
        }
        Ok(())
    }

    fn run_in(
        &mut self,
        model: &Model,
        opts: &SimOptions,
        trajectory: Option<&mut dyn SampleSink>,
        on_step: Option<StepObserver<'_>>,
        start: Phase,
    ) -> SimResult {
        if opts.method == crate::integrate::Method::Expo {
            return self.run_hybrid(model, opts, trajectory, start);
        }
        state_scales(model, &mut self.scale);
        self.integrator.set_atol_scale(Some(&self.scale));
        self.events.clear();
        let phase = Cell::new(start);
        let io = opts.integrator_options(model);
        let window = (opts.until == Until::Horizon)
            .then(|| longrun::Window::new(opts.window_start(), opts.horizon, model.params.omega0));
        let mut sys = Switched {
            model,
            omega0: model.params.omega0,
            phase: &phase,
            events: &mut self.events,
            on_step,
            wide: crate::integrate::Wide::now(),
            until: opts.until,
            window,
            scratch: &mut self.scratch,
            reversed: false,
            batch: (f64::NAN, phase.get()),
            clock_back: None,
            handed_back: false,
        };
        let omega0 = model.params.omega0;
        let outcome = match trajectory {
            Some(tr) => {
                tr.start(self.y.len());
                let mut obs = |t: f64, y: &[f64]| {
                    tr.push(t, y, phase.get(), Model::contact(y).max(0.0), omega0 + y[W]);
                };
                let req = SolveRequest {
                    t0: 0.0,
                    y: &mut self.y,
                    t_end: opts.horizon,
                    opts: &io,
                    events: &mut self.raw_events,
                    sample_dt: opts.sample_dt,
                    sample_origin: 0.0,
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
                    sample_origin: 0.0,
                    observer: &mut |_, _| {},
                };
                self.integrator.solve(&mut sys, req)
            }
        };
        self.phase = phase.get();
        let termination =
            SimTermination::from_integrator(outcome.termination, outcome.t, sys.reversed);
        let reached = matches!(termination, SimTermination::ReachedHorizon { .. });
        let long_run = sys
            .window
            .take()
            .and_then(|w| w.finish(outcome.t, self.phase, reached));
        SimResult::from_events(
            &self.events,
            termination,
            outcome.stats,
            self.phase,
            long_run,
        )
    }
}

/// Where a run starts.
enum Start<'a> {
    /// The steady state plus a perturbation, in the phase its contact gives.
    Perturbed(&'a Perturbation),
    /// A given state, in a given phase.
    From(&'a [f64], Phase),
}

/// What a run hands out besides its result.
enum Output<'s, 'o> {
    Nothing,
    /// Samples every `sample_dt`.
    Samples(&'s mut dyn SampleSink),
    /// Every accepted step (Runge-Kutta methods).
    Steps(StepObserver<'o>),
}

#[cfg(test)]
mod tests;
