//! The [`Integrator`]: the work buffers of both methods and the entry point
//! [`Integrator::solve`].

use super::simd::wide_vectors;
use super::step_loop::{self, Core};
use super::{dop853, dopri5, Event, Options, Outcome, Pair, System};

/// One run of [`Integrator::solve`]: where it starts and ends, its settings, and the
/// caller's buffers for the state, the events and the samples.
pub struct SolveRequest<'a> {
    /// Start time (s), finite.
    pub t0: f64,
    /// The initial state on entry, the final state on return (length `dim`).
    pub y: &'a mut [f64],
    /// End time (s), finite and `>= t0`.
    pub t_end: f64,
    /// Tolerances, step limits and the method.
    pub opts: &'a Options,
    /// Receives every located event (a Vec the caller owns and reuses; it is cleared at
    /// start).
    pub events: &'a mut Vec<Event>,
    /// Sample spacing (s, > 0) for `observer`, or `None` for no samples.
    pub sample_dt: Option<f64>,
    /// The origin of the sample grid (s): samples fall at `sample_origin + k sample_dt`
    /// within `[t0, t_end]` (`t0` itself included only when it is on the grid). Runs
    /// that start their own grid pass `t0`.
    pub sample_origin: f64,
    /// Called as `observer(t_k, y(t_k))` at the sample times (see
    /// [`Integrator::solve`]); never called when `sample_dt` is `None`.
    pub observer: &'a mut dyn FnMut(f64, &[f64]),
}

/// An adaptive integrator owning all work buffers of both methods, so that stepping
/// never allocates. The Runge-Kutta pair is chosen per call by [`Options::pair`].
#[derive(Debug, Clone)]
pub struct Integrator {
    pub(super) core: Core,
    pub(super) dopri5: dopri5::Dopri5,
    pub(super) dop853: dop853::Dop853,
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

    /// Integrates `req.y` in place from `req.t0` to `req.t_end` (s) with
    /// `req.opts.pair`. Every located event is pushed to `req.events`. If
    /// `req.sample_dt` is Some(dt) (s), `req.observer(t_k, y(t_k))` is called for
    /// t_k = t0 + k*dt up to t_end (or up to the stop time), computed from the dense
    /// output, never by stepping to the sample times.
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
    /// by `tests/simulate_bits.rs`). [`super::set_wide_vectors`] turns the dispatch off.
    pub fn solve<S: System>(&mut self, sys: &mut S, req: SolveRequest<'_>) -> Outcome {
        #[cfg(target_arch = "x86_64")]
        if wide_vectors() {
            // SAFETY: the CPU supports AVX and AVX2 (checked just above).
            return unsafe { self.solve_avx2(sys, req) };
        }
        self.solve_method(sys, req)
    }

    /// [`Integrator::solve`] compiled for AVX2 (no FMA).
    ///
    /// # Safety
    /// The CPU must support AVX and AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2")]
    unsafe fn solve_avx2<S: System>(&mut self, sys: &mut S, req: SolveRequest<'_>) -> Outcome {
        self.solve_method(sys, req)
    }

    #[inline(always)]
    fn solve_method<S: System>(&mut self, sys: &mut S, req: SolveRequest<'_>) -> Outcome {
        let core = &mut self.core;
        match req.opts.pair {
            Pair::Dopri5 => step_loop::solve_with(&mut self.dopri5, core, sys, req),
            Pair::Dop853 => step_loop::solve_with(&mut self.dop853, core, sys, req),
        }
    }
}
