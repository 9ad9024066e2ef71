//! What a simulation returns: the located events ([`SimEvent`]), the [`Outcome`], why
//! the run ended ([`SimTermination`]), the summary ([`SimResult`]) and the sampled
//! [`Trajectory`].

#[cfg(doc)]
use super::Simulator;
use crate::integrate;
use crate::system::Phase;
use serde::{Deserialize, Serialize};

pub use crate::automaton::EventKind;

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
    /// The bit speed fell through 0 while the bit was off the rock (possible only with
    /// `theta > 0`): drag bits do not cut backwards, so the run ends at `t` (s).
    ReverseRotation {
        /// Time of the reverse rotation (s).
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
    /// How the simulation ended, from the integrator's termination of a run that ended
    /// at `t` (s): the end of the integration is the horizon, a stop is the stick or
    /// (`reversed`) a reverse rotation.
    pub(super) fn from_integrator(
        termination: integrate::Termination,
        t: f64,
        reversed: bool,
    ) -> Self {
        use integrate::Termination as T;
        match termination {
            T::ReachedEnd => SimTermination::ReachedHorizon { t },
            T::Stopped if reversed => SimTermination::ReverseRotation { t },
            T::Stopped => SimTermination::Stick { t },
            T::StepTooSmall { t, h } => SimTermination::StepTooSmall { t, h },
            T::NonFinite { t } => SimTermination::NonFinite { t },
            T::MaxSteps { t } => SimTermination::MaxSteps { t },
        }
    }

    /// The label used in tables, JSON and Parquet.
    pub fn as_str(&self) -> &'static str {
        match self {
            SimTermination::ReachedHorizon { .. } => "reached_horizon",
            SimTermination::Stick { .. } => "stick",
            SimTermination::ReverseRotation { .. } => "reverse_rotation",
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
            | SimTermination::ReverseRotation { t }
            | SimTermination::StepTooSmall { t, .. }
            | SimTermination::NonFinite { t }
            | SimTermination::MaxSteps { t } => t,
        }
    }

    /// True for the numerical failures (`step_too_small`, `non_finite`, `max_steps`).
    pub fn is_failure(&self) -> bool {
        !matches!(
            self,
            SimTermination::ReachedHorizon { .. }
                | SimTermination::Stick { .. }
                | SimTermination::ReverseRotation { .. }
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
    /// The long-run statistics of the analysis window (runs with
    /// [`super::Until::Horizon`] that reach into the window; `None` otherwise).
    pub long_run: Option<super::LongRun>,
}

impl SimResult {
    /// The summary of a run that located `events` (in order) and ended with
    /// `termination` in `final_phase`: which of bounce and stick came first.
    pub(super) fn from_events(
        events: &[SimEvent],
        termination: SimTermination,
        stats: SimStats,
        final_phase: Phase,
        long_run: Option<super::LongRun>,
    ) -> Self {
        let first = |k: EventKind| events.iter().find(|e| e.kind == k).map(|e| e.t);
        let first_bounce = first(EventKind::Bounce);
        let first_stick = first(EventKind::Stick);
        let outcome = match (first_bounce, first_stick) {
            (Some(b), Some(s)) if s < b => Outcome::StickFirst,
            (Some(_), _) => Outcome::BounceFirst,
            (None, Some(_)) => Outcome::StickFirst,
            (None, None) if termination.is_failure() => Outcome::Failed,
            (None, None) => Outcome::None,
        };
        SimResult {
            outcome,
            first_bounce,
            first_stick,
            termination,
            stats,
            final_phase,
            long_run,
        }
    }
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

    /// Empties the trajectory for a state of dimension `dim`, keeping its capacity.
    pub(super) fn reset(&mut self, dim: usize) {
        self.dim = dim;
        self.t.clear();
        self.state.clear();
        self.phase.clear();
        self.chip.clear();
        self.bit_speed.clear();
    }
}

/// Where the samples of a run go, one at a time, as the run makes them: a
/// [`Trajectory`] in memory, or a writer that streams them to a file (so that memory
/// does not grow with the length of the run).
pub trait SampleSink {
    /// Called once before the first sample, with the state dimension N + 4.
    fn start(&mut self, dim: usize);
    /// One sample: time `t` (s), the state (N + 4 values, SI, in the order of
    /// [`state_names`]), the phase, the chip per blade `max(a1 + x, 0)` (m) and the bit
    /// speed `Omega0 + w` (rad/s).
    fn push(&mut self, t: f64, state: &[f64], phase: Phase, chip: f64, bit_speed: f64);
}

impl SampleSink for Trajectory {
    fn start(&mut self, dim: usize) {
        self.reset(dim);
    }

    fn push(&mut self, t: f64, state: &[f64], phase: Phase, chip: f64, bit_speed: f64) {
        self.t.push(t);
        self.state.extend_from_slice(state);
        self.phase.push(phase);
        self.chip.push(chip);
        self.bit_speed.push(bit_speed);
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
