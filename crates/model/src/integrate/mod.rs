//! Explicit adaptive Runge-Kutta integration with dense output and events: the
//! Dormand-Prince pairs 5(4) ([`dopri5`]) and 8(5,3) ([`dop853`]) behind one step loop.
//!
//! Step control and the initial step (`hinit`) follow E. Hairer, S. P. Norsett,
//! G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993,
//! sec. II.4-II.6 and II.10, and their codes `dopri5.f` and `dop853.f`. Events are
//! found by [`crate::events`] exactly on the polynomial that the continuous extension
//! (module `dense`) gives each affine switching function on each step. Integration runs
//! forward in time only.
//!
//! The 7th-order extension of 8(5,3) costs three more right-hand sides. A system that
//! provides a chain of [`Observables`] gets it for the switching inputs from that chain
//! instead, exactly to rounding and at O(N) cost (module `reduced`); the full extension
//! is then built only at events and for trajectory samples.

// Loops index up to eight parallel slices; iterator zips would obscure the tableau.
#![allow(clippy::needless_range_loop)]
mod controller;
mod dense;
pub mod dop853;
pub mod dopri5;
mod integrator;
mod options;
mod reduced;
mod simd;
mod stats;
mod step_loop;
mod system;

pub use crate::events::Affine;
pub use integrator::{Integrator, SolveRequest};
pub use options::{Method, Options, Pair};
pub use simd::set_wide_vectors;
pub(crate) use simd::Wide;
pub use stats::{Event, Outcome, Stats, Termination};
use step_loop::{all_finite, Core, Scheme};
pub use system::{
    EventAction, Observables, StepView, System, LEVELS_DOP853, MAX_DIRECT, MAX_LEVELS,
};

#[cfg(test)]
mod tests;
