//! What a run returns: its work counters ([`Stats`]), why it ended ([`Termination`]),
//! the fired [`Event`]s and the [`Outcome`].

#[cfg(doc)]
use super::{EventAction, Integrator, System};
use serde::{Deserialize, Serialize};

/// Work counters of one run. The serialised field names and their order are part of
/// the simulation results' format ([`crate::simulate::SimResult`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Stats {
    /// Accepted steps (including steps later truncated at an event).
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Calls of [`System::rhs`] (right-hand-side evaluations).
    pub rhs_calls: u64,
    /// Events fired (for the drill string: bounces, re-contacts and stick).
    pub events: u64,
    /// Full continuous extensions built (for 8(5,3) three right-hand sides each, counted
    /// in `rhs_calls` too).
    pub dense_builds: u64,
    /// Accepted steps on which some switching function was not cleared by the cheap
    /// bound, so that the Bernstein search ran (see [`crate::events`]).
    pub searched_steps: u64,
    /// Of `accepted`, the exponential method's steps in the angle clock (0 for the
    /// Runge-Kutta methods).
    #[serde(default)]
    pub expo_steps: u64,
    /// Newton iterations of the exponential steps.
    #[serde(default)]
    pub newton_iterations: u64,
    /// Hand-overs between the angle clock and the time clock.
    #[serde(default)]
    pub clock_switches: u64,
}

/// Why a run ended. Numerical failures are reported here, never by panicking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Termination {
    /// t_end was reached.
    ReachedEnd,
    /// [`System::on_event`] returned [`EventAction::Stop`].
    Stopped,
    /// The step (s) at time t (s) fell below the `h_min` threshold.
    StepTooSmall {
        /// Time of the last accepted state (s).
        t: f64,
        /// Rejected step size (s).
        h: f64,
    },
    /// A NaN or infinity appeared in a trial state, derivative or error estimate.
    NonFinite {
        /// Time of the last good state (s), which is left in y.
        t: f64,
    },
    /// `max_steps` attempts were used up.
    MaxSteps {
        /// Time reached (s).
        t: f64,
    },
}

/// A fired event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Index of the switching function.
    pub index: usize,
    /// +1 rising, -1 falling.
    pub direction: i8,
    /// Event time (s), within `event_tol` of the root, on its post-crossing side.
    pub t: f64,
}

/// Result of [`Integrator::solve`]; the final state is left in the caller's y buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Final time reached (s).
    pub t: f64,
    /// Why the run ended.
    pub termination: Termination,
    /// Work counters.
    pub stats: Stats,
}
