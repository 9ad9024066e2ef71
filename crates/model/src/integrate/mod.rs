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

mod dense;
pub mod dop853;
pub mod dopri5;
mod reduced;
mod solve;

pub use crate::events::Affine;
use crate::events::Crossing;
use dense::Dense;
use serde::{Deserialize, Serialize};
use solve::{Core, Scheme};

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
    dense: &'a Dense,
    inputs: &'a [usize],
    rows: &'a [[f64; crate::events::ROW]],
    depth: usize,
    full: bool,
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

#[cfg(target_arch = "x86_64")]
static WIDE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Enables (the default) or disables the run-time dispatch of [`Integrator::solve`] to its
/// AVX2 copy, process-wide; returns the previous setting. Both paths give bit-identical
/// results; this exists so that tests and benchmarks can compare them.
pub fn set_wide_vectors(enabled: bool) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE.swap(enabled, std::sync::atomic::Ordering::Relaxed)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = enabled;
        false
    }
}

/// True when the AVX2 copies of the hot loops may run: enabled by [`set_wide_vectors`]
/// (the default) and supported by the CPU.
#[inline]
pub(crate) fn wide_vectors() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE.load(std::sync::atomic::Ordering::Relaxed) && std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The choice of [`wide_vectors`] made once (per run, say) so that hot calls need not
/// ask again; only [`Wide::now`] makes one, so a `Wide` that says yes proves the CPU
/// has AVX2.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wide(bool);

impl Wide {
    /// The current choice: [`wide_vectors`].
    pub(crate) fn now() -> Self {
        Wide(wide_vectors())
    }

    /// Whether the AVX2 copies may run.
    #[inline(always)]
    pub(crate) fn get(self) -> bool {
        self.0
    }
}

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
    pub method: Method,
    /// For [`Method::Dop853`] and a system with [`Observables`]: the continuous
    /// extension of the switching inputs from the observables chain on every step, the
    /// full extension (three right-hand sides) only at events and samples (`true`, the
    /// default). `false` builds the full extension on every step that has switching
    /// functions to scan, and takes the switching inputs from it: the same polynomial to
    /// rounding (for checks).
    pub lazy_dense: bool,
}

/// The embedded explicit Runge-Kutta pair of an [`Integrator`].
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
}

impl Method {
    /// Name as in specs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;

    /// Parses `dop853` or `dopri5`; the error states the rule.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dop853" => Ok(Method::Dop853),
            "dopri5" => Ok(Method::Dopri5),
            _ => Err(
                "use \"dop853\" (Dormand-Prince 8(5,3), the default) or \"dopri5\" (5(4))"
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
            method: Method::default(),
            lazy_dense: true,
        }
    }
}

/// Work counters of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps (including steps later truncated at an event).
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Calls of [`System::rhs`].
    pub rhs_calls: u64,
    /// Events fired.
    pub events: u64,
    /// Full continuous extensions built (for 8(5,3) three right-hand sides each, counted
    /// in `rhs_calls` too).
    pub dense_builds: u64,
    /// Accepted steps on which some switching function was not cleared by the cheap
    /// bound, so that the Bernstein search ran (see [`crate::events`]).
    pub searched_steps: u64,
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

/// An adaptive integrator owning all work buffers of both methods, so that stepping
/// never allocates. The method is chosen per call by [`Options::method`].
#[derive(Debug, Clone)]
pub struct Integrator {
    core: Core,
    dopri5: dopri5::Dopri5,
    dop853: dop853::Dop853,
}

/// True when every entry is finite. Branch-free, so that it vectorises: `x * 0` is 0
/// for finite x and NaN for infinite or NaN x, and a NaN survives the sums.
#[inline(always)]
pub(super) fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for l in 0..4 {
            acc[l] += c[l] * 0.0;
        }
    }
    for (l, &x) in chunks.remainder().iter().enumerate() {
        acc[l] += x * 0.0;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0
}

impl Integrator {
    /// Integrator for systems of dimension `dim` with `n_events` switching functions.
    pub fn new(dim: usize, n_events: usize) -> Self {
        Integrator {
            core: Core::new(dim, n_events),
            dopri5: dopri5::Dopri5::new(dim),
            dop853: dop853::Dop853::new(dim),
        }
    }

    /// Sets the per-component scales of the absolute tolerance: component `i` is then
    /// controlled with `atol * scale[i] + rtol * |y_i|` (units of `y_i`). `None` restores
    /// all scales to 1. The setting persists across [`Integrator::solve`] calls.
    ///
    /// # Panics
    /// If `scale` does not have the dimension given to [`Integrator::new`] (a programmer
    /// error).
    pub fn set_atol_scale(&mut self, scale: Option<&[f64]>) {
        match scale {
            Some(s) => {
                assert_eq!(s.len(), self.core.dim, "atol scale dimension mismatch");
                self.core.atol_scale.copy_from_slice(s);
            }
            None => self.core.atol_scale.fill(1.0),
        }
    }

    /// Integrate from t0 to t_end (s, t_end >= t0) in place on y with `opts.method`.
    /// Every located event is pushed to `events` (a Vec the caller owns and reuses; it is
    /// cleared at start). If `sample_dt` is Some(dt) (s), `observer(t_k, y(t_k))` is
    /// called for t_k = t0 + k*dt up to t_end (or up to the stop time), computed from the
    /// dense output, never by stepping to the sample times.
    ///
    /// # Panics
    /// On programmer errors only: buffer sizes that disagree with `new`, non-finite or
    /// reversed t0/t_end, or a non-positive `sample_dt`.
    ///
    /// # Wider vectors
    /// On x86-64 CPUs with AVX2 (detected at run time) the whole stepper (with whatever
    /// of the system gets inlined into it; [`crate::Model::rhs`] has an AVX2 copy of its
    /// own) runs as a copy compiled for AVX and AVX2 (256-bit vectors) but without FMA:
    /// IEEE addition, multiplication, division and square root are correctly rounded
    /// whatever the vector width, and Rust never contracts or reassociates
    /// floating-point operations, so both copies produce bit-identical results (checked
    /// by `tests/simulate_bits.rs`). [`set_wide_vectors`] turns the dispatch off.
    #[allow(clippy::too_many_arguments)]
    pub fn solve<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        t_end: f64,
        opts: &Options,
        events: &mut Vec<Event>,
        sample_dt: Option<f64>,
        observer: &mut dyn FnMut(f64, &[f64]),
    ) -> Outcome {
        #[cfg(target_arch = "x86_64")]
        if wide_vectors() {
            // SAFETY: the CPU supports AVX and AVX2 (checked just above).
            return unsafe {
                self.solve_avx2(sys, t0, y, t_end, opts, events, sample_dt, observer)
            };
        }
        self.solve_method(sys, t0, y, t_end, opts, events, sample_dt, observer)
    }

    /// [`Integrator::solve`] compiled for AVX2 (no FMA).
    ///
    /// # Safety
    /// The CPU must support AVX and AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn solve_avx2<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        t_end: f64,
        opts: &Options,
        events: &mut Vec<Event>,
        sample_dt: Option<f64>,
        observer: &mut dyn FnMut(f64, &[f64]),
    ) -> Outcome {
        self.solve_method(sys, t0, y, t_end, opts, events, sample_dt, observer)
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn solve_method<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        t_end: f64,
        opts: &Options,
        events: &mut Vec<Event>,
        sample_dt: Option<f64>,
        observer: &mut dyn FnMut(f64, &[f64]),
    ) -> Outcome {
        let core = &mut self.core;
        match opts.method {
            Method::Dopri5 => solve::solve_with(
                &mut self.dopri5,
                core,
                sys,
                t0,
                y,
                t_end,
                opts,
                events,
                sample_dt,
                observer,
            ),
            Method::Dop853 => solve::solve_with(
                &mut self.dop853,
                core,
                sys,
                t0,
                y,
                t_end,
                opts,
                events,
                sample_dt,
                observer,
            ),
        }
    }
}

#[cfg(test)]
mod tests;
