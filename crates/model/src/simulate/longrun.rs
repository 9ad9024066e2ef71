//! What a run through stick-slip reports over its analysis window (docs/model.md
//! section 7): event counts, the time fractions of the phases, the stick-slip severity,
//! the peak bit speed and the regime.
//!
//! The phase times come from the located event times, exactly. The extremes of the bit
//! speed are taken on the dense output at the end of every accepted step and at
//! [`SPEED_PROBES`] evenly spaced interior points of it; while stuck the bit speed is 0
//! exactly. Between probes the bit speed is a polynomial of the step fraction, so a
//! missed extreme is off by at most about `(h / 2 / SPEED_PROBES)^2 |w''| / 2`; with the
//! steps of a stability-limited run (0.1 to 1 ms) against the seconds of a stick-slip
//! period this is below 1e-8 of `Omega0`.

use super::EventKind;
use crate::integrate::StepView;
use crate::system::{Phase, W};
use serde::{Deserialize, Serialize};

/// Interior points per step at which the bit speed is read for its extremes.
pub const SPEED_PROBES: usize = 7;

/// The long-run behaviour of a run, over its analysis window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    /// No events in the window and the perturbation decays: the bit-speed amplitude
    /// over the window's second half is below 0.999 of that over its first half (or
    /// below 1e-9 Omega0).
    Steady,
    /// No events in the window and no decay (a cycle without contact loss or stick, or
    /// growth that has not reached an event yet).
    Oscillating,
    /// Sticks in the window, no bit-bounce.
    StickSlip,
    /// Bit-bounce in the window, no stick.
    BitBounce,
    /// Both sticks and bit-bounce in the window.
    StickSlipAndBounce,
}

impl Regime {
    /// The label in JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            Regime::Steady => "steady",
            Regime::Oscillating => "oscillating",
            Regime::StickSlip => "stick_slip",
            Regime::BitBounce => "bit_bounce",
            Regime::StickSlipAndBounce => "stick_slip_and_bounce",
        }
    }

    /// Every regime, in the order of the maps' legends.
    pub const ALL: [Regime; 5] = [
        Regime::Steady,
        Regime::Oscillating,
        Regime::StickSlip,
        Regime::BitBounce,
        Regime::StickSlipAndBounce,
    ];
}

/// The statistics of the analysis window `[window_start, window_end]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LongRun {
    /// Start of the window (s).
    pub window_start: f64,
    /// End of the window (s): the horizon, or where the run ended before it.
    pub window_end: f64,
    /// Bit-bounces (contact lost while cutting or stuck) in the window.
    pub n_bounce: u32,
    /// Sticks in the window.
    pub n_stick: u32,
    /// Slips in the window.
    pub n_slip: u32,
    /// Fraction of the window spent stuck (-).
    pub stick_fraction: f64,
    /// Fraction of the window spent off the rock (interrupted) (-).
    pub air_fraction: f64,
    /// Stick-slip severity `(max(Omega0 + w) - min(Omega0 + w)) / (2 Omega0)` over the
    /// window (-): 0 for steady drilling, 1 or more in full stick-slip.
    pub severity: f64,
    /// Peak bit speed over Omega0, `max(Omega0 + w) / Omega0` over the window (-).
    pub peak_speed_ratio: f64,
    /// The regime; `None` when the run ended before its horizon.
    pub regime: Option<Regime>,
    /// Decay rate of the bit-speed oscillation over the window (1/s): `ln(a1 / a2) /
    /// (T / 2)`, with `a1`, `a2` the half ranges of the bit speed over the window's first
    /// and second halves and `T` its length; negative when it grows. It tells a run that
    /// has settled (a rate near the decay of the least damped mode, amplitude at noise)
    /// from one still decaying slowly near a fold, which the regime calls `steady` too:
    /// its amplitude needs `ln(1 / f) / decay_rate` more seconds to shrink by `f`. `None`
    /// with events in the window, without an oscillation to measure, or when the run
    /// ended before its horizon.
    #[serde(default)]
    pub decay_rate: Option<f64>,
}

/// The running tally of one run's window.
#[derive(Debug, Clone)]
pub(super) struct Window {
    start: f64,
    mid: f64,
    omega0: f64,
    /// Where the time in the current phase was last counted from (s).
    since: f64,
    phase_time: [f64; 3],
    counts: [u32; 3],
    /// Bit speed extremes over the window, its first half and its second half (rad/s).
    speed: [(f64, f64); 3],
}

fn phase_index(p: Phase) -> usize {
    match p {
        Phase::Cutting => 0,
        Phase::Interrupted => 1,
        Phase::Stick => 2,
    }
}

impl Window {
    /// A window from `start` to `horizon` (s) of a run at `omega0` (rad/s).
    pub(super) fn new(start: f64, horizon: f64, omega0: f64) -> Self {
        let empty = (f64::INFINITY, f64::NEG_INFINITY);
        Window {
            start,
            mid: 0.5 * (start + horizon),
            omega0,
            since: start,
            phase_time: [0.0; 3],
            counts: [0; 3],
            speed: [empty; 3],
        }
    }

    /// One reading of the bit speed (rad/s) at `t` (s), counted if `t` lies in the
    /// window (the exponential method's steps read it from their dense output).
    pub(super) fn on_speed(&mut self, t: f64, speed: f64) {
        if t >= self.start {
            self.speed_at(t, speed);
        }
    }

    fn speed_at(&mut self, t: f64, speed: f64) {
        let half = if t < self.mid { 1 } else { 2 };
        for k in [0, half] {
            let (lo, hi) = &mut self.speed[k];
            *lo = lo.min(speed);
            *hi = hi.max(speed);
        }
    }

    /// Reads the bit speed of the accepted step `step` in `phase` where it lies in the
    /// window.
    pub(super) fn on_step(&mut self, step: &StepView<'_>, phase: Phase, scratch: &mut [f64]) {
        let (a, b) = (step.t0.max(self.start), step.t_end);
        if b < self.start {
            return;
        }
        if phase == Phase::Stick {
            // Locked: the bit speed is 0 exactly (w = -Omega0).
            self.speed_at(a, 0.0);
            self.speed_at(b, 0.0);
            return;
        }
        // W is an input of the bit-speed switching function in this phase, so its dense
        // output exists on every step.
        let n = SPEED_PROBES + 1;
        for k in 0..=n {
            if k == 0 && a > self.start {
                continue; // the previous step's end
            }
            let t = if k == n {
                b
            } else {
                a + (b - a) * k as f64 / n as f64
            };
            step.eval_inputs(t, scratch);
            // The bit speed is >= 0 in every phase (a reverse rotation ends the run); at
            // a located stick it is within the event tolerance of 0, on the far side.
            self.speed_at(t, (self.omega0 + scratch[W]).max(0.0));
        }
    }

    /// Counts the event `kind` at `t` (s), which ends the phase `before`.
    pub(super) fn on_event(&mut self, kind: EventKind, t: f64, before: Phase) {
        if t < self.start {
            return;
        }
        self.phase_time[phase_index(before)] += t - self.since;
        self.since = t;
        let slot = match kind {
            EventKind::Bounce | EventKind::LiftOff => 0,
            EventKind::Stick => 1,
            EventKind::Slip => 2,
            EventKind::Recontact => return,
        };
        self.counts[slot] += 1;
    }

    /// The statistics of a run that ended at `t_end` (s) in phase `last`; `reached`
    /// when it reached its horizon. `None` when the run ended before the window.
    pub(super) fn finish(mut self, t_end: f64, last: Phase, reached: bool) -> Option<LongRun> {
        if !(t_end > self.start) {
            return None;
        }
        self.phase_time[phase_index(last)] += t_end - self.since;
        let len = t_end - self.start;
        let (lo, hi) = self.speed[0];
        let (n_bounce, n_stick, n_slip) = (self.counts[0], self.counts[1], self.counts[2]);
        let (stick_t, air_t) = (self.phase_time[2], self.phase_time[1]);
        let stuck = n_stick > 0 || stick_t > 0.0;
        let air = n_bounce > 0 || air_t > 0.0;
        let amp = |(lo, hi): (f64, f64)| if hi >= lo { 0.5 * (hi - lo) } else { 0.0 };
        let (a1, a2) = (amp(self.speed[1]), amp(self.speed[2]));
        let regime = reached.then_some(match (stuck, air) {
            (true, true) => Regime::StickSlipAndBounce,
            (true, false) => Regime::StickSlip,
            (false, true) => Regime::BitBounce,
            (false, false) if a2 <= 0.999 * a1 || a2 <= 1e-9 * self.omega0 => Regime::Steady,
            (false, false) => Regime::Oscillating,
        });
        let decay_rate = (reached && !stuck && !air && a1 > 0.0 && a2 > 0.0)
            .then(|| (a1 / a2).ln() / (0.5 * len));
        Some(LongRun {
            window_start: self.start,
            window_end: t_end,
            n_bounce,
            n_stick,
            n_slip,
            stick_fraction: stick_t / len,
            air_fraction: air_t / len,
            severity: if hi >= lo {
                (hi - lo) / (2.0 * self.omega0)
            } else {
                0.0
            },
            peak_speed_ratio: if hi >= lo { hi / self.omega0 } else { 1.0 },
            regime,
            decay_rate,
        })
    }
}
