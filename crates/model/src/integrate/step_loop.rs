//! The step loop shared by both methods: step control, dense output on demand, the
//! event scan of every accepted step, the certified restart at events, and sampling.

use super::controller::{hinit, Controller};
use super::dense::{Dense, Sampler};
use super::{
    reduced, Event, EventAction, Options, Outcome, SolveRequest, Stats, StepView, System,
    Termination,
};
use crate::events::{EventLocator, StepRows, MAX_TERMS, ROW};

/// Largest number of forward moves of an event time while certifying its restart state.
const CERTIFY_TRIES: usize = 12;

/// True when every entry is finite. Branch-free, so that it vectorises: `x * 0` is 0
/// for finite x and NaN for infinite or NaN x, and a NaN survives the sums.
#[inline(always)]
pub(in crate::integrate) fn all_finite(v: &[f64]) -> bool {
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

/// The buffers every method needs, so that stepping never allocates.
#[derive(Debug, Clone)]
pub(in crate::integrate) struct Core {
    pub(in crate::integrate) dim: usize,
    /// f at the start of the step (FSAL).
    pub(in crate::integrate) k1: Vec<f64>,
    /// f at the end of the last attempt (once it is accepted).
    pub(in crate::integrate) k_end: Vec<f64>,
    /// Stage state.
    pub(in crate::integrate) ys: Vec<f64>,
    pub(in crate::integrate) y_new: Vec<f64>,
    pub(in crate::integrate) y_tmp: Vec<f64>,
    /// Squared scaled local errors of the last attempt.
    pub(in crate::integrate) err_sq: Vec<f64>,
    pub(in crate::integrate) dense: Dense,
    pub(in crate::integrate) loc: EventLocator,
    /// The state components the switching forms read (a copy of the locator's).
    pub(in crate::integrate) inputs: Vec<usize>,
    /// The switching inputs' dense output of the step, as the locator reads it (and,
    /// put into `dense` at events, as the restart state and the samples read it).
    pub(in crate::integrate) rows: Vec<[f64; ROW]>,
    /// For each switching input, its position among the observables' direct components.
    pub(in crate::integrate) input_direct: Vec<usize>,
    /// The observables' functionals, interleaved for the chain
    /// ([`reduced::interleave`]).
    pub(in crate::integrate) obs_weights: Vec<f64>,
    /// Per-component multipliers of `Options::atol` (all 1 by default).
    pub(in crate::integrate) atol_scale: Vec<f64>,
}

impl Core {
    pub(in crate::integrate) fn new(dim: usize, n_events: usize) -> Self {
        let z = || vec![0.0; dim];
        Core {
            dim,
            k1: z(),
            k_end: z(),
            ys: z(),
            y_new: z(),
            y_tmp: z(),
            err_sq: z(),
            dense: Dense::new(dim, 3),
            loc: EventLocator::new(n_events),
            inputs: Vec::with_capacity(n_events * MAX_TERMS),
            rows: Vec::with_capacity(n_events * MAX_TERMS),
            input_direct: Vec::with_capacity(n_events * MAX_TERMS),
            obs_weights: Vec::new(),
            atol_scale: vec![1.0; dim],
        }
    }

    /// Copies the locator's switching inputs (allocation-free: the capacity holds every
    /// term of every form).
    pub(in crate::integrate) fn refresh_inputs(&mut self) {
        self.inputs.clear();
        self.inputs.extend_from_slice(self.loc.inputs());
        self.rows.clear();
        self.rows.resize(self.inputs.len(), [0.0; ROW]);
    }

    /// The switching inputs' rows from the full extension in `dense`.
    fn rows_from_dense(&mut self) {
        let d = &self.dense;
        for (row, &j) in self.rows.iter_mut().zip(&self.inputs) {
            *row = [0.0; ROW];
            row[0] = d.y0[j];
            row[1] = d.y1[j];
            for k in 0..d.depth {
                row[2 + k] = d.r[k][j];
            }
        }
    }
}

/// One embedded Runge-Kutta pair: its stages, error norm, continuous extension and
/// controller constants. The step loop ([`super::Integrator::solve`]) is shared.
pub(in crate::integrate) trait Scheme {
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
    /// The switching inputs' rows `[y0, y1, r3, ..]` of the accepted step [t, t + h]
    /// from initial state y, into `c.rows` (for `c.inputs`), as cheaply as the method
    /// allows: 5(4) from its stages; 8(5,3) from the system's observables chain (asked
    /// only when [`reducible`] holds). False when the result is not finite.
    fn switching_rows<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
    ) -> bool;
    /// Whether the extra stages of the last [`Scheme::build_dense`] were finite.
    fn dense_is_finite(&self, _c: &Core) -> bool {
        true
    }
}

/// Whether the system's observables can give the switching inputs' extension; if so,
/// records where each input sits among the direct components.
pub(in crate::integrate) fn reducible<M: Scheme, S: System>(
    sys: &S,
    c: &mut Core,
    opts: &Options,
) -> bool {
    let Some(o) = sys.observables() else {
        return false;
    };
    if !(M::DENSE_RHS > 0
        && opts.lazy_dense
        && !c.inputs.is_empty()
        && reduced::usable(&o, c.dim, &c.inputs))
    {
        return false;
    }
    c.input_direct.clear();
    for &i in &c.inputs {
        let p = o.direct.iter().position(|&j| j == i).unwrap_or(0);
        c.input_direct.push(p);
    }
    reduced::interleave(&o, c.dim, &mut c.obs_weights);
    true
}

/// The receiver of trajectory samples `(t (s), state)`.
type SampleObserver<'o> = dyn FnMut(f64, &[f64]) + 'o;

/// The caller's buffers and the counters of one run, shared by the parts of the loop.
struct Run<'r> {
    /// The current state: the start of the next step.
    y: &'r mut [f64],
    opts: &'r Options,
    events: &'r mut Vec<Event>,
    sampler: Option<Sampler>,
    observer: &'r mut SampleObserver<'r>,
    stats: Stats,
}

impl Run<'_> {
    /// The outcome of a run that ends at `t` (s).
    fn end(&self, t: f64, termination: Termination, loc: &EventLocator) -> Outcome {
        let mut stats = self.stats;
        stats.searched_steps = loc.searched();
        Outcome {
            t,
            termination,
            stats,
        }
    }
}

/// The sampler of a run from `t0` to `t_end` (s) with samples every `dt` (s) on the
/// grid `origin + k dt`: `k` starts at the first grid point at or after `t0`.
fn sampler(origin: f64, t0: f64, dt: f64, t_end: f64) -> Sampler {
    assert!(dt > 0.0 && dt.is_finite(), "sample_dt must be positive");
    let limit = t_end + 4.0 * f64::EPSILON * t_end.abs().max(1.0);
    let mut k = ((t0 - origin) / dt).ceil().max(0.0) as u64;
    while k > 0 && origin + (k - 1) as f64 * dt >= t0 {
        k -= 1;
    }
    while origin + k as f64 * dt < t0 {
        k += 1;
    }
    Sampler {
        t0: origin,
        dt,
        k,
        t_end,
        limit,
    }
}

/// The whole run of every method: the start ([`begin`], the first step), then
/// [`steps`]. Inlined, with all its parts, into the AVX2 copy of
/// [`super::Integrator::solve`].
#[inline(always)]
pub(in crate::integrate) fn solve_with<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &mut S,
    req: SolveRequest<'_>,
) -> Outcome {
    let SolveRequest {
        t0,
        y,
        t_end,
        opts,
        events,
        sample_dt,
        sample_origin,
        observer,
    } = req;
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
    let mut run = Run {
        y,
        opts,
        events,
        sampler: sample_dt.map(|dt| sampler(sample_origin, t0, dt, t_end)),
        observer,
        stats: Stats::default(),
    };
    if let Some(termination) = begin(c, sys, t0, t_end, &mut run) {
        return run.end(t0, termination, &c.loc);
    }
    let reduce = reducible::<M, S>(sys, c, opts);
    let h_max = opts.h_max.min(t_end - t0);
    let h = match opts.h0 {
        Some(h0) => h0.abs().min(h_max),
        None => hinit::<M, S>(c, sys, t0, run.y, opts, h_max, &mut run.stats),
    };
    steps(m, c, sys, &mut run, (t0, t_end, h_max), h, reduce)
}

/// The start of a run at `t0` (s): the event directions and switching forms, the
/// sample at t0 and the first stage f(t0, y). Returns the termination when the run
/// ends at t0 (a non-finite start, or `t_end == t0`).
#[inline(always)]
fn begin<S: System>(
    c: &mut Core,
    sys: &mut S,
    t0: f64,
    t_end: f64,
    run: &mut Run<'_>,
) -> Option<Termination> {
    let n_ev = c.loc.len();
    if n_ev > 0 {
        for i in 0..n_ev {
            c.loc.set_direction(i, sys.event_direction(i));
        }
    }
    c.loc.start(run.y, |i| sys.switching(i));
    c.refresh_inputs();
    if !all_finite(run.y) {
        return Some(Termination::NonFinite { t: t0 });
    }
    if let Some(s) = run.sampler.as_mut() {
        // The start is a sample when it is on the grid (always for a run's own grid).
        if s.t0 + s.k as f64 * s.dt == t0 {
            (run.observer)(t0, run.y);
            s.k += 1;
        }
    }
    sys.rhs(t0, run.y, &mut c.k1);
    run.stats.rhs_calls += 1;
    if !all_finite(&c.k1) {
        return Some(Termination::NonFinite { t: t0 });
    }
    if t_end == t0 {
        return Some(Termination::ReachedEnd);
    }
    None
}

/// The step loop from `t0` to `t_end` (s) with steps up to `h_max` (s), first trying
/// `h` (s): attempts and step control, then [`accept`] on every accepted step.
#[inline(always)]
fn steps<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &mut S,
    run: &mut Run<'_>,
    (t0, t_end, h_max): (f64, f64, f64),
    mut h: f64,
    mut reduce: bool,
) -> Outcome {
    let opts = run.opts;
    let mut t = t0;
    let mut ctl = Controller::new();
    loop {
        if t >= t_end {
            return run.end(t, Termination::ReachedEnd, &c.loc);
        }
        if run.stats.accepted + run.stats.rejected >= opts.max_steps {
            return run.end(t, Termination::MaxSteps { t }, &c.loc);
        }
        // Stretching by up to 1% avoids a sliver of a last step (as dopri5.f does).
        let last = t + 1.01 * h >= t_end;
        let t_new = if last { t_end } else { t + h };
        if !last && (h < opts.h_min * t.abs().max(1.0) || h.is_nan()) {
            return run.end(t, Termination::StepTooSmall { t, h }, &c.loc);
        }
        // Use the representable step so that t + h lands exactly on t_new.
        h = t_new - t;
        let err = m.attempt(c, sys, t, h, run.y, opts);
        run.stats.rhs_calls += M::RHS_PER_ATTEMPT;
        if !err.is_finite() || !all_finite(&c.y_new) {
            return run.end(t, Termination::NonFinite { t }, &c.loc);
        }
        if err > 1.0 {
            run.stats.rejected += 1;
            h = ctl.rejected::<M>(h, err);
            continue;
        }
        m.finish_accepted(c, sys, t_new);
        run.stats.rhs_calls += M::RHS_PER_ACCEPT;
        if M::RHS_PER_ACCEPT > 0 && !all_finite(&c.k_end) {
            return run.end(t, Termination::NonFinite { t }, &c.loc);
        }
        run.stats.accepted += 1;
        let h_next = ctl.accepted::<M>(h, err, h_max);
        match accept(m, c, sys, run, (t, t_new, h), &mut reduce) {
            Ok(Some(t_star)) => {
                t = t_star;
                // The dynamics past the event are unknown to the controller; do not grow.
                h = h_next.min(h);
            }
            Ok(None) => {
                t = t_new;
                h = h_next;
            }
            Err((t_last, termination)) => return run.end(t_last, termination, &c.loc),
        }
    }
}

/// After the accepted step `(t, t_new, h)` (s): its event scan, then either the events
/// fire ([`fire_events`]; returns the restart time, s, and refreshes `reduce`) or the
/// run moves to `t_new` (returns `None`). `Err` holds the time and termination that
/// end the run.
#[inline(always)]
fn accept<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &mut S,
    run: &mut Run<'_>,
    step: (f64, f64, f64),
    reduce: &mut bool,
) -> Result<Option<f64>, (f64, Termination)> {
    let (t, t_new, _) = step;
    let Some((n_hits, full)) = scan_step(m, c, sys, step, run, *reduce) else {
        return Err((t, Termination::NonFinite { t }));
    };
    if n_hits > 0 {
        let t_star = fire_events(m, c, sys, step, run, (n_hits, full))?;
        *reduce = reducible::<M, S>(sys, c, run.opts);
        return Ok(Some(t_star));
    }
    c.loc.finish_step(t_new);
    sys.on_step(&view(c, step, t_new, 0, (full, M::DEPTH)));
    if let Some(s) = run.sampler.as_mut() {
        s.emit(t_new, &c.dense, &mut c.y_tmp, run.observer);
    }
    run.y.copy_from_slice(&c.y_new);
    std::mem::swap(&mut c.k1, &mut c.k_end);
    Ok(None)
}

/// The dense output a step needs, and its event scan: in full for samples (or on every
/// step without the observables chain); otherwise only the switching inputs' rows,
/// which is all the scan reads (3 of N + 4 components for the drill string). Returns
/// how many events fire and whether the full extension was built; `None` when the
/// step's data were not finite.
#[inline(always)]
fn scan_step<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &S,
    step: (f64, f64, f64),
    run: &mut Run<'_>,
    reduce: bool,
) -> Option<(usize, bool)> {
    let (t, t_new, h) = step;
    let n_ev = c.loc.len();
    let mut full = false;
    if run.sampler.is_some() || (n_ev > 0 && !reduce && M::DENSE_RHS > 0) {
        if !full_dense(m, c, sys, step, run.y, &mut run.stats) {
            return None;
        }
        full = true;
    }
    if n_ev == 0 {
        return Some((0, full));
    }
    if reduce || M::DENSE_RHS == 0 {
        if !m.switching_rows(c, sys, t, h, run.y) {
            return None;
        }
        if full {
            c.dense.install_rows(&c.inputs, &c.rows);
        }
    } else {
        c.rows_from_dense();
    }
    let rows = StepRows {
        t0: t,
        t1: t_new,
        depth: M::DEPTH,
        rows: &c.rows,
    };
    let n = c.loc.scan(&rows, run.opts.event_tol).ok()?;
    Some((n, full))
}

/// Fires the `n` events the scan found in the accepted step (from initial state
/// `run.y`): builds the full extension if it is not there, certifies the event time,
/// shows the step to the system, emits the samples up to the event, moves `run.y` to
/// the restart state, calls `on_event` for each, and restarts the locator with the
/// system's new forms. Returns the restart time (s), or the time and termination that
/// end the run (`Stopped`, `NonFinite`).
#[inline(always)]
fn fire_events<M: Scheme, S: System>(
    m: &mut M,
    c: &mut Core,
    sys: &mut S,
    step: (f64, f64, f64),
    run: &mut Run<'_>,
    (n, mut full): (usize, bool),
) -> Result<f64, (f64, Termination)> {
    let (t, t_new, _) = step;
    if !full {
        // y still holds the step's initial state here.
        if !full_dense(m, c, sys, step, run.y, &mut run.stats) {
            return Err((t, Termination::NonFinite { t }));
        }
        c.dense.install_rows(&c.inputs, &c.rows);
        full = true;
    }
    let t_star = certified_time(c, n, t_new, run.opts.event_tol);
    sys.on_step(&view(c, step, t_star, n, (full, M::DEPTH)));
    if let Some(s) = run.sampler.as_mut() {
        s.emit(t_star, &c.dense, &mut c.y_tmp, run.observer);
    }
    let y = &mut *run.y;
    c.dense.eval(t_star, y);
    c.loc.finish_step(t_star);
    for k in 0..n {
        let hit = c.loc.hit(k);
        let action = sys.on_event(hit.index, hit.direction, t_star, y);
        run.events.push(Event {
            index: hit.index,
            direction: hit.direction,
            t: t_star,
        });
        run.stats.events += 1;
        if action == EventAction::Stop {
            return Err((t_star, Termination::Stopped));
        }
    }
    // Fresh FSAL stage: on_event may have changed the state or the phase of rhs.
    sys.rhs(t_star, y, &mut c.k1);
    run.stats.rhs_calls += 1;
    if !all_finite(y) || !all_finite(&c.k1) {
        return Err((t_star, Termination::NonFinite { t: t_star }));
    }
    c.loc.restart(y, n, |i| sys.switching(i));
    c.refresh_inputs();
    Ok(t_star)
}

/// The step as [`System::on_step`] sees it.
fn view(
    c: &Core,
    (t, t1, _): (f64, f64, f64),
    t_end: f64,
    n: usize,
    (full, depth): (bool, usize),
) -> StepView<'_> {
    StepView {
        t0: t,
        t1,
        t_end,
        fired: c.loc.hits(n),
        forms: c.loc.forms(),
        sides: c.loc.sides(),
        dense: &c.dense,
        inputs: &c.inputs,
        rows: &c.rows,
        depth,
        full,
    }
}

/// The time of the `n` events that fire together: the latest of their located times,
/// moved forward by `tol`, doubling, until the dense output there is provably on the
/// post-crossing side of every fired function (the restart certificate of
/// [`crate::events`]), without passing the next hit or the step end `t1` (s). When no
/// such time is found, the located one is kept, and the restart rules for values within
/// round-off apply.
fn certified_time(c: &mut Core, n: usize, t1: f64, tol: f64) -> f64 {
    let located = (0..n)
        .map(|k| c.loc.hit(k).t)
        .fold(f64::NEG_INFINITY, f64::max);
    let limit = c.loc.next_hit_after(n).map_or(t1, |t| t.min(t1));
    let mut t_star = located;
    let mut dt = tol;
    for _ in 0..CERTIFY_TRIES {
        c.dense.eval_components(t_star, &mut c.y_tmp, &c.inputs);
        if c.loc.certified(n, &c.y_tmp) {
            return t_star;
        }
        if t_star >= limit {
            break;
        }
        t_star = (t_star + dt).min(limit);
        dt *= 2.0;
    }
    located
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
    stats.dense_builds += 1;
    m.dense_is_finite(c)
}
