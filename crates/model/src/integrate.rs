//! Explicit adaptive Dormand-Prince 5(4) integrator with dense output and events.
//!
//! Method: the embedded pair RK5(4)7M of J. R. Dormand & P. J. Prince, "A family of
//! embedded Runge-Kutta formulae", J. Comput. Appl. Math. 6 (1980) 19-26, used with
//! FSAL and local extrapolation. Step control, initial step (`hinit`) and the
//! 4th-order continuous extension (`contd5`) follow E. Hairer, S. P. Norsett,
//! G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993,
//! sec. II.4-II.6, and their code `dopri5.f`. Events are located by [`crate::events`].
//! Integration runs forward in time only.

// Loops index up to eight parallel slices; iterator zips would obscure the tableau.
#![allow(clippy::needless_range_loop)]

use crate::events::EventLocator;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus the embedded 4th-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output coefficients d1..d7 of dopri5.f (d2 = 0).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;
// Controller constants of dopri5.f: PI control with beta = 0.04, safety 0.9,
// step ratio limited to [0.2, 10].
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const SAFE: f64 = 0.9;
const FACC1: f64 = 1.0 / 0.2;
const FACC2: f64 = 1.0 / 10.0;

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

/// Enables (the default) or disables the run-time dispatch of [`Dopri5::solve`] to its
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
    /// scales are 1 unless set with [`Dopri5::set_atol_scale`] (for states that mix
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
    /// function that crosses zero and returns within one step.
    pub event_probes: usize,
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
            event_probes: 3,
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

/// Result of [`Dopri5::solve`]; the final state is left in the caller's y buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Final time reached (s).
    pub t: f64,
    /// Why the run ended.
    pub termination: Termination,
    /// Work counters.
    pub stats: Stats,
}

/// Continuous extension over the last accepted step [t0, t1].
#[derive(Debug, Clone)]
struct Dense {
    t0: f64,
    t1: f64,
    y0: Vec<f64>,
    y1: Vec<f64>,
    r2: Vec<f64>,
    r3: Vec<f64>,
    r4: Vec<f64>,
    r5: Vec<f64>,
}

impl Dense {
    /// `(theta, 1 - theta)` of time t, each computed from its own end.
    #[inline(always)]
    fn thetas(&self, t: f64) -> (f64, f64) {
        let h = self.t1 - self.t0;
        ((t - self.t0) / h, (self.t1 - t) / h)
    }

    /// Component i of Hairer's contd5; the form is anchored at whichever end is nearer
    /// so that theta = 0 and theta = 1 return y0 and y1 bit for bit.
    #[inline(always)]
    fn at(&self, i: usize, th: f64, th1: f64) -> f64 {
        let q = th * th1 * (self.r3[i] + th * (self.r4[i] + th1 * self.r5[i]));
        if th <= 0.5 {
            self.y0[i] + th * self.r2[i] + q
        } else {
            self.y1[i] - th1 * self.r2[i] + q
        }
    }

    /// The dense output at time t.
    #[inline(always)]
    fn eval(&self, t: f64, out: &mut [f64]) {
        let (th, th1) = self.thetas(t);
        for i in 0..out.len() {
            out[i] = self.at(i, th, th1);
        }
    }

    /// As [`Dense::eval`], for the listed components of `out` only.
    #[inline(always)]
    fn eval_components(&self, t: f64, out: &mut [f64], comps: &[usize]) {
        let (th, th1) = self.thetas(t);
        for &i in comps {
            out[i] = self.at(i, th, th1);
        }
    }
}

impl Dense {
    /// Boxes `lo[i] <= eval(t)[i] <= hi[i]` (for the listed components, all when `comps`
    /// is `None`) that contain every value [`Dense::eval`] or [`Dense::eval_components`]
    /// returns, in f64, for any t in [t0, t1].
    ///
    /// Proof. Both evaluate, with th = fl((t - t0)/h) and th1 = fl((t1 - t)/h), which lie
    /// in [0, 1] for t in [t0, t1] (rounding is monotone and t - t0, t1 - t are in
    /// [0, h]), `q = th*th1*(r3 + th*(r4 + th1*r5))` and then `y0 + th*r2 + q` (th <=
    /// 1/2) or `y1 - th1*r2 + q`. In exact arithmetic with any th, th1 in [0, 1]:
    /// |q| <= |r3| + |r4| + |r5| and |th*r2| <= |r2|; since r2 = fl(y1 - y0) and the
    /// dense output is built with y1 = y_new, r2 = y_new - y, |y1 - th1*r2 - (y0 + th*r2)|
    /// = |(y1 - y0 - r2) + (1 - th - th1)*r2| <= u|r2| + |r2| (u = eps/2; th + th1 lies in
    /// [0, 2]). Hence the exact value of either branch lies within
    /// rad = |r2| + |r3| + |r4| + |r5| + |r2| of y0 (the second |r2| covers the other
    /// anchor). The f64 evaluation adds at most 8 roundings, each of relative size u, on
    /// terms bounded by S = |y0| + |y1| + 2(|r2| + |r3| + |r4| + |r5|), so its error is at
    /// most gamma_8 * S < 5 eps * S. We widen by 32 eps * S, which also covers the few
    /// roundings of computing `rad`, `S` and `y0 -+ (rad + 32 eps S)` themselves (each
    /// below u times a quantity <= 2S). So `lo = y0 - w`, `hi = y0 + w` with
    /// `w = rad + 32 eps S` contain every evaluated value. Non-finite coefficients give
    /// NaN or infinite bounds, which the caller must treat as "unknown".
    #[inline(always)]
    fn range(&self, comps: Option<&[usize]>, lo: &mut [f64], hi: &mut [f64]) {
        match comps {
            Some(cs) => {
                for &i in cs {
                    self.range_one(i, lo, hi);
                }
            }
            None => {
                for i in 0..self.y0.len() {
                    self.range_one(i, lo, hi);
                }
            }
        }
    }

    #[inline(always)]
    fn range_one(&self, i: usize, lo: &mut [f64], hi: &mut [f64]) {
        let (y0, y1, r2) = (self.y0[i], self.y1[i], self.r2[i].abs());
        let c = r2 + self.r3[i].abs() + self.r4[i].abs() + self.r5[i].abs();
        let s = y0.abs() + y1.abs() + 2.0 * c;
        let w = (c + r2) + 32.0 * f64::EPSILON * s;
        lo[i] = y0 - w;
        hi[i] = y0 + w;
    }
}

/// Fixed-interval observer sampling driven from the dense output.
struct Sampler {
    t0: f64,
    dt: f64,
    k: u64,
    t_end: f64,
    limit: f64,
}

impl Sampler {
    fn emit(&mut self, upto: f64, d: &Dense, buf: &mut [f64], obs: &mut dyn FnMut(f64, &[f64])) {
        // t0 + k*dt can land an ulp past t_end; such a last sample still belongs to the run.
        let bound = if upto >= self.t_end { self.limit } else { upto };
        loop {
            let ts = self.t0 + self.k as f64 * self.dt;
            if ts > bound {
                break;
            }
            d.eval(ts, buf);
            obs(ts, buf);
            self.k += 1;
        }
    }
}

/// Dormand-Prince 5(4) integrator owning all work buffers, so that stepping never allocates.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    dim: usize,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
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

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Dopri5 {
    /// Integrator for systems of dimension `dim` with `n_events` switching functions.
    pub fn new(dim: usize, n_events: usize) -> Self {
        let z = || vec![0.0; dim];
        Dopri5 {
            dim,
            k1: z(),
            k2: z(),
            k3: z(),
            k4: z(),
            k5: z(),
            k6: z(),
            k7: z(),
            ys: z(),
            y_new: z(),
            y_tmp: z(),
            err_sq: z(),
            dense: Dense {
                t0: 0.0,
                t1: 1.0,
                y0: z(),
                y1: z(),
                r2: z(),
                r3: z(),
                r4: z(),
                r5: z(),
            },
            loc: EventLocator::new(n_events),
            lo: z(),
            hi: z(),
            g_lo: vec![0.0; n_events],
            g_hi: vec![0.0; n_events],
            atol_scale: vec![1.0; dim],
        }
    }

    /// Sets the per-component scales of the absolute tolerance: component `i` is then
    /// controlled with `atol * scale[i] + rtol * |y_i|` (units of `y_i`). `None` restores
    /// all scales to 1. The setting persists across [`Dopri5::solve`] calls.
    ///
    /// # Panics
    /// If `scale` does not have the dimension given to [`Dopri5::new`] (a programmer error).
    pub fn set_atol_scale(&mut self, scale: Option<&[f64]>) {
        match scale {
            Some(s) => {
                assert_eq!(s.len(), self.dim, "atol scale dimension mismatch");
                self.atol_scale.copy_from_slice(s);
            }
            None => self.atol_scale.fill(1.0),
        }
    }

    /// Integrate from t0 to t_end (s, t_end >= t0) in place on y. Every located event is
    /// pushed to `events` (a Vec the caller owns and reuses; it is cleared at start).
    /// If `sample_dt` is Some(dt) (s), `observer(t_k, y(t_k))` is called for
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
    /// own) runs as a copy compiled for AVX and AVX2 (256-bit vectors) but without FMA: IEEE addition, multiplication, division
    /// and square root are correctly rounded whatever the vector width, and Rust never
    /// contracts or reassociates floating-point operations, so both copies produce
    /// bit-identical results (checked by `tests/simulate_bits.rs`).
    /// [`set_wide_vectors`] turns the dispatch off.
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
        self.solve_impl(sys, t0, y, t_end, opts, events, sample_dt, observer)
    }

    /// [`Dopri5::solve`] compiled for AVX2 (no FMA).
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
        self.solve_impl(sys, t0, y, t_end, opts, events, sample_dt, observer)
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn solve_impl<S: System>(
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
        assert!(
            y.len() == self.dim && sys.dim() == self.dim,
            "state dimension mismatch"
        );
        assert_eq!(
            sys.n_events(),
            self.loc.len(),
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
        sys.rhs(t0, y, &mut self.k1);
        stats.rhs_calls += 1;
        if !all_finite(&self.k1) {
            return out(t0, Termination::NonFinite { t: t0 }, stats);
        }
        if t_end == t0 {
            return out(t0, Termination::ReachedEnd, stats);
        }
        let n_ev = self.loc.len();
        if n_ev > 0 {
            for i in 0..n_ev {
                self.loc.set_direction(i, sys.event_direction(i));
            }
            let yr: &[f64] = y;
            self.loc.start(|g| sys.switching(t0, yr, g));
        }
        let h_max = opts.h_max.min(t_end - t0);
        let mut h = match opts.h0 {
            Some(h0) => h0.abs().min(h_max),
            None => self.hinit(sys, t0, y, opts, h_max, &mut stats),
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
            let err = self.attempt(sys, t, h, y, opts);
            stats.rhs_calls += 6;
            if !err.is_finite() || !all_finite(&self.y_new) {
                return out(t, Termination::NonFinite { t }, stats);
            }
            let fac11 = err.powf(EXPO1);
            if err > 1.0 {
                stats.rejected += 1;
                h /= FACC1.min(fac11 / SAFE);
                reject = true;
                continue;
            }
            stats.accepted += 1;
            let fac = FACC2.max(FACC1.min(fac11 / facold.powf(BETA) / SAFE));
            let mut h_next = (h / fac).min(h_max);
            facold = err.max(1e-4);
            if reject {
                h_next = h_next.min(h);
            }
            reject = false;
            // Without a sampler, the dense output is read only by the event scan, which
            // needs just the switching inputs (3 of N + 4 components for the drill
            // string); the rest is built only if an event truncates the step.
            let partial = match (n_ev > 0 && sampler.is_none(), sys.switching_inputs()) {
                (true, Some(c)) => {
                    self.build_dense_components(t, t_new, h, y, c);
                    true
                }
                _ => {
                    self.build_dense(t, t_new, h, y);
                    false
                }
            };

            let n_hits = if n_ev > 0 {
                let (sr, dense, buf): (&S, _, _) = (sys, &self.dense, &mut self.y_tmp);
                let inputs = sr.switching_inputs();
                // Interior probes can only see a sign change if some g_i can reach the
                // other side of its reference inside the step. When the bounds prove it
                // cannot (and no function is disarmed, so no probe could re-arm one),
                // the scan with only the end sample gives the identical result.
                dense.range(inputs, &mut self.lo, &mut self.hi);
                let probes = if opts.event_probes > 0
                    && sr.switching_range(&self.lo, &self.hi, &mut self.g_lo, &mut self.g_hi)
                    && self.loc.provably_quiet(&self.g_lo, &self.g_hi)
                {
                    0
                } else {
                    opts.event_probes
                };
                let mut eval = |ts: f64, g: &mut [f64]| {
                    match inputs {
                        Some(c) => dense.eval_components(ts, buf, c),
                        None => dense.eval(ts, buf),
                    }
                    sr.switching(ts, buf, g);
                };
                self.loc.scan(t, t_new, probes, opts.event_tol, &mut eval)
            } else {
                0
            };
            if n_hits > 0 {
                let t_star = self.loc.hit(0).t;
                if partial {
                    // y still holds the step's initial state here.
                    self.build_dense(t, t_new, h, y);
                }
                if let Some(s) = sampler.as_mut() {
                    s.emit(t_star, &self.dense, &mut self.y_tmp, observer);
                }
                self.dense.eval(t_star, y);
                for k in 0..n_hits {
                    let c = self.loc.hit(k);
                    let action = sys.on_event(c.index, c.direction, t_star, y);
                    events.push(Event {
                        index: c.index,
                        direction: c.direction,
                        t: t_star,
                    });
                    stats.events += 1;
                    if action == EventAction::Stop {
                        return out(t_star, Termination::Stopped, stats);
                    }
                }
                t = t_star;
                // Fresh FSAL stage: on_event may have changed the state or the phase of rhs.
                sys.rhs(t, y, &mut self.k1);
                stats.rhs_calls += 1;
                if !all_finite(y) || !all_finite(&self.k1) {
                    return out(t, Termination::NonFinite { t }, stats);
                }
                let yr: &[f64] = y;
                self.loc.restart(|g| sys.switching(t, yr, g), n_hits);
                // The dynamics past the event are unknown to the controller; do not grow.
                h = h_next.min(h);
                continue;
            }
            if let Some(s) = sampler.as_mut() {
                s.emit(t_new, &self.dense, &mut self.y_tmp, observer);
            }
            y.copy_from_slice(&self.y_new);
            std::mem::swap(&mut self.k1, &mut self.k7);
            t = t_new;
            h = h_next;
        }
    }

    /// One trial step of size h (s) from (t, y) with k1 = f(t, y) already in place.
    /// Leaves the 5th-order result in y_new, f(t+h, y_new) in k7; returns the RMS error norm.
    #[inline(always)]
    fn attempt<S: System>(&mut self, sys: &S, t: f64, h: f64, y: &[f64], opts: &Options) -> f64 {
        let n = self.dim;
        // Slices of exactly n elements, so that the loops below need no bounds checks.
        let (y, k1, k2, k3, k4, k5) = (
            &y[..n],
            &self.k1[..n],
            &mut self.k2[..n],
            &mut self.k3[..n],
            &mut self.k4[..n],
            &mut self.k5[..n],
        );
        let (k6, k7) = (&mut self.k6[..n], &mut self.k7[..n]);
        let (ys, yn, ascale) = (
            &mut self.ys[..n],
            &mut self.y_new[..n],
            &self.atol_scale[..n],
        );
        for i in 0..n {
            ys[i] = y[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, ys, k2);
        for i in 0..n {
            ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, ys, k3);
        for i in 0..n {
            ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, ys, k4);
        for i in 0..n {
            ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, ys, k5);
        for i in 0..n {
            ys[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, ys, k6);
        for i in 0..n {
            yn[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs(t + h, yn, k7);
        // The squared scaled errors are formed in a loop of their own, which vectorises
        // (divisions included), then summed serially in the order of i as before, so the
        // norm is bit for bit the single-loop one.
        let sq = &mut self.err_sq[..n];
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = opts.atol * ascale[i] + opts.rtol * y[i].abs().max(yn[i].abs());
            sq[i] = (e / sc) * (e / sc);
        }
        let mut sum = 0.0;
        for &q in sq.iter() {
            sum += q;
        }
        (sum / n.max(1) as f64).sqrt()
    }

    /// Dense-output coefficients (contd5) for the accepted step [t, t_new] of size h (s).
    #[inline(always)]
    fn build_dense(&mut self, t: f64, t_new: f64, h: f64, y: &[f64]) {
        let n = self.dim;
        let d = &mut self.dense;
        let (k1, k3, k4, k5, k6, k7) = (
            &self.k1[..n],
            &self.k3[..n],
            &self.k4[..n],
            &self.k5[..n],
            &self.k6[..n],
            &self.k7[..n],
        );
        let (y, y_new) = (&y[..n], &self.y_new[..n]);
        let (y0, y1, r2, r3) = (
            &mut d.y0[..n],
            &mut d.y1[..n],
            &mut d.r2[..n],
            &mut d.r3[..n],
        );
        let (r4, r5) = (&mut d.r4[..n], &mut d.r5[..n]);
        d.t0 = t;
        d.t1 = t_new;
        for i in 0..n {
            let ydiff = y_new[i] - y[i];
            let bspl = h * k1[i] - ydiff;
            y0[i] = y[i];
            y1[i] = y_new[i];
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k7[i] - bspl;
            r5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    /// As [`Dopri5::build_dense`], for the listed components only (the others keep
    /// stale values and must not be read until the next full build).
    #[inline(always)]
    fn build_dense_components(&mut self, t: f64, t_new: f64, h: f64, y: &[f64], comps: &[usize]) {
        let d = &mut self.dense;
        d.t0 = t;
        d.t1 = t_new;
        for &i in comps {
            let (k1, k3, k4, k5, k6, k7) = (
                self.k1[i], self.k3[i], self.k4[i], self.k5[i], self.k6[i], self.k7[i],
            );
            let ydiff = self.y_new[i] - y[i];
            let bspl = h * k1 - ydiff;
            d.y0[i] = y[i];
            d.y1[i] = self.y_new[i];
            d.r2[i] = ydiff;
            d.r3[i] = bspl;
            d.r4[i] = ydiff - h * k7 - bspl;
            d.r5[i] = h * (D1 * k1 + D3 * k3 + D4 * k4 + D5 * k5 + D6 * k6 + D7 * k7);
        }
    }

    /// Hairer's `hinit`: an explicit Euler step probes the second derivative so that the
    /// first step's local error is about the tolerance. Needs k1 = f(t, y); costs one rhs call.
    fn hinit<S: System>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        opts: &Options,
        h_max: f64,
        stats: &mut Stats,
    ) -> f64 {
        let n = self.dim;
        let inv_n = 1.0 / n.max(1) as f64;
        let scale = &self.atol_scale;
        let sk = |i: usize| opts.atol * scale[i] + opts.rtol * y[i].abs();
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..n {
            dnf += (self.k1[i] / sk(i)).powi(2) * inv_n;
            dny += (y[i] / sk(i)).powi(2) * inv_n;
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_max);
        for i in 0..n {
            self.ys[i] = y[i] + h * self.k1[i];
        }
        sys.rhs(t + h, &self.ys, &mut self.k2);
        stats.rhs_calls += 1;
        let mut der2 = 0.0;
        for i in 0..n {
            der2 += ((self.k2[i] - self.k1[i]) / sk(i)).powi(2) * inv_n;
        }
        let der12 = (der2.sqrt() / h).max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        let h = (100.0 * h).min(h1).min(h_max);
        // A non-finite probe (e.g. rhs undefined past t) must not poison the run.
        if h.is_finite() && h > 0.0 {
            h
        } else {
            1e-6f64.min(h_max)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let mut s = Dopri5::new(sys.dim(), sys.n_events());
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
        let mut errs = Vec::new();
        for rtol in [1e-6, 1e-8, 1e-10] {
            let mut y = [1.0, 0.0];
            let (r, _, _) = run(&mut osc(), &mut y, 20.0, &tol(rtol), None);
            assert_eq!((r.termination, r.t), (Termination::ReachedEnd, 20.0));
            errs.push((y[0] - 20f64.cos()).abs().max((y[1] + 20f64.sin()).abs()));
        }
        assert!(errs[2] < 1e-8, "{errs:?}");
        assert!(errs[0] > errs[1] && errs[1] > errs[2], "{errs:?}");
    }

    #[test]
    fn exponential_decay_and_dense_samples() {
        let mut y = [1.0];
        let (r, _, smp) = run(&mut decay(), &mut y, 5.0, &tol(1e-10), Some(0.1));
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert!((y[0] - (-5f64).exp()).abs() < 1e-10);
        assert_eq!(smp.len(), 51);
        for (k, &(t, v)) in smp.iter().enumerate() {
            assert_eq!(t, k as f64 * 0.1, "sample times must be exact");
            assert!((v - (-t).exp()).abs() < 1e-8, "t={t}: {}", v - (-t).exp());
        }
        let st = r.stats;
        assert_eq!(st.rhs_calls, 2 + 6 * (st.accepted + st.rejected));
    }

    #[test]
    fn dense_output_exact_at_ends_and_fourth_order() {
        let (mut s, sys) = (Dopri5::new(1, 0), decay());
        let opts = Options::default();
        let mut errs = Vec::new();
        for h in [0.4, 0.2, 0.1] {
            let y0 = [1.0];
            sys.rhs(0.0, &y0, &mut s.k1);
            s.attempt(&sys, 0.0, h, &y0, &opts);
            s.build_dense(0.0, h, h, &y0);
            let mut o = [0.0];
            s.dense.eval(0.0, &mut o);
            assert_eq!(o[0], 1.0);
            s.dense.eval(h, &mut o);
            assert_eq!(o[0], s.y_new[0]);
            let mut e: f64 = 0.0;
            for th in [0.2, 0.4, 0.6, 0.8] {
                s.dense.eval(th * h, &mut o);
                e = e.max((o[0] - (-th * h).exp()).abs());
            }
            errs.push(e);
        }
        // Local interpolation error O(h^5): halving h divides it by about 32.
        assert!(
            errs[0] / errs[1] > 20.0 && errs[1] / errs[2] > 20.0,
            "{errs:?}"
        );
    }

    #[test]
    fn bouncing_ball_impact_times() {
        let mut y = [1.0, 0.0];
        let t_end = t1() * (1.0 + 1.6 + 1.28) - 0.01; // just before the third impact
        let (r, ev, _) = run(
            &mut ball(0.8, -1, false),
            &mut y,
            t_end,
            &Options::default(),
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

    #[test]
    fn disarm_prevents_refire_elastic_ball() {
        // Both directions reported, so a re-fire at the restart point would show up.
        let mut y = [1.0, 0.0];
        let o = Options::default();
        let (r, ev, _) = run(&mut ball(1.0, 0, false), &mut y, 20.0 * t1(), &o, None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert_eq!(ev.len(), 10, "{ev:?}");
        for (k, e) in ev.iter().enumerate() {
            let exact = (2 * k + 1) as f64 * t1();
            assert!((e.t - exact).abs() < 1e-10, "bounce {k}: {}", e.t - exact);
        }
    }

    #[test]
    fn grazing_touch_is_silent() {
        let mut y = [1.0];
        let (r, ev, _) = run(&mut graze(), &mut y, 3.0, &Options::default(), None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert!(ev.is_empty(), "{ev:?}");
        assert!(r.stats.accepted + r.stats.rejected < 50, "{:?}", r.stats);
        assert!((y[0] - 4.0).abs() < 1e-12);
    }

    #[test]
    fn grazing_just_below_zero_does_not_chatter() {
        // y = (t-1)^2 - 1e-14; steps of 0.25 put a step end inside the dip at t = 1.
        let o = Options {
            h0: Some(0.25),
            h_max: 0.25,
            ..Options::default()
        };
        let mut y = [1.0 - 1e-14];
        let (r, ev, _) = run(&mut graze(), &mut y, 3.0, &o, None);
        assert_eq!(r.termination, Termination::ReachedEnd);
        assert!(!ev.is_empty() && ev.len() <= 2, "{ev:?}");
        assert!(r.stats.accepted < 100, "{:?}", r.stats);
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
        let graze_o = Options {
            h0: Some(0.25),
            h_max: 0.25,
            ..Options::default()
        };
        let dip_o = Options {
            h_max: 0.5,
            ..Options::default()
        };
        let cases: Vec<(u8, Vec<f64>, Options, f64)> = vec![
            (0, vec![10.0, 0.0], tol(1e-10), 12.0), // elastic ball, many impacts
            (1, vec![10.0, 3.0], tol(1e-7), 8.0),   // inelastic ball, rising only
            (2, vec![1.0 - 1e-14], graze_o, 3.0),   // grazing just below zero
            (2, vec![1.0], Options::default(), 3.0), // grazing touch
            (2, vec![1.0 - 0.01], dip_o, 3.0),      // a dip through zero inside a step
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
        let mut d = Dopri5::new(n, 0).dense;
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
                d.r3[i] = small * rnd() * 3.0;
                d.r4[i] = small * rnd() * 5.0;
                d.r5[i] = small * rnd() * 2.0;
            }
            d.range(None, &mut lo, &mut hi);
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
        let mut y = [1.0];
        let mut sys = fs(1, false, |_, y, d| d[0] = y[0] * y[0]);
        let (r, _, _) = run(&mut sys, &mut y, 2.0, &Options::default(), None);
        match r.termination {
            Termination::NonFinite { t } | Termination::StepTooSmall { t, .. } => {
                assert!((t - 1.0).abs() < 1e-6 && t == r.t, "t = {t}")
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(y[0].is_finite());
    }

    #[test]
    fn nan_in_rhs_is_reported_not_panicked() {
        let mut sqrt = fs(1, false, |t, _, d| d[0] = (0.5 - t).sqrt());
        let mut y = [0.0];
        let (r, _, _) = run(&mut sqrt, &mut y, 1.0, &Options::default(), None);
        let ok = matches!(r.termination, Termination::NonFinite { t } if t <= 0.5);
        assert!(ok && y[0].is_finite(), "{r:?}");
    }

    #[test]
    fn atol_scale_is_per_component() {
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
            ..Options::default()
        };
        let mut solver = Dopri5::new(2, 0);
        let run = |s: &mut Dopri5| {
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

    #[test]
    fn max_steps_is_reported() {
        let mut y = [1.0, 0.0];
        let o = Options {
            max_steps: 5,
            ..Options::default()
        };
        let (r, _, _) = run(&mut osc(), &mut y, 20.0, &o, None);
        let ok = matches!(r.termination, Termination::MaxSteps { t } if t < 20.0);
        assert!(ok && r.stats.accepted + r.stats.rejected == 5, "{r:?}");
    }

    #[test]
    fn stop_action_ends_at_event_and_samples_up_to_it() {
        let mut y = [1.0, 0.0];
        let o = Options::default();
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

    #[test]
    fn observer_samples_exact_times_across_events() {
        let mut y = [1.0, 0.0];
        let o = Options::default();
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
