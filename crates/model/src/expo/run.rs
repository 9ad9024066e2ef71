//! The adaptive driver: steps of quantised length in the angle clock, the error test of
//! `simulate` per component, and the state at the horizon from the dense output.

use super::basis::NODES;
use super::colloc::{Lu, Mech, Solved, MECH};
use super::dense::{state_at, z_at_time};
use super::integrals::ModeIntegrals;
use super::level::{Level, Rule};
use super::modal::{Modal, ModalError};
use super::split::{Speed, StepFunction};
use crate::charmat::C64;
use crate::simulate::state_scales;
use crate::system::{Model, Phase, A1};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;

/// Options of an exponential run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpoOptions {
    /// Relative tolerance (> 0).
    pub rtol: f64,
    /// Absolute tolerance, a fraction of each component's scale
    /// ([`crate::simulate::state_scales`]; `tau0` for the time).
    pub atol: f64,
    /// Longest step (blade sectors).
    pub max_sectors: f64,
    /// Step attempts before the run gives up.
    pub max_steps: u64,
    /// A fixed step of this many sectors, with no error control (order tests); `None`
    /// for adaptive steps.
    pub fixed_sectors: Option<f64>,
    /// Bit speed (rad/s) below which a step is refused: the angle clock is left to the
    /// time clock there (see [`Expo::step`]). Every step proves the bit speed above half
    /// of it.
    pub min_speed: f64,
}

impl Default for ExpoOptions {
    fn default() -> Self {
        ExpoOptions {
            rtol: 1e-8,
            atol: 1e-8,
            max_sectors: 16.0,
            max_steps: 10_000_000,
            fixed_sectors: None,
            min_speed: 0.0,
        }
    }
}

/// Work counters of an exponential run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ExpoStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (error test, failed Newton iteration, or no rotation).
    pub rejected: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Newton matrices formed (20 x 20 difference Jacobians).
    pub jacobians: u64,
    /// Levels (step lengths) whose weights were built.
    pub levels_built: u64,
    /// Dense-output evaluations.
    pub dense_evals: u64,
    /// Steps on which the contact function was not cleared by the whole-step bound, so
    /// that the subdivision ran.
    pub searched_steps: u64,
    /// Shorter steps taken to approach an event or the horizon.
    pub approach_steps: u64,
}

/// How a run ended, when it did not reach the horizon.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExpoError {
    /// The modal basis could not be built.
    #[error(transparent)]
    Modal(#[from] ModalError),
    /// The steps became shorter than the smallest level.
    #[error("the step fell below 2^-16 sectors at t = {t} s")]
    StepTooSmall {
        /// Time reached (s).
        t: f64,
    },
    /// The step budget was used up.
    #[error("{steps} step attempts used up at t = {t} s")]
    MaxSteps {
        /// Time reached (s).
        t: f64,
        /// The budget.
        steps: u64,
    },
    /// The phase has no transport (stick), so the angle clock does not run.
    #[error("the angle clock needs a turning bit; the {phase} phase has none")]
    NoTransport {
        /// The phase.
        phase: &'static str,
    },
    /// The bit speed fell below [`ExpoOptions::min_speed`] in a run that has no time
    /// clock to hand over to ([`Expo::run`]).
    #[error("the bit speed fell below the angle clock's floor at t = {t} s")]
    SlowRotation {
        /// Time reached (s).
        t: f64,
    },
    /// A contact event was found ([`Expo::run`] is for event-free stretches).
    #[error("the contact function crossed zero at t = {t} s")]
    Event {
        /// Event time (s).
        t: f64,
    },
}

/// Events and the horizon are located on the dense output of a step no longer than
/// this (blade sectors); farther inside, shorter steps approach them.
pub(super) const APPROACH: f64 = 1.0 / 1024.0;

/// Step doubling's divisor: `2^p - 1` for local order `p + 1 = 5`.
pub(super) const RICHARDSON: f64 = 15.0;

/// With a time clock to hand over to ([`ExpoOptions::min_speed`] > 0), steps shorter
/// than `2^(HANDOVER_LEVEL/4) = 1/1024` sector end the angle clock's stretch
/// ([`StepEnd::Slow`]).
pub(super) const HANDOVER_LEVEL: i32 = -40;

/// The smallest level: `2^(MIN_LEVEL/4)` sectors.
pub(super) const MIN_LEVEL: i32 = -64;

/// The step length of level `k` (sectors).
pub(super) fn level_length(k: i32) -> f64 {
    2f64.powf(k as f64 / 4.0)
}

/// The largest level not longer than `h` sectors.
pub(super) fn level_below(h: f64) -> i32 {
    let k = (4.0 * h.log2()).floor() as i32;
    // Guard against rounding at exact powers.
    if level_length(k + 1) <= h {
        k + 1
    } else {
        k
    }
}

/// One cached level with its Newton matrix.
#[derive(Debug)]
pub(super) struct Cached {
    pub(super) level: Level,
    pub(super) lu: Option<Lu>,
}

/// How an accepted step ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepEnd {
    /// The whole step was taken.
    Full,
    /// The contact function crossed zero: the state is at the event, on its far side
    /// (the phase is not changed here; see [`Expo::switch_phase`]).
    Contact,
    /// The step reached `t_end`: the state is there.
    Horizon,
    /// The bit speed is below [`ExpoOptions::min_speed`] (at the state, or so close that
    /// steps could not prove it above half of it), or the steps fell below 1/1024 sector
    /// (the mechanics outrun the angle clock): no step was taken.
    Slow,
}

/// The last accepted step, kept for its dense output.
#[derive(Debug, Clone)]
pub(super) struct Last {
    pub(super) h: f64,
    pub(super) m0: [f64; MECH],
    /// The bit speed on the step.
    pub(super) speed: Speed,
    pub(super) data: [super::colloc::NodeData; NODES],
    /// Fraction of the step actually taken (1, or the event's / horizon's).
    pub(super) z_end: f64,
}

/// A reusable exponential integrator for one N: the modal bases and every level built
/// so far (their weights are a pure function of N, phase and step length, and each run
/// forms its own Newton matrices, so runs that share a workspace give the same results
/// as fresh ones, bit for bit). Step it with [`Expo::start`] and
/// [`Expo::step`], or run an event-free stretch with [`Expo::run`].
#[derive(Debug)]
pub struct Expo {
    pub(super) modal: Arc<Modal>,
    pub(super) rule: Rule,
    pub(super) cache: HashMap<(Phase, u64), Cached>,
    pub(super) c: Vec<C64>,
    pub(super) c0: Vec<C64>,
    pub(super) c_big: Vec<C64>,
    pub(super) c_half: Vec<C64>,
    pub(super) c_two: Vec<C64>,
    pub(super) q: Vec<f64>,
    pub(super) contact: StepFunction,
    /// The contact function of the pending second half, when its bit-speed floor was
    /// proved (it is the one [`Expo::commit`] needs).
    pub(super) contact2: StepFunction,
    /// The bit speed of the step whose contact function is `contact` (and `contact2`).
    pub(super) speed: Speed,
    pub(super) speed2: Speed,
    /// The dense output's workspace.
    pub(super) ints: ModeIntegrals,
    /// The state scales (N + 4).
    pub(super) scale: Vec<f64>,
    /// Counters since the last [`Expo::start`] with `reset`.
    pub stats: ExpoStats,
    // The run's state.
    pub(super) phase: Phase,
    pub(super) mech: Option<Mech>,
    pub(super) opts: ExpoOptions,
    pub(super) m: [f64; MECH],
    pub(super) k: i32,
    pub(super) prev: Option<([[f64; MECH]; NODES], f64)>,
    pub(super) mech_scale: [f64; MECH],
    pub(super) surface_tol: f64,
    pub(super) omega0: f64,
    pub(super) just_fired: bool,
    pub(super) last: Option<Last>,
    /// The second half of an accepted pair, to be taken at the next step, and whether
    /// its contact function is in `contact2`.
    pub(super) pending: Option<(f64, Solved, bool)>,
}

impl Expo {
    /// A workspace for the Galerkin matrices of `model`.
    pub fn new(model: &Model) -> Result<Self, ExpoError> {
        let modal = Arc::new(Modal::new(&model.galerkin)?);
        let n = model.modes();
        let zero = C64::new(0.0, 0.0);
        Ok(Expo {
            modal,
            rule: Rule::new(),
            cache: HashMap::new(),
            c: vec![zero; n],
            c0: vec![zero; n],
            c_big: vec![zero; n],
            c_half: vec![zero; n],
            c_two: vec![zero; n],
            q: vec![0.0; n],
            contact: StepFunction::new(),
            contact2: StepFunction::new(),
            speed: Speed::default(),
            speed2: Speed::default(),
            ints: ModeIntegrals::new(1, NODES),
            scale: vec![0.0; n + 4],
            stats: ExpoStats::default(),
            phase: Phase::Cutting,
            mech: None,
            opts: ExpoOptions::default(),
            m: [0.0; MECH],
            k: 0,
            prev: None,
            mech_scale: [1.0; MECH],
            surface_tol: 1.0,
            omega0: 0.0,
            just_fired: false,
            last: None,
            pending: None,
        })
    }

    /// The modal bases.
    pub fn modal(&self) -> &Modal {
        &self.modal
    }

    /// Number of modes.
    pub fn modes(&self) -> usize {
        self.c.len()
    }

    /// Starts stepping from the state `u` (N + 4 values, SI) of `phase` at `t0` (s).
    /// With `reset` the counters start from zero.
    pub fn start(
        &mut self,
        model: &Model,
        phase: Phase,
        u: &[f64],
        t0: f64,
        opts: &ExpoOptions,
        reset: bool,
    ) -> Result<(), ExpoError> {
        if phase == Phase::Stick {
            return Err(ExpoError::NoTransport {
                phase: phase.as_str(),
            });
        }
        if reset {
            self.stats = ExpoStats::default();
            // The Newton matrices depend on the parameters and the states they were
            // formed at: a run must not inherit them, or its result would depend on
            // which runs the workspace served before (a parallel sweep's schedule).
            for entry in self.cache.values_mut() {
                entry.lu = None;
            }
        }
        let n = self.modes();
        self.modal.of(phase).to_modal(&u[A1..A1 + n], &mut self.c);
        self.phase = phase;
        self.mech = Some(Mech::new(model, phase));
        self.opts = *opts;
        let mut scale = std::mem::take(&mut self.scale);
        scale.resize(n + 4, 0.0);
        state_scales(model, &mut scale);
        self.mech_scale = [scale[0], scale[1], scale[2], scale[3], model.derived.tau0];
        self.scale = scale;
        self.surface_tol = (opts.atol + opts.rtol) * model.derived.c0;
        self.omega0 = model.params.omega0;
        self.m = [u[0], u[1], u[2], u[3], t0];
        self.k = match opts.fixed_sectors {
            Some(h) => level_below(h),
            None => level_below(0.5f64.min(opts.max_sectors)),
        };
        self.prev = None;
        self.just_fired = false;
        self.last = None;
        self.pending = None;
        Ok(())
    }

    /// Time of the current state (s).
    pub fn t(&self) -> f64 {
        self.m[4]
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The current state (N + 4 values, SI) into `u`.
    pub fn state(&self, u: &mut [f64]) {
        let n = self.modes();
        u[..4].copy_from_slice(&self.m[..4]);
        self.modal
            .of(self.phase)
            .to_physical(&self.c, &mut u[A1..A1 + n]);
    }

    /// Changes the phase at the current state (after a contact step end): the surface
    /// moves to the new phase's modal basis (it is continuous, `q` is unchanged), and
    /// the next step does not count the contact function's start, which is at zero.
    pub fn switch_phase(&mut self, model: &Model, phase: Phase) -> Result<(), ExpoError> {
        if phase == Phase::Stick {
            return Err(ExpoError::NoTransport {
                phase: phase.as_str(),
            });
        }
        self.modal.of(self.phase).to_physical(&self.c, &mut self.q);
        self.modal.of(phase).to_modal(&self.q, &mut self.c);
        self.phase = phase;
        self.mech = Some(Mech::new(model, phase));
        self.prev = None;
        self.just_fired = true;
        self.last = None;
        self.pending = None;
        Ok(())
    }

    /// The state at time `t` (s) inside the last accepted step, into `u` (for samples).
    /// `None` when `t` is outside it.
    pub fn dense_at_time(&mut self, t: f64, u: &mut [f64]) -> Option<()> {
        let last = self.last.as_ref()?;
        let t0 = last.m0[4];
        let z = z_at_time(&self.rule, last.h, t0, &last.data, t).min(last.z_end);
        let mech = self.mech.as_ref()?;
        let basis = self.modal.of(self.phase);
        let mut m = last.m0;
        // Between steps the pair buffers are free.
        let mut cz = std::mem::take(&mut self.c_two);
        state_at(
            &self.rule,
            basis,
            mech,
            last.h,
            &last.m0,
            &self.c0,
            &last.data,
            z,
            &mut m,
            &mut cz,
            &mut self.ints,
        );
        self.stats.dense_evals += 1;
        let n = self.modes();
        u[..4].copy_from_slice(&m[..4]);
        basis.to_physical(&cz, &mut u[A1..A1 + n]);
        self.c_two = cz;
        Some(())
    }

    /// The bit speed (rad/s) at time `t` (s) inside the last accepted step: the
    /// polynomial part of its split form, within a bound of the dense output's that is
    /// far below the tolerance (for the long-run extremes, at no cost in N). `None` when
    /// there is no step.
    pub fn speed_at_time(&self, t: f64) -> Option<f64> {
        let last = self.last.as_ref()?;
        let z = z_at_time(&self.rule, last.h, last.m0[4], &last.data, t).min(last.z_end);
        Some(last.speed.at(z))
    }

    /// Integrates the state `u` (N + 4 values, SI) of `phase` from `t0` to `t_end` (s)
    /// and leaves the end state in `u`: an event-free stretch (a contact event or a bit
    /// speed below `opts.min_speed` is an error).
    pub fn run(
        &mut self,
        model: &Model,
        phase: Phase,
        u: &mut [f64],
        t0: f64,
        t_end: f64,
        opts: &ExpoOptions,
    ) -> Result<(), ExpoError> {
        self.start(model, phase, u, t0, opts, true)?;
        loop {
            match self.step(t_end)? {
                StepEnd::Full => {}
                StepEnd::Horizon => break,
                StepEnd::Contact => return Err(ExpoError::Event { t: self.t() }),
                StepEnd::Slow => return Err(ExpoError::SlowRotation { t: self.t() }),
            }
        }
        self.state(u);
        Ok(())
    }
}
