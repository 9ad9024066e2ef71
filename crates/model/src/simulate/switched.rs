//! The switched drill-string model as the integrator sees it: the phase's vector field,
//! the contact, bit-speed and slip switching functions, and the phase change at events
//! (docs/model.md sections 5 and 7).

use super::longrun::Window;
#[cfg(doc)]
use super::Simulator;
use super::{EventKind, SimEvent, Until};
use crate::automaton::Guard;
use crate::events::Affine;
use crate::integrate::{EventAction, Observables, StepView, System};
use crate::system::{Model, Phase, W};
use std::cell::Cell;

/// Number of switching functions: the automaton's guards.
pub(super) const N_EVENTS: usize = crate::automaton::N_GUARDS;

/// The switched system as the integrator sees it.
pub(super) struct Switched<'a, 'b> {
    pub(super) model: &'a Model,
    /// Omega0 (rad/s), the offset of the bit-speed switching function.
    pub(super) omega0: f64,
    /// The current phase, shared with the trajectory observer.
    pub(super) phase: &'a Cell<Phase>,
    /// Receives the located events, in order.
    pub(super) events: &'a mut Vec<SimEvent>,
    pub(super) on_step: Option<&'a mut (dyn FnMut(&StepView<'_>) + 'b)>,
    /// Whether the AVX2 copy of the right-hand side runs, decided once per run.
    pub(super) wide: crate::integrate::Wide,
    /// Where the run stops.
    pub(super) until: Until,
    /// The long-run tally (runs to the horizon only).
    pub(super) window: Option<Window>,
    /// A state-sized scratch vector for reading the dense output.
    pub(super) scratch: &'a mut [f64],
    /// Whether the run stopped at a reverse rotation.
    pub(super) reversed: bool,
    /// The time and the phase before the events of the latest event time (simultaneous
    /// events are classified by the phase they interrupted).
    pub(super) batch: (f64, Phase),
    /// With the exponential method: the bit speed (rad/s) above which the time clock
    /// hands back to the angle clock, watched as one more switching function
    /// (`threshold - (Omega0 + w)` falling through 0, outside the stick phase).
    pub(super) clock_back: Option<f64>,
    /// Whether the run stopped to hand back to the angle clock.
    pub(super) handed_back: bool,
}

/// Index of the clock switching function (with [`Switched::clock_back`]).
pub(super) const EV_CLOCK: usize = N_EVENTS;

/// A callback that sees every accepted step of a run ([`Simulator::run_observed`]).
pub type StepObserver<'a> = &'a mut dyn FnMut(&StepView<'_>);

impl System for Switched<'_, '_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }

    #[inline(always)]
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.rhs_with(self.wide, self.phase.get(), y, dy);
    }

    fn n_events(&self) -> usize {
        N_EVENTS + usize::from(self.clock_back.is_some())
    }

    fn switching(&self, i: usize) -> Affine {
        match (i, self.clock_back) {
            (EV_CLOCK, Some(threshold)) => match self.phase.get() {
                Phase::Stick => Affine::inactive(),
                _ => Affine::new(threshold - self.omega0, &[(W, -1.0)]),
            },
            _ => crate::automaton::form_at(self.model, self.phase.get(), i),
        }
    }

    fn event_direction(&self, _i: usize) -> i8 {
        -1
    }

    fn observables(&self) -> Option<Observables<'_>> {
        Some(self.model.observables(self.phase.get()))
    }

    #[inline(always)]
    fn observable_rhs(&self, _t: f64, o: &[f64], levels: usize, d: &mut [f64]) {
        self.model.observable_rhs(self.phase.get(), o, levels, d);
    }

    fn on_step(&mut self, step: &StepView<'_>) {
        if let Some(w) = self.window.as_mut() {
            w.on_step(step, self.phase.get(), self.scratch);
        }
        if let Some(f) = self.on_step.as_mut() {
            f(step);
        }
    }

    fn on_event(&mut self, i: usize, _dir: i8, t: f64, y: &mut [f64]) -> EventAction {
        if i == EV_CLOCK {
            // Not an event of the model: the angle clock takes over from here.
            self.handed_back = true;
            return EventAction::Stop;
        }
        let phase = self.phase.get();
        if t != self.batch.0 {
            self.batch = (t, phase);
        }
        let interrupted = self.batch.1;
        let (kind, next) = match crate::automaton::transition_at(i, phase) {
            Some(change) => change,
            // The bit speed reached 0 together with a bounce: a stick of the cutting
            // phase for a first-event run, as always; a run that goes on watches the
            // bit speed from there (zero counts as the positive side).
            None if i == Guard::BitSpeed.index() && phase == Phase::Interrupted => {
                if interrupted != Phase::Cutting {
                    self.reversed = true;
                    return EventAction::Stop;
                }
                if self.until == Until::FirstStick {
                    self.events.push(SimEvent {
                        kind: EventKind::Stick,
                        t,
                    });
                    return EventAction::Stop;
                }
                return EventAction::Continue;
            }
            // A function made inactive by an event of the same instant.
            None => return EventAction::Continue,
        };
        self.events.push(SimEvent { kind, t });
        if kind == EventKind::Stick && self.until == Until::FirstStick {
            return EventAction::Stop;
        }
        if let Some(w) = self.window.as_mut() {
            w.on_event(kind, t, phase);
        }
        if kind == EventKind::Stick {
            // Locked from here: the bit speed is 0 exactly (the located state has it
            // within the event tolerance of 0).
            y[W] = -self.omega0;
        }
        self.phase.set(next);
        EventAction::Continue
    }
}
