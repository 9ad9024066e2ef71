//! A run with the exponential method ([`Method::Expo`]): the angle clock of
//! [`crate::expo`] while the bit turns, dop853 in the time clock for the stick phase and
//! for slow rotation, with the same events, samples, long-run tally and result as a
//! Runge-Kutta run.
//!
//! # The two clocks
//! In the angle clock the time is a state whose rate is `1/omega`; it has a branch point
//! where the bit stops, so no polynomial in the angle can cross a stick. The run leaves
//! the angle clock when the bit speed falls below [`SLOW`] `Omega0` (every exponential
//! step proves it above half of that on its whole dense output) and comes back when
//! dop853 finds it above twice that (one more switching function, located like any
//! other). Neither switch is an event of the model: the state is handed over as it is.
//! Near the stick the surface modes are slow, so dop853's steps there are long.
//!
//! # Events and samples
//! Contact events (bounce, re-contact) found by an exponential step are located on its
//! dense output ([`crate::expo::split`]); those of the time clock as in every dop853 run.
//! Samples lie on the grid `k sample_dt` through both clocks, each once. The long-run
//! bit-speed extremes of an exponential step are read at the end and at
//! [`super::SPEED_PROBES`] evenly spaced interior times on the polynomial part of its
//! split form ([`crate::expo::split::Speed`]), within a proved bound of the dense
//! output's (the transients' share of `w`, far below the tolerance).

use super::longrun::Window;
use super::switched::{Switched, N_EVENTS};
use super::{state_scales, SampleSink, SimEvent, SimOptions, SimResult, SimTermination, Simulator};
use super::{Until, SPEED_PROBES};
use crate::automaton::{transition, Guard};
use crate::expo::run::StepEnd;
use crate::expo::{Expo, ExpoError, ExpoOptions};
use crate::integrate::{Integrator, SolveRequest, Stats};
use crate::system::{Model, Phase, W};
use std::cell::Cell;

/// The angle clock runs while the bit speed is at least `SLOW * Omega0`, and takes over
/// again from the time clock above `2 SLOW Omega0`.
pub const SLOW: f64 = 0.25;

/// Longest exponential step (blade sectors).
pub const MAX_SECTORS: f64 = 16.0;

/// The exponential workspace of a [`Simulator`] and its time-clock integrator.
#[derive(Debug)]
pub(super) struct ExpoParts {
    pub(super) expo: Expo,
    clock: Integrator,
    buf: Vec<f64>,
}

impl ExpoParts {
    /// The parts for `model`'s N.
    pub(super) fn new(model: &Model) -> Result<Self, ExpoError> {
        let dim = model.dim();
        Ok(ExpoParts {
            expo: Expo::new(model)?,
            clock: Integrator::new(dim, N_EVENTS + 1),
            buf: vec![0.0; dim],
        })
    }
}

/// Where the samples go, and the last time emitted (each grid time once, through both
/// clocks).
struct Samples<'s> {
    sink: Option<&'s mut dyn SampleSink>,
    dt: Option<f64>,
    last: f64,
}

impl Samples<'_> {
    /// One sample of the state `y` at `t` in `phase`, unless `t` was emitted already.
    fn push(&mut self, t: f64, y: &[f64], phase: Phase, omega0: f64) {
        if let Some(s) = self.sink.as_mut() {
            if t > self.last {
                s.push(t, y, phase, Model::contact(y).max(0.0), omega0 + y[W]);
                self.last = t;
            }
        }
    }

    /// The samples of the exponential step `(after, upto]` (s) from its dense output.
    fn emit_expo(
        &mut self,
        parts: &mut ExpoParts,
        (after, upto): (f64, f64),
        phase: Phase,
        omega0: f64,
    ) {
        let Some(dt) = self.dt.filter(|_| self.sink.is_some()) else {
            return;
        };
        let after = after.max(self.last);
        let mut k = (after / dt).floor().max(0.0) as u64;
        while k as f64 * dt <= after {
            k += 1;
        }
        while k as f64 * dt <= upto {
            let t = k as f64 * dt;
            if parts.expo.dense_at_time(t, &mut parts.buf).is_some() {
                let buf = std::mem::take(&mut parts.buf);
                self.push(t, &buf, phase, omega0);
                parts.buf = buf;
            }
            k += 1;
        }
    }
}

/// The bit-speed readings of an exponential step `(a, b]` for the long-run window.
fn probe_speeds(parts: &mut ExpoParts, window: &mut Option<Window>, (a, b): (f64, f64)) {
    let Some(w) = window.as_mut() else {
        return;
    };
    let n = SPEED_PROBES + 1;
    for k in 1..=n {
        let t = if k == n {
            b
        } else {
            a + (b - a) * k as f64 / n as f64
        };
        if let Some(speed) = parts.expo.speed_at_time(t) {
            w.on_speed(t, speed);
        }
    }
}

fn add(total: &mut Stats, s: &Stats) {
    total.accepted += s.accepted;
    total.rejected += s.rejected;
    total.rhs_calls += s.rhs_calls;
    total.events += s.events;
    total.dense_builds += s.dense_builds;
    total.searched_steps += s.searched_steps;
}

/// The time's and the events' part of a run that the segments share.
struct Clock<'c> {
    model: &'c Model,
    horizon: f64,
    t: f64,
    stats: Stats,
    switches: u64,
}

/// Runs the angle clock from the state `y` until the bit is slow, the horizon or a
/// failure; returns the termination when the run ends here.
fn angle_segment(
    parts: &mut ExpoParts,
    sys: &mut Switched<'_, '_>,
    y: &mut [f64],
    clock: &mut Clock<'_>,
    (eo, first): (&ExpoOptions, bool),
    samples: &mut Samples<'_>,
) -> Option<SimTermination> {
    let (model, omega0) = (clock.model, sys.omega0);
    parts
        .expo
        .start(model, sys.phase.get(), y, clock.t, eo, first)
        .expect("a turning phase");
    let end = loop {
        let before = parts.expo.t();
        let step = parts.expo.step(clock.horizon);
        let (now, cur) = (parts.expo.t(), sys.phase.get());
        let end = match step {
            Ok(StepEnd::Slow) => break None,
            Ok(end) => end,
            Err(ExpoError::StepTooSmall { t }) => {
                break Some(SimTermination::StepTooSmall { t, h: f64::NAN })
            }
            Err(ExpoError::MaxSteps { t, .. }) => break Some(SimTermination::MaxSteps { t }),
            Err(_) => break Some(SimTermination::NonFinite { t: now }),
        };
        samples.emit_expo(parts, (before, now), cur, omega0);
        probe_speeds(parts, &mut sys.window, (before, now));
        match end {
            StepEnd::Contact => {
                let (kind, next) =
                    transition(Guard::Contact, cur).expect("contact of a turning phase");
                sys.events.push(SimEvent { kind, t: now });
                clock.stats.events += 1;
                if let Some(w) = sys.window.as_mut() {
                    w.on_event(kind, now, cur);
                }
                parts
                    .expo
                    .switch_phase(model, next)
                    .expect("a turning phase");
                sys.phase.set(next);
            }
            StepEnd::Horizon => break Some(SimTermination::ReachedHorizon { t: clock.horizon }),
            _ => {}
        }
    };
    parts.expo.state(y);
    clock.t = parts.expo.t();
    end
}

/// Runs dop853 in the time clock from the state `y` until the bit turns fast enough
/// again (`None`) or the run ends (its termination).
fn time_segment(
    parts: &mut ExpoParts,
    sys: &mut Switched<'_, '_>,
    y: &mut [f64],
    clock: &mut Clock<'_>,
    (io, raw): (
        &crate::integrate::Options,
        &mut Vec<crate::integrate::Event>,
    ),
    samples: &mut Samples<'_>,
) -> Option<SimTermination> {
    let (floor, omega0) = (SLOW * sys.omega0, sys.omega0);
    // The hand-back threshold lies above the speed at the hand-over, so that its
    // switching function starts on its side.
    let threshold = match sys.phase.get() {
        Phase::Stick => 2.0 * floor,
        _ => (2.0 * floor).max(1.25 * (omega0 + y[W])),
    };
    sys.clock_back = Some(threshold);
    sys.handed_back = false;
    let phase = sys.phase;
    let dt = samples.dt;
    let out = {
        let mut obs = |ts: f64, ys: &[f64]| samples.push(ts, ys, phase.get(), omega0);
        let req = SolveRequest {
            t0: clock.t,
            y,
            t_end: clock.horizon,
            opts: io,
            events: raw,
            sample_dt: dt,
            sample_origin: 0.0,
            observer: &mut obs,
        };
        parts.clock.solve(sys, req)
    };
    add(&mut clock.stats, &out.stats);
    if sys.handed_back {
        clock.stats.events -= 1;
        clock.t = out.t;
        return None;
    }
    Some(SimTermination::from_integrator(
        out.termination,
        out.t,
        sys.reversed,
    ))
}

impl Simulator {
    /// Makes the exponential workspace if the run needs it (before any work).
    pub(super) fn prepare_expo(
        &mut self,
        model: &Model,
        opts: &SimOptions,
    ) -> Result<(), super::SimError> {
        if opts.method == crate::integrate::Method::Expo && self.expo.is_none() {
            self.check_modes(model)?;
            let parts = ExpoParts::new(model).map_err(super::SimError::Expo)?;
            self.expo = Some(Box::new(parts));
        }
        Ok(())
    }

    /// The run of [`Simulator::run_in`] with the exponential method: angle-clock and
    /// time-clock segments in turn. (Most of its length is the set-up of the shared
    /// switched system, as in `run_in`.)
    pub(super) fn run_hybrid(
        &mut self,
        model: &Model,
        opts: &SimOptions,
        sink: Option<&mut dyn SampleSink>,
        start: Phase,
    ) -> SimResult {
        state_scales(model, &mut self.scale);
        self.events.clear();
        let dim = self.y.len();
        let parts = self
            .expo
            .as_deref_mut()
            .expect("prepared by the entry points");
        parts.clock.set_atol_scale(Some(&self.scale));
        let omega0 = model.params.omega0;
        let eo = ExpoOptions {
            rtol: opts.rtol,
            atol: opts.atol_or_default(),
            max_sectors: MAX_SECTORS,
            max_steps: opts.max_steps,
            fixed_sectors: None,
            min_speed: SLOW * omega0,
        };
        let io = opts.integrator_options(model);
        let phase = Cell::new(start);
        let window = (opts.until == Until::Horizon)
            .then(|| Window::new(opts.window_start(), opts.horizon, omega0));
        let mut sys = Switched {
            model,
            omega0,
            phase: &phase,
            events: &mut self.events,
            on_step: None,
            wide: crate::integrate::Wide::now(),
            until: opts.until,
            window,
            scratch: &mut self.scratch,
            reversed: false,
            batch: (f64::NAN, start),
            clock_back: None,
            handed_back: false,
        };
        let y = &mut self.y;
        let mut clock = Clock {
            model,
            horizon: opts.horizon,
            t: 0.0,
            stats: Stats::default(),
            switches: 0,
        };
        let mut samples = Samples {
            sink,
            dt: opts.sample_dt,
            last: f64::NEG_INFINITY,
        };
        if let Some(s) = samples.sink.as_mut() {
            s.start(dim);
        }
        if opts.sample_dt.is_some() {
            samples.push(0.0, y, start, omega0);
        }
        let mut first = true;
        let termination = loop {
            if phase.get() != Phase::Stick && omega0 + y[W] >= eo.min_speed {
                let end = angle_segment(parts, &mut sys, y, &mut clock, (&eo, first), &mut samples);
                first = false;
                if let Some(term) = end {
                    break term;
                }
                clock.switches += 1;
            }
            let raw = &mut self.raw_events;
            match time_segment(parts, &mut sys, y, &mut clock, (&io, raw), &mut samples) {
                None => clock.switches += 1,
                Some(term) => break term,
            }
        };
        let es = parts.expo.stats;
        let mut stats = clock.stats;
        stats.accepted += es.accepted;
        stats.rejected += es.rejected;
        stats.searched_steps += es.searched_steps;
        stats.dense_builds += es.dense_evals;
        stats.expo_steps = es.accepted;
        stats.newton_iterations = es.newton_iterations;
        stats.clock_switches = clock.switches;
        self.phase = phase.get();
        let reached = matches!(termination, SimTermination::ReachedHorizon { .. });
        let long_run = sys
            .window
            .take()
            .and_then(|w| w.finish(termination.t(), self.phase, reached));
        SimResult::from_events(&self.events, termination, stats, self.phase, long_run)
    }
}
