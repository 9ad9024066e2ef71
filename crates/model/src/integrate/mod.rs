//! Explicit adaptive Runge-Kutta integration with dense output and events: the
//! Dormand-Prince pairs 5(4) ([`dopri5`]) and 8(5,3) ([`dop853`]) behind one step loop.
//!
//! Step control and the initial step (`hinit`) follow E. Hairer, S. P. Norsett,
//! G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993,
//! sec. II.4-II.6 and II.10, and their codes `dopri5.f` and `dop853.f`. Events are
//! located by [`crate::events`] on the continuous extension (module `dense`). Integration
//! runs forward in time only.

// Loops index up to eight parallel slices; iterator zips would obscure the tableau.
#![allow(clippy::needless_range_loop)]

mod dense;
pub mod dop853;
pub mod dopri5;

use crate::events::EventLocator;
use dense::{Dense, Sampler};
use serde::{Deserialize, Serialize};

/// Safety factor of the step-size controller (both methods, as in Hairer's codes).
const SAFE: f64 = 0.9;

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
    /// Switching functions g_i(t, y) written into g (len n_events). Must not allocate.
    fn switching(&self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
    /// The components of y that [`System::switching`] reads, if only a few: during the
    /// event scan of a step the dense output then evaluates just these, and the other
    /// entries of the y given to `switching` are unspecified. `None` (the default)
    /// evaluates every component.
    fn switching_inputs(&self) -> Option<&[usize]> {
        None
    }
    /// Optional interval version of [`System::switching`], used to skip the interior
    /// event probes of a step that provably cannot change any sign. Given boxes
    /// `lo[j] <= y[j] <= hi[j]` for the components [`System::switching_inputs`] lists
    /// (all when `None`; other entries are unspecified), write bounds `g_lo[i] <= g_i <=
    /// g_hi[i]` that hold for every value `switching` can return (computed in f64) for
    /// any state inside the boxes, and return true. The default returns false (unknown),
    /// which keeps every probe.
    fn switching_range(
        &self,
        _lo: &[f64],
        _hi: &[f64],
        _g_lo: &mut [f64],
        _g_hi: &mut [f64],
    ) -> bool {
        false
    }

    /// Which crossings of g_i to report: +1 rising only, -1 falling only, 0 both.
    fn event_direction(&self, _i: usize) -> i8 {
        0
    }
    /// Called at a located event (index i, direction +1 rising / -1 falling, time t in s,
    /// state y that may be modified). Returns whether to continue or stop. The system may
    /// change its internal phase here (so rhs changes).
    fn on_event(&mut self, _i: usize, _dir: i8, _t: f64, _y: &mut [f64]) -> EventAction {
        EventAction::Stop
    }
}

/// What the integrator does after [`System::on_event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventAction {
    /// Restart from the event state and keep integrating.
    Continue,
    /// End the run with [`Termination::Stopped`].
    Stop,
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
    /// Largest step (s). Keep it below the shortest time between events of one switching
    /// function, otherwise a pair of crossings can fall between two samples.
    pub h_max: f64,
    /// Smallest step, relative: the run ends with `StepTooSmall` when the step would drop
    /// below `h_min * max(1, |t|)` (s). Scaling with |t| keeps the check meaningful when
    /// h approaches the spacing of f64 values near t.
    pub h_min: f64,
    /// Maximum number of attempted (accepted + rejected) steps.
    pub max_steps: u64,
    /// Width of the final root bracket for events (s).
    pub event_tol: f64,
    /// Interior dense-output samples of the switching functions per step, to catch a
    /// function that crosses zero and returns within one step; `None` takes the
    /// method's default ([`Method::default_event_probes`]). Steps whose bounds prove
    /// that no function can reach zero skip them.
    pub event_probes: Option<usize>,
    /// The Runge-Kutta pair.
    pub method: Method,
    /// For [`Method::Dop853`]: clear a step with the bound of the free cubic Hermite
    /// part of the continuous extension (see [`dop853::HERMITE_MARGIN`]) before paying
    /// three stages for the full extension. `false` builds the extension on every step
    /// that has switching functions to scan (for checks and comparisons).
    pub lazy_dense: bool,
}

/// The embedded explicit Runge-Kutta pair of an [`Integrator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Dormand-Prince 5(4) with 4th-order dense output: 6 right-hand sides per step.
    Dopri5,
    /// Dormand-Prince 8(5,3) with 7th-order dense output: 12 right-hand sides per step
    /// (+3 when the dense output is needed). The default: its longer stability reach
    /// along the imaginary axis pays off on the weakly damped surface modes.
    #[default]
    Dop853,
}

impl Method {
    /// Interior event probes per step unless [`Options::event_probes`] says otherwise:
    /// 3 for 5(4) and 15 for 8(5,3). Its steps are about 3 times longer, and a dip of a
    /// switching function that falls between two probes goes unseen, with a depth that
    /// grows like the square of the probe spacing; at h/16 the probes sit more densely
    /// in time than 5(4)'s at h/4. They cost only on steps that the bounds do not clear
    /// (near a switching surface): a few dense evaluations of three components each.
    pub fn default_event_probes(self) -> usize {
        match self {
            Method::Dopri5 => 3,
            Method::Dop853 => 15,
        }
    }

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
            event_probes: None,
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

/// The buffers every method needs, so that stepping never allocates.
#[derive(Debug, Clone)]
struct Core {
    dim: usize,
    /// f at the start of the step (FSAL).
    k1: Vec<f64>,
    /// f at the end of the last attempt (once it is accepted).
    k_end: Vec<f64>,
    /// Stage state.
    ys: Vec<f64>,
    y_new: Vec<f64>,
    y_tmp: Vec<f64>,
    /// Squared scaled local errors of the last attempt.
    err_sq: Vec<f64>,
    dense: Dense,
    loc: EventLocator,
    /// Boxes of the dense output over the last step ([`Dense::range`]).
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Bounds of the switching functions over the last step ([`System::switching_range`]).
    g_lo: Vec<f64>,
    g_hi: Vec<f64>,
    /// Per-component multipliers of `Options::atol` (all 1 by default).
    atol_scale: Vec<f64>,
}

/// One embedded Runge-Kutta pair: its stages, error norm, continuous extension and
/// controller constants. The step loop ([`Integrator::solve`]) is shared.
trait Scheme {
    /// Order of the propagated solution (sets the `hinit` exponent).
    const ORDER: f64;
    /// PI term of the controller (0 for pure I control).
    const BETA: f64;
    /// Controller exponent on the error norm.
    const EXPO1: f64;
    /// Largest step reduction, as 1 / (smallest ratio).
    const FACC1: f64;
    /// Largest step growth, as 1 / (largest ratio).
    const FACC2: f64;
    /// Right-hand sides per attempt, accepted or not.
    const RHS_PER_ATTEMPT: u64;
    /// Right-hand sides of [`Scheme::finish_accepted`].
    const RHS_PER_ACCEPT: u64;
    /// Right-hand sides of [`Scheme::build_dense`].
    const DENSE_RHS: u64;
    /// Coefficients after `r2` of the full continuous extension.
    const DEPTH: usize;

    /// One trial step of size h (s) from (t, y), with `k1` = f(t, y) in place: leaves
    /// the new state in `y_new` and returns the error norm (accept when <= 1).
    fn attempt<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        opts: &Options,
    ) -> f64;
    /// After acceptance: f(t_new, y_new) into `k_end`, unless `attempt` left it there.
    fn finish_accepted<S: System>(&mut self, c: &mut Core, sys: &S, t_new: f64);
    /// The full continuous extension of the accepted step [t, t_new] of size h (s),
    /// from the step's initial state y.
    fn build_dense<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        t_new: f64,
        h: f64,
        y: &[f64],
    );
    /// The extension for the listed components only, as cheaply as the method allows
    /// (other components keep stale values). Returns whether it is the full extension
    /// (true) or only its cubic Hermite part (false).
    fn build_dense_components(
        &mut self,
        c: &mut Core,
        t: f64,
        t_new: f64,
        h: f64,
        y: &[f64],
        comps: &[usize],
    ) -> bool;
    /// Whether the extra stages of the last [`Scheme::build_dense`] were finite.
    fn dense_is_finite(&self, _c: &Core) -> bool {
        true
    }
}

/// An adaptive integrator owning all work buffers of both methods, so that stepping
/// never allocates. The method is chosen per call by [`Options::method`].
#[derive(Debug, Clone)]
pub struct Integrator {
    core: Core,
    dopri5: dopri5::Dopri5,
    dop853: dop853::Dop853,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Integrator {
    /// Integrator for systems of dimension `dim` with `n_events` switching functions.
    pub fn new(dim: usize, n_events: usize) -> Self {
        let z = || vec![0.0; dim];
        Integrator {
            core: Core {
                dim,
                k1: z(),
                k_end: z(),
                ys: z(),
                y_new: z(),
                y_tmp: z(),
                err_sq: z(),
                dense: Dense::new(dim, 3),
                loc: EventLocator::new(n_events),
                lo: z(),
                hi: z(),
                g_lo: vec![0.0; n_events],
                g_hi: vec![0.0; n_events],
                atol_scale: vec![1.0; dim],
            },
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
            Method::Dopri5 => solve_with(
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
            Method::Dop853 => solve_with(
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

/// The step loop of every method.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solve_with<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &mut S,
    t0: f64,
    y: &mut [f64],
    t_end: f64,
    opts: &Options,
    events: &mut Vec<Event>,
    sample_dt: Option<f64>,
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Outcome {
    assert!(
        y.len() == c.dim && sys.dim() == c.dim,
        "state dimension mismatch"
    );
    assert_eq!(
        sys.n_events(),
        c.loc.len(),
        "switching function count mismatch"
    );
    assert!(
        t0.is_finite() && t_end.is_finite() && t_end >= t0,
        "need t0 <= t_end"
    );
    events.clear();
    let mut stats = Stats::default();
    let out = |t, termination, stats| Outcome {
        t,
        termination,
        stats,
    };
    let mut sampler = sample_dt.map(|dt| {
        assert!(dt > 0.0 && dt.is_finite(), "sample_dt must be positive");
        let limit = t_end + 4.0 * f64::EPSILON * t_end.abs().max(1.0);
        Sampler {
            t0,
            dt,
            k: 0,
            t_end,
            limit,
        }
    });
    if !all_finite(y) {
        return out(t0, Termination::NonFinite { t: t0 }, stats);
    }
    if let Some(s) = sampler.as_mut() {
        observer(t0, y);
        s.k = 1;
    }
    sys.rhs(t0, y, &mut c.k1);
    stats.rhs_calls += 1;
    if !all_finite(&c.k1) {
        return out(t0, Termination::NonFinite { t: t0 }, stats);
    }
    if t_end == t0 {
        return out(t0, Termination::ReachedEnd, stats);
    }
    let n_ev = c.loc.len();
    if n_ev > 0 {
        for i in 0..n_ev {
            c.loc.set_direction(i, sys.event_direction(i));
        }
        let yr: &[f64] = y;
        c.loc.start(|g| sys.switching(t0, yr, g));
    }
    let h_max = opts.h_max.min(t_end - t0);
    let mut h = match opts.h0 {
        Some(h0) => h0.abs().min(h_max),
        None => hinit::<M, S>(c, sys, t0, y, opts, h_max, &mut stats),
    };
    let mut t = t0;
    let mut facold: f64 = 1e-4;
    let mut reject = false;
    loop {
        if t >= t_end {
            return out(t, Termination::ReachedEnd, stats);
        }
        if stats.accepted + stats.rejected >= opts.max_steps {
            return out(t, Termination::MaxSteps { t }, stats);
        }
        // Stretching by up to 1% avoids a sliver of a last step (as dopri5.f does).
        let last = t + 1.01 * h >= t_end;
        let t_new = if last { t_end } else { t + h };
        if !last && (h < opts.h_min * t.abs().max(1.0) || h.is_nan()) {
            return out(t, Termination::StepTooSmall { t, h }, stats);
        }
        // Use the representable step so that t + h lands exactly on t_new.
        h = t_new - t;
        let err = m.attempt(c, sys, t, h, y, opts);
        stats.rhs_calls += M::RHS_PER_ATTEMPT;
        if !err.is_finite() || !all_finite(&c.y_new) {
            return out(t, Termination::NonFinite { t }, stats);
        }
        let fac11 = err.powf(M::EXPO1);
        if err > 1.0 {
            stats.rejected += 1;
            h /= M::FACC1.min(fac11 / SAFE);
            reject = true;
            continue;
        }
        m.finish_accepted(c, sys, t_new);
        stats.rhs_calls += M::RHS_PER_ACCEPT;
        if M::RHS_PER_ACCEPT > 0 && !all_finite(&c.k_end) {
            return out(t, Termination::NonFinite { t }, stats);
        }
        stats.accepted += 1;
        let fac = if M::BETA == 0.0 {
            fac11 / SAFE
        } else {
            fac11 / facold.powf(M::BETA) / SAFE
        };
        let fac = M::FACC2.max(M::FACC1.min(fac));
        let mut h_next = (h / fac).min(h_max);
        facold = err.max(1e-4);
        if reject {
            h_next = h_next.min(h);
        }
        reject = false;
        // Without a sampler, the dense output is read only by the event scan, which
        // needs just the switching inputs (3 of N + 4 components for the drill
        // string); the rest is built only if the scan needs it.
        let inputs = sys.switching_inputs();
        let mut partial = false;
        let mut complete = true;
        match (n_ev > 0, sampler.is_some(), inputs) {
            // Nothing reads the extension.
            (false, false, _) => {}
            (true, false, Some(comps)) if M::DENSE_RHS == 0 || opts.lazy_dense => {
                complete = m.build_dense_components(c, t, t_new, h, y, comps);
                partial = true;
            }
            _ => {
                if !full_dense(m, c, sys, (t, t_new, h), y, &mut stats) {
                    return out(t, Termination::NonFinite { t }, stats);
                }
            }
        }

        let n_hits = if n_ev > 0 {
            // Interior probes can only see a sign change if some g_i can reach the other
            // side of its reference inside the step. When the bounds prove it cannot
            // (and no function is disarmed, so no probe could re-arm one), the scan
            // with only the end sample gives the identical result.
            let sr: &S = sys;
            let quiet = |c: &mut Core, margin: f64, probes_wanted: bool| {
                c.dense.range(inputs, margin, &mut c.lo, &mut c.hi);
                probes_wanted
                    && sr.switching_range(&c.lo, &c.hi, &mut c.g_lo, &mut c.g_hi)
                    && c.loc.provably_quiet(&c.g_lo, &c.g_hi)
            };
            let wanted = opts
                .event_probes
                .unwrap_or_else(|| opts.method.default_event_probes());
            let mut probes = wanted;
            if complete {
                if quiet(c, 0.0, wanted > 0) {
                    probes = 0;
                }
            } else if quiet(c, dop853::HERMITE_MARGIN, true) {
                // Cleared by the Hermite bound: the end sample is y_new itself, which
                // the incomplete extension returns exactly (theta = 1).
                probes = 0;
            } else {
                if !full_dense(m, c, sys, (t, t_new, h), y, &mut stats) {
                    return out(t, Termination::NonFinite { t }, stats);
                }
                partial = false;
                if quiet(c, 0.0, wanted > 0) {
                    probes = 0;
                }
            }
            let (dense, buf) = (&c.dense, &mut c.y_tmp);
            let mut eval = |ts: f64, g: &mut [f64]| {
                match inputs {
                    Some(comps) => dense.eval_components(ts, buf, comps),
                    None => dense.eval(ts, buf),
                }
                sr.switching(ts, buf, g);
            };
            c.loc.scan(t, t_new, probes, opts.event_tol, &mut eval)
        } else {
            0
        };
        if n_hits > 0 {
            let t_star = c.loc.hit(0).t;
            if partial {
                // y still holds the step's initial state here. (An incomplete
                // extension never reaches this point: a hit means it was not cleared,
                // and then the full one was built above.)
                if !full_dense(m, c, sys, (t, t_new, h), y, &mut stats) {
                    return out(t, Termination::NonFinite { t }, stats);
                }
            }
            if let Some(s) = sampler.as_mut() {
                s.emit(t_star, &c.dense, &mut c.y_tmp, observer);
            }
            c.dense.eval(t_star, y);
            for k in 0..n_hits {
                let hit = c.loc.hit(k);
                let action = sys.on_event(hit.index, hit.direction, t_star, y);
                events.push(Event {
                    index: hit.index,
                    direction: hit.direction,
                    t: t_star,
                });
                stats.events += 1;
                if action == EventAction::Stop {
                    return out(t_star, Termination::Stopped, stats);
                }
            }
            t = t_star;
            // Fresh FSAL stage: on_event may have changed the state or the phase of rhs.
            sys.rhs(t, y, &mut c.k1);
            stats.rhs_calls += 1;
            if !all_finite(y) || !all_finite(&c.k1) {
                return out(t, Termination::NonFinite { t }, stats);
            }
            let yr: &[f64] = y;
            c.loc.restart(|g| sys.switching(t, yr, g), n_hits);
            // The dynamics past the event are unknown to the controller; do not grow.
            h = h_next.min(h);
            continue;
        }
        if let Some(s) = sampler.as_mut() {
            s.emit(t_new, &c.dense, &mut c.y_tmp, observer);
        }
        y.copy_from_slice(&c.y_new);
        std::mem::swap(&mut c.k1, &mut c.k_end);
        t = t_new;
        h = h_next;
    }
}

/// Builds the full continuous extension of the accepted step `(t, t_new, h)` (s) from
/// its initial state y and counts its right-hand sides; false when its extra stages are
/// not finite.
#[inline(always)]
fn full_dense<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &S,
    (t, t_new, h): (f64, f64, f64),
    y: &[f64],
    stats: &mut Stats,
) -> bool {
    m.build_dense(c, sys, t, t_new, h, y);
    stats.rhs_calls += M::DENSE_RHS;
    m.dense_is_finite(c)
}

/// Hairer's `hinit`: an explicit Euler step probes the second derivative so that the
/// first step's local error is about the tolerance. Needs k1 = f(t, y); costs one rhs
/// call (into `k_end`, free at this point).
fn hinit<M: Scheme, S: System>(
    c: &mut Core,
    sys: &S,
    t: f64,
    y: &[f64],
    opts: &Options,
    h_max: f64,
    stats: &mut Stats,
) -> f64 {
    let n = c.dim;
    let inv_n = 1.0 / n.max(1) as f64;
    let scale = &c.atol_scale;
    let sk = |i: usize| opts.atol * scale[i] + opts.rtol * y[i].abs();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
        dnf += (c.k1[i] / sk(i)).powi(2) * inv_n;
        dny += (y[i] / sk(i)).powi(2) * inv_n;
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    for i in 0..n {
        c.ys[i] = y[i] + h * c.k1[i];
    }
    sys.rhs(t + h, &c.ys, &mut c.k_end);
    stats.rhs_calls += 1;
    let mut der2 = 0.0;
    for i in 0..n {
        der2 += ((c.k_end[i] - c.k1[i]) / sk(i)).powi(2) * inv_n;
    }
    let der12 = (der2.sqrt() / h).max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / M::ORDER)
    };
    let h = (100.0 * h).min(h1).min(h_max);
    // A non-finite probe (e.g. rhs undefined past t) must not poison the run.
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1e-6f64.min(h_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const METHODS: [Method; 2] = [Method::Dopri5, Method::Dop853];

    const G: f64 = 9.81;

    /// Closure-defined test system; with `events` it has g = y[0] and always continues.
    struct Fs<F> {
        n: usize,
        events: bool,
        f: F,
    }
    impl<F: Fn(f64, &[f64], &mut [f64])> System for Fs<F> {
        fn dim(&self) -> usize {
            self.n
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            (self.f)(t, y, dy)
        }
        fn n_events(&self) -> usize {
            usize::from(self.events)
        }
        fn switching(&self, _t: f64, y: &[f64], g: &mut [f64]) {
            g[0] = y[0];
        }
        fn on_event(&mut self, _i: usize, _d: i8, _t: f64, _y: &mut [f64]) -> EventAction {
            EventAction::Continue
        }
    }
    fn fs<F: Fn(f64, &[f64], &mut [f64])>(n: usize, events: bool, f: F) -> Fs<F> {
        Fs { n, events, f }
    }
    fn osc() -> impl System {
        fs(2, false, |_, y, d| {
            d[0] = y[1];
            d[1] = -y[0];
        })
    }
    fn decay() -> impl System {
        fs(1, false, |_, y, d| d[0] = -y[0])
    }
    /// y' = 2(t-1), g = y: y = (t-1)^2 + y(0) - 1 touches or dips just below zero.
    fn graze() -> impl System {
        fs(1, true, |t, _, d| d[0] = 2.0 * (t - 1.0))
    }

    struct Ball {
        e: f64,
        dir: i8,
        stop: bool,
    }
    impl System for Ball {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -G;
        }
        fn n_events(&self) -> usize {
            1
        }
        fn switching(&self, _t: f64, y: &[f64], g: &mut [f64]) {
            g[0] = y[0];
        }
        fn event_direction(&self, _i: usize) -> i8 {
            self.dir
        }
        fn on_event(&mut self, _i: usize, _d: i8, _t: f64, y: &mut [f64]) -> EventAction {
            y[1] *= -self.e;
            if self.stop {
                EventAction::Stop
            } else {
                EventAction::Continue
            }
        }
    }

    type Samples = Vec<(f64, f64)>;

    /// Solve from t = 0 to t1 on y; returns outcome, events and (t, y[0]) samples.
    fn run<S: System>(
        sys: &mut S,
        y: &mut [f64],
        t1: f64,
        o: &Options,
        dt: Option<f64>,
    ) -> (Outcome, Vec<Event>, Samples) {
        let mut s = Integrator::new(sys.dim(), sys.n_events());
        let (mut ev, mut smp) = (Vec::new(), Vec::new());
        let r = s.solve(sys, 0.0, y, t1, o, &mut ev, dt, &mut |t, y| {
            smp.push((t, y[0]))
        });
        (r, ev, smp)
    }

    fn tol(rtol: f64) -> Options {
        let atol = rtol;
        Options {
            rtol,
            atol,
            ..Options::default()
        }
    }

    fn ball(e: f64, dir: i8, stop: bool) -> Ball {
        Ball { e, dir, stop }
    }

    /// First impact time (s) of the ball dropped from 1 m.
    fn t1() -> f64 {
        (2.0 / G).sqrt()
    }

    #[test]
    fn harmonic_oscillator_accuracy_and_convergence() {
        for method in METHODS {
            let mut errs = Vec::new();
            for rtol in [1e-6, 1e-8, 1e-10] {
                let mut y = [1.0, 0.0];
                let (r, _, _) = run(
                    &mut osc(),
                    &mut y,
                    20.0,
                    &Options {
                        method,
                        ..tol(rtol)
                    },
                    None,
                );
                assert_eq!((r.termination, r.t), (Termination::ReachedEnd, 20.0));
                errs.push((y[0] - 20f64.cos()).abs().max((y[1] + 20f64.sin()).abs()));
            }
            assert!(errs[2] < 1e-8, "{errs:?}");
            assert!(errs[0] > errs[1] && errs[1] > errs[2], "{errs:?}");
        }
    }

    #[test]
    fn exponential_decay_and_dense_samples() {
        for method in METHODS {
            let mut y = [1.0];
            let (r, _, smp) = run(
                &mut decay(),
                &mut y,
                5.0,
                &Options {
                    method,
                    ..tol(1e-10)
                },
                Some(0.1),
            );
            assert_eq!(r.termination, Termination::ReachedEnd);
            assert!((y[0] - (-5f64).exp()).abs() < 1e-10);
            assert_eq!(smp.len(), 51);
            for (k, &(t, v)) in smp.iter().enumerate() {
                assert_eq!(t, k as f64 * 0.1, "sample times must be exact");
                assert!((v - (-t).exp()).abs() < 1e-8, "t={t}: {}", v - (-t).exp());
            }
            let st = r.stats;
            // 5(4): six per attempt; 8(5,3): eleven per attempt, one per accepted step,
            // three for the dense output (on every step: the sampler reads it).
            let want = match method {
                Method::Dopri5 => 2 + 6 * (st.accepted + st.rejected),
                Method::Dop853 => 2 + 11 * (st.accepted + st.rejected) + 4 * st.accepted,
            };
            assert_eq!(st.rhs_calls, want);
        }
    }

    /// One accepted step of size h of y' = -y from y = 1 with `method`; returns the
    /// full continuous extension and the new state.
    fn one_step(method: Method, h: f64) -> (Dense, f64) {
        let (mut s, sys) = (Integrator::new(1, 0), decay());
        let opts = Options::default();
        let y0 = [1.0];
        let c = &mut s.core;
        sys.rhs(0.0, &y0, &mut c.k1);
        match method {
            Method::Dopri5 => {
                s.dopri5.attempt(c, &sys, 0.0, h, &y0, &opts);
                s.dopri5.finish_accepted(c, &sys, h);
                s.dopri5.build_dense(c, &sys, 0.0, h, h, &y0);
            }
            Method::Dop853 => {
                s.dop853.attempt(c, &sys, 0.0, h, &y0, &opts);
                s.dop853.finish_accepted(c, &sys, h);
                s.dop853.build_dense(c, &sys, 0.0, h, h, &y0);
            }
        }
        (c.dense.clone(), c.y_new[0])
    }

    /// Both extensions return the step's ends bit for bit and have their local order:
    /// O(h^5) for 5(4) (halving h divides the error by ~32), O(h^8) for 8(5,3) (~256).
    #[test]
    fn dense_output_exact_at_ends_and_of_its_order() {
        for (method, hs, ratio) in [
            (Method::Dopri5, [0.4, 0.2, 0.1], 20.0),
            (Method::Dop853, [1.6, 0.8, 0.4], 150.0),
        ] {
            let mut errs = Vec::new();
            for h in hs {
                let (d, y_new) = one_step(method, h);
                let mut o = [0.0];
                d.eval(0.0, &mut o);
                assert_eq!(o[0], 1.0);
                d.eval(h, &mut o);
                assert_eq!(o[0], y_new);
                let mut e: f64 = 0.0;
                for th in [0.2, 0.4, 0.6, 0.8] {
                    d.eval(th * h, &mut o);
                    e = e.max((o[0] - (-th * h).exp()).abs());
                }
                errs.push(e);
            }
            assert!(
                errs[0] / errs[1] > ratio && errs[1] / errs[2] > ratio,
                "{method:?}: {errs:?}"
            );
        }
    }

    /// 8(5,3) converges with order 8 on the oscillator at fixed steps (errors fall by
    /// ~256 per halving), 5(4) with order 5 (~32): checks the tableaux as used.
    #[test]
    fn fixed_step_orders() {
        for (method, ratio, steps) in [(Method::Dopri5, 25.0, 20), (Method::Dop853, 180.0, 4)] {
            let mut errs = Vec::new();
            for k in [1, 2, 4] {
                let n_steps = steps * k;
                let h = 4.0 / n_steps as f64;
                let sys = osc();
                let mut s = Integrator::new(2, 0);
                let opts = Options::default();
                let mut y = [1.0, 0.0];
                let mut t = 0.0;
                for _ in 0..n_steps {
                    let c = &mut s.core;
                    sys.rhs(t, &y, &mut c.k1);
                    match method {
                        Method::Dopri5 => {
                            s.dopri5.attempt(c, &sys, t, h, &y, &opts);
                        }
                        Method::Dop853 => {
                            s.dop853.attempt(c, &sys, t, h, &y, &opts);
                        }
                    }
                    y.copy_from_slice(&c.y_new);
                    t += h;
                }
                errs.push((y[0] - t.cos()).abs().max((y[1] + t.sin()).abs()));
            }
            assert!(
                errs[0] / errs[1] > ratio && errs[1] / errs[2] > ratio,
                "{method:?}: {errs:?}"
            );
        }
    }

    #[test]
    fn bouncing_ball_impact_times() {
        for method in METHODS {
            let mut y = [1.0, 0.0];
            let t_end = t1() * (1.0 + 1.6 + 1.28) - 0.01; // just before the third impact
            let (r, ev, _) = run(
                &mut ball(0.8, -1, false),
                &mut y,
                t_end,
                &Options {
                    method,
                    ..Options::default()
                },
                None,
            );
            assert_eq!(r.termination, Termination::ReachedEnd);
            assert_eq!((ev.len(), r.stats.events), (2, 2));
            assert!((ev[0].t - t1()).abs() <= 1e-12, "{}", ev[0].t - t1());
            assert!(
                (ev[1].t - 2.6 * t1()).abs() <= 1e-10,
                "{}",
                ev[1].t - 2.6 * t1()
            );
            assert!(ev.iter().all(|e| e.direction == -1 && e.index == 0));
        }
    }

    #[test]
    fn disarm_prevents_refire_elastic_ball() {
        for method in METHODS {
            // Both directions reported, so a re-fire at the restart point would show up.
            let mut y = [1.0, 0.0];
            let o = Options {
                method,
                ..Options::default()
            };
            let (r, ev, _) = run(&mut ball(1.0, 0, false), &mut y, 20.0 * t1(), &o, None);
            assert_eq!(r.termination, Termination::ReachedEnd);
            assert_eq!(ev.len(), 10, "{ev:?}");
            for (k, e) in ev.iter().enumerate() {
                let exact = (2 * k + 1) as f64 * t1();
                assert!((e.t - exact).abs() < 1e-10, "bounce {k}: {}", e.t - exact);
            }
        }
    }

    #[test]
    fn grazing_touch_is_silent() {
        for method in METHODS {
            let mut y = [1.0];
            let (r, ev, _) = run(
                &mut graze(),
                &mut y,
                3.0,
                &Options {
                    method,
                    ..Options::default()
                },
                None,
            );
            assert_eq!(r.termination, Termination::ReachedEnd);
            assert!(ev.is_empty(), "{ev:?}");
            assert!(r.stats.accepted + r.stats.rejected < 50, "{:?}", r.stats);
            assert!((y[0] - 4.0).abs() < 1e-12);
        }
    }

    #[test]
    fn grazing_just_below_zero_does_not_chatter() {
        for method in METHODS {
            // y = (t-1)^2 - 1e-14; steps of 0.25 put a step end inside the dip at t = 1.
            let o = Options {
                h0: Some(0.25),
                h_max: 0.25,
                method,
                ..Options::default()
            };
            let mut y = [1.0 - 1e-14];
            let (r, ev, _) = run(&mut graze(), &mut y, 3.0, &o, None);
            assert_eq!(r.termination, Termination::ReachedEnd);
            assert!(!ev.is_empty() && ev.len() <= 2, "{ev:?}");
            assert!(r.stats.accepted < 100, "{:?}", r.stats);
        }
    }

    /// Delegates to `S` (whose g_0 is y[0]), adds the exact interval version of that
    /// switching function when `ranged`, and counts the switching evaluations.
    struct Ranged<S> {
        sys: S,
        ranged: bool,
        evals: std::cell::Cell<u64>,
    }
    impl<S: System> System for Ranged<S> {
        fn dim(&self) -> usize {
            self.sys.dim()
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            self.sys.rhs(t, y, dy)
        }
        fn n_events(&self) -> usize {
            self.sys.n_events()
        }
        fn switching(&self, t: f64, y: &[f64], g: &mut [f64]) {
            self.evals.set(self.evals.get() + 1);
            self.sys.switching(t, y, g)
        }
        fn switching_range(&self, lo: &[f64], hi: &[f64], gl: &mut [f64], gh: &mut [f64]) -> bool {
            (gl[0], gh[0]) = (lo[0], hi[0]);
            self.ranged
        }
        fn event_direction(&self, i: usize) -> i8 {
            self.sys.event_direction(i)
        }
        fn on_event(&mut self, i: usize, d: i8, t: f64, y: &mut [f64]) -> EventAction {
            self.sys.on_event(i, d, t, y)
        }
    }

    /// Skipping the probes of provably quiet steps must not change a single bit: same
    /// events, same final state, same work, with fewer switching evaluations.
    #[test]
    fn skipping_quiet_probes_changes_nothing() {
        for method in METHODS {
            let graze_o = Options {
                h0: Some(0.25),
                h_max: 0.25,
                method,
                ..Options::default()
            };
            let dip_o = Options {
                h_max: 0.5,
                method,
                ..Options::default()
            };
            let cases: Vec<(u8, Vec<f64>, Options, f64)> = vec![
                (
                    0,
                    vec![10.0, 0.0],
                    Options {
                        method,
                        ..tol(1e-10)
                    },
                    12.0,
                ), // elastic ball, many impacts
                (
                    1,
                    vec![10.0, 3.0],
                    Options {
                        method,
                        ..tol(1e-7)
                    },
                    8.0,
                ), // inelastic ball, rising only
                (2, vec![1.0 - 1e-14], graze_o, 3.0), // grazing just below zero
                (
                    2,
                    vec![1.0],
                    Options {
                        method,
                        ..Options::default()
                    },
                    3.0,
                ), // grazing touch
                (2, vec![1.0 - 0.01], dip_o, 3.0),    // a dip through zero inside a step
            ];
            for (k, (which, y0, o, t1)) in cases.into_iter().enumerate() {
                let go = |ranged: bool| {
                    let mut y = y0.clone();
                    let (r, ev, evals) = match which {
                        0 | 1 => {
                            let b = if which == 0 {
                                ball(1.0, 0, false)
                            } else {
                                ball(0.8, -1, false)
                            };
                            let mut s = Ranged {
                                sys: b,
                                ranged,
                                evals: Default::default(),
                            };
                            let (r, ev, _) = run(&mut s, &mut y, t1, &o, None);
                            (r, ev, s.evals.get())
                        }
                        _ => {
                            let mut s = Ranged {
                                sys: graze(),
                                ranged,
                                evals: Default::default(),
                            };
                            let (r, ev, _) = run(&mut s, &mut y, t1, &o, None);
                            (r, ev, s.evals.get())
                        }
                    };
                    let bits: Vec<u64> = y.iter().map(|v| v.to_bits()).collect();
                    let evb: Vec<(usize, i8, u64)> = ev
                        .iter()
                        .map(|e| (e.index, e.direction, e.t.to_bits()))
                        .collect();
                    (r.t.to_bits(), r.stats, bits, evb, evals)
                };
                let (full, skip) = (go(false), go(true));
                assert_eq!(full.0, skip.0, "case {k}");
                assert_eq!(full.1, skip.1, "case {k}");
                assert_eq!(full.2, skip.2, "case {k}");
                assert_eq!(full.3, skip.3, "case {k}");
                assert!(
                    skip.4 < full.4,
                    "case {k}: no probe was skipped ({} vs {})",
                    skip.4,
                    full.4
                );
            }
        }
    }

    /// The boxes of `Dense::range` contain every value the dense output evaluates to,
    /// at the ends, at the probe times the locator uses and at many other times, for
    /// coefficients of mixed sizes and signs (including strong cancellation).
    #[test]
    fn dense_range_contains_every_evaluated_value() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let n = 8;
        let mut d = Dense::new(n, 3);
        let (mut lo, mut hi, mut out) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for trial in 0..2000 {
            let t0 = [0.0, 1e-7, 12.345, 99.99][trial % 4];
            let h = 10f64.powf(-6.0 * rnd().abs()) * 0.3;
            d.t0 = t0;
            d.t1 = t0 + h;
            for i in 0..n {
                let big = 10f64.powi((rnd() * 8.0) as i32);
                let small = 10f64.powi((rnd() * 8.0) as i32);
                let y0 = if i % 2 == 0 { big * rnd() } else { 0.0 };
                let y1 = y0 + small * rnd();
                d.y0[i] = y0;
                d.y1[i] = y1;
                d.r2[i] = y1 - y0;
                for (j, f) in [3.0, 5.0, 2.0, 7.0, 4.0, 9.0].into_iter().enumerate() {
                    d.r[j][i] = small * rnd() * f;
                }
            }
            // Both methods' depths, and the Hermite part alone.
            d.depth = [3, 6, 2][trial % 3];
            d.range(None, 0.0, &mut lo, &mut hi);
            let h_step = d.t1 - d.t0;
            let mut check = |t: f64| {
                d.eval(t, &mut out);
                for i in 0..n {
                    assert!(
                        lo[i] <= out[i] && out[i] <= hi[i],
                        "trial {trial} i {i} t {t}"
                    );
                }
                d.eval_components(t, &mut out, &[0, 3, 5]);
                for i in [0, 3, 5] {
                    assert!(
                        lo[i] <= out[i] && out[i] <= hi[i],
                        "trial {trial} i {i} t {t}"
                    );
                }
            };
            for m in 0..=64 {
                check(d.t0 + h_step * (m as f64 / 64.0));
            }
            for m in 1..=3 {
                check(d.t0 + h_step * (m as f64 / 4.0));
            }
            check(d.t1);
        }
    }

    #[test]
    fn blowup_ends_cleanly_near_singularity() {
        for method in METHODS {
            let mut y = [1.0];
            let mut sys = fs(1, false, |_, y, d| d[0] = y[0] * y[0]);
            let (r, _, _) = run(
                &mut sys,
                &mut y,
                2.0,
                &Options {
                    method,
                    ..Options::default()
                },
                None,
            );
            match r.termination {
                Termination::NonFinite { t } | Termination::StepTooSmall { t, .. } => {
                    assert!((t - 1.0).abs() < 1e-6 && t == r.t, "t = {t}")
                }
                other => panic!("unexpected {other:?}"),
            }
            assert!(y[0].is_finite());
        }
    }

    #[test]
    fn nan_in_rhs_is_reported_not_panicked() {
        for method in METHODS {
            let mut sqrt = fs(1, false, |t, _, d| d[0] = (0.5 - t).sqrt());
            let mut y = [0.0];
            let (r, _, _) = run(
                &mut sqrt,
                &mut y,
                1.0,
                &Options {
                    method,
                    ..Options::default()
                },
                None,
            );
            let ok = matches!(r.termination, Termination::NonFinite { t } if t <= 0.5);
            assert!(ok && y[0].is_finite(), "{r:?}");
        }
    }

    #[test]
    fn atol_scale_is_per_component() {
        for method in METHODS {
            // y0 ~ 1 is controlled by atol = 1e-6; the faster y1 ~ 1e-9 sits far below atol
            // and is uncontrolled, unless its atol is scaled down to 1e-18.
            let sys = || {
                fs(2, false, |_, y, d| {
                    d[0] = -y[0];
                    d[1] = -3.0 * y[1];
                })
            };
            let o = Options {
                rtol: 1e-14,
                atol: 1e-6,
                method,
                ..Options::default()
            };
            let mut solver = Integrator::new(2, 0);
            let run = |s: &mut Integrator| {
                let mut y = [1.0, 1e-9];
                let (mut ev, mut obs) = (Vec::new(), |_: f64, _: &[f64]| {});
                let r = s.solve(&mut sys(), 0.0, &mut y, 1.0, &o, &mut ev, None, &mut obs);
                let e1 = ((y[1] - 1e-9 * (-3f64).exp()) / 1e-9).abs();
                (r.stats.accepted, e1)
            };
            let (steps_plain, e1_plain) = run(&mut solver);
            solver.set_atol_scale(Some(&[1.0, 1e-12]));
            let (steps_scaled, e1) = run(&mut solver);
            assert!(
                steps_scaled > 2 * steps_plain,
                "{steps_scaled} vs {steps_plain}"
            );
            assert!(e1 < 1e-8 && e1 < 1e-3 * e1_plain, "{e1} vs {e1_plain}");
            solver.set_atol_scale(None);
            assert_eq!(run(&mut solver), (steps_plain, e1_plain));
        }
    }

    #[test]
    fn max_steps_is_reported() {
        for method in METHODS {
            let mut y = [1.0, 0.0];
            let o = Options {
                max_steps: 5,
                method,
                ..Options::default()
            };
            let (r, _, _) = run(&mut osc(), &mut y, 20.0, &o, None);
            let ok = matches!(r.termination, Termination::MaxSteps { t } if t < 20.0);
            assert!(ok && r.stats.accepted + r.stats.rejected == 5, "{r:?}");
        }
    }

    #[test]
    fn stop_action_ends_at_event_and_samples_up_to_it() {
        for method in METHODS {
            let mut y = [1.0, 0.0];
            let o = Options {
                method,
                ..Options::default()
            };
            let (r, ev, smp) = run(&mut ball(0.8, -1, true), &mut y, 10.0, &o, Some(0.1));
            assert_eq!(r.termination, Termination::Stopped);
            assert_eq!((ev.len(), r.t), (1, ev[0].t));
            assert!((r.t - t1()).abs() <= 1e-12);
            assert!(
                y[0].abs() < 1e-9 && y[1] > 0.0,
                "on_event's state is returned: {y:?}"
            );
            assert_eq!(smp.len(), 5); // t = 0.0 ..= 0.4 < 0.4515
        }
    }

    #[test]
    fn observer_samples_exact_times_across_events() {
        for method in METHODS {
            let mut y = [1.0, 0.0];
            let o = Options {
                method,
                ..Options::default()
            };
            let (r, ev, smp) = run(&mut ball(0.8, -1, false), &mut y, 1.5, &o, Some(0.01));
            assert_eq!((r.termination, ev.len()), (Termination::ReachedEnd, 2));
            assert_eq!(smp.len(), 151);
            let (ta, tb) = (t1(), 2.6 * t1());
            for (k, &(t, h)) in smp.iter().enumerate() {
                assert_eq!(t, k as f64 * 0.01);
                let exact = if t <= ta {
                    1.0 - 0.5 * G * t * t
                } else if t <= tb {
                    0.8 * G * ta * (t - ta) - 0.5 * G * (t - ta).powi(2)
                } else {
                    continue;
                };
                assert!((h - exact).abs() < 1e-8, "t={t}: {}", h - exact);
            }
        }
    }
}
