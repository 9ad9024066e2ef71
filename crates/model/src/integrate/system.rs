//! The interface between a system and the integrator: the [`System`] trait, the chain
//! of [`Observables`] that lets 8(5,3) skip right-hand sides, and the [`StepView`] of an
//! accepted step.

use super::dense::{self, Dense};
#[cfg(doc)]
use super::Termination;
use crate::events::{Affine, Crossing};

/// Largest number of directly read components of [`Observables`].
pub const MAX_DIRECT: usize = 8;
/// Largest number of functionals (levels) of [`Observables`].
pub const MAX_LEVELS: usize = 4;
/// Levels of [`Observables`] that 8(5,3) needs: its three extra stages are sequential.
pub const LEVELS_DOP853: usize = 3;

/// An ODE system dy/dt = f(t, y) with optional switching functions. Time is in s.
pub trait System {
    /// State dimension.
    fn dim(&self) -> usize;
    /// dy/dt at (t, y) (t in s). Must not allocate.
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Number of switching functions.
    fn n_events(&self) -> usize {
        0
    }
    /// Switching function `i` as it is now: an affine form of the state (units of g).
    /// The integrator reads the forms at the start and after every event; a system may
    /// change them only in [`System::on_event`] (a phase change). A constant form
    /// ([`Affine::inactive`]) never fires.
    fn switching(&self, _i: usize) -> Affine {
        Affine::inactive()
    }
    /// Which crossings of g_i to report: +1 rising only, -1 falling only, 0 both.
    fn event_direction(&self, _i: usize) -> i8 {
        0
    }
    /// Called at a located event (index i, direction +1 rising / -1 falling, time t in s,
    /// state y that may be modified). Returns whether to continue or stop. The system may
    /// change its internal phase here (so rhs and the switching forms change).
    fn on_event(&mut self, _i: usize, _dir: i8, _t: f64, _y: &mut [f64]) -> EventAction {
        EventAction::Stop
    }
    /// The chain of linear observables of the current phase, if the system has one (see
    /// [`Observables`]). Read at the start and after every event.
    fn observables(&self) -> Option<Observables<'_>> {
        None
    }
    /// The time derivatives of the observables at a state whose observables are `o`
    /// (layout of [`Observables`]: the direct components, then `l_1 .. l_L`), of which
    /// the direct ones and `l_1 .. l_levels` are valid: writes into `d` the derivatives
    /// of the direct components and of `l_1 .. l_{levels - 1}` (the rest is left
    /// unspecified). Must be exactly the field of [`System::rhs`] seen through the
    /// observables (to rounding), and must not allocate.
    fn observable_rhs(&self, _t: f64, _o: &[f64], _levels: usize, _d: &mut [f64]) {}
    /// Called after every accepted step with its dense output (for checks; the default
    /// does nothing).
    fn on_step(&mut self, _step: &StepView<'_>) {}
}

/// What the integrator does after [`System::on_event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventAction {
    /// Restart from the event state and keep integrating.
    Continue,
    /// End the run with [`Termination::Stopped`].
    Stop,
}

/// A chain of linear observables of the state, closed under the field: level 0 are
/// state components read directly (`direct`), level k >= 1 the functionals
/// `l_k(y) = z_k . y[start .. start + len]`, such that the derivative of every direct
/// component depends only on the direct components and `l_1`, and that of `l_k` on the
/// direct components and `l_{k+1}`. Then the derivatives of the direct components at a
/// stage state that is a known combination of known vectors, and at the stages after it,
/// follow from a few dot products, without the full right-hand side: 8(5,3) uses this
/// for the switching inputs of its continuous extension (which needs
/// [`LEVELS_DOP853`] levels and every switching input among `direct`).
///
/// For the drill-string model (cutting phase): `q' = v cp + (V0 - omega g) cq - omega C b`
/// gives, for `l_z(q) = z.q`, `l_z(q') = v (z.cp) + (V0 - omega g)(z.cq) - omega
/// l_{C^T z}(q)`; with `z_0 = e_a1` and `z_{k+1} = (0, C^T z_k)` the mechanical
/// components, `a1` and `l_1, l_2, ...` form such a chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observables<'a> {
    /// State components read directly (level 0), at most [`MAX_DIRECT`].
    pub direct: &'a [usize],
    /// First state component of the functionals.
    pub start: usize,
    /// Length of each functional (state components `start .. start + len`).
    pub len: usize,
    /// The functionals `z_1 .. z_L`, row-major (`L * len` values), at most
    /// [`MAX_LEVELS`].
    pub weights: &'a [f64],
}

impl Observables<'_> {
    /// Number of functionals L.
    pub fn levels(&self) -> usize {
        self.weights.len().checked_div(self.len).unwrap_or(0)
    }

    /// Number of entries of an observables vector: direct components plus levels.
    pub fn width(&self) -> usize {
        self.direct.len() + self.levels()
    }
}

/// One accepted step as [`System::on_step`] sees it.
pub struct StepView<'a> {
    /// Start of the step (s).
    pub t0: f64,
    /// End of the accepted step (s).
    pub t1: f64,
    /// Where the run goes on from (s): `t1`, or the event time when events truncate the
    /// step.
    pub t_end: f64,
    /// The events fired at `t_end` (empty when none).
    pub fired: &'a [Crossing],
    /// The switching functions during the step.
    pub forms: &'a [Affine],
    /// Their sides during the step (+1 / -1; see [`crate::events`]).
    pub sides: &'a [i8],
    pub(super) dense: &'a Dense,
    pub(super) inputs: &'a [usize],
    pub(super) rows: &'a [[f64; crate::events::ROW]],
    pub(super) depth: usize,
    pub(super) full: bool,
}

impl StepView<'_> {
    /// The components the switching functions read: the dense output of these is valid
    /// on every step.
    pub fn inputs(&self) -> &[usize] {
        self.inputs
    }

    /// The dense output of the switching inputs at time `t` in `[t0, t1]` (s), written
    /// into their entries of `out` (length `dim`; other entries untouched).
    pub fn eval_inputs(&self, t: f64, out: &mut [f64]) {
        let (th, th1) = dense::thetas(self.t0, self.t1, t);
        for (&j, row) in self.inputs.iter().zip(self.rows) {
            out[j] = dense::row_at(row, self.depth, th, th1);
        }
    }

    /// The whole dense output at `t` (s) when it was built on this step (events,
    /// samples, or no reduced extension): returns false and leaves `out` alone otherwise.
    pub fn eval(&self, t: f64, out: &mut [f64]) -> bool {
        if self.full {
            self.dense.eval(t, out);
        }
        self.full
    }
}
