//! The switched drill-string model as the integrator sees it: the phase's vector field,
//! the contact and bit-speed switching functions, and the phase change at events.

#[cfg(doc)]
use super::Simulator;
use super::{EventKind, SimEvent};
use crate::events::Affine;
use crate::integrate::{EventAction, Observables, StepView, System};
use crate::system::{Model, Phase, A1, W, X};
use std::cell::Cell;

/// Index of the contact switching function.
const EV_CONTACT: usize = 0;
/// Index of the bit-speed switching function.
const EV_STICK: usize = 1;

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
}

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
        2
    }

    /// `g_c = a1 + x` while cutting, `-g_c` while interrupted (phase-oriented: the event
    /// is always a fall through zero, and after a switch the new form is provably
    /// positive at the restart state); `g_s = Omega0 + w`. Evaluated as `(0 + a1) + x`,
    /// bit for bit [`Model::contact`].
    fn switching(&self, i: usize) -> Affine {
        if i == EV_CONTACT {
            let gc = Affine::new(0.0, &[(A1, 1.0), (X, 1.0)]);
            match self.phase.get() {
                Phase::Cutting => gc,
                Phase::Interrupted => gc.negated(),
            }
        } else {
            Affine::new(self.omega0, &[(W, 1.0)])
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
        if let Some(f) = self.on_step.as_mut() {
            f(step);
        }
    }

    fn on_event(&mut self, i: usize, _dir: i8, t: f64, _y: &mut [f64]) -> EventAction {
        if i == EV_STICK {
            self.events.push(SimEvent {
                kind: EventKind::Stick,
                t,
            });
            return EventAction::Stop;
        }
        let (kind, next) = match self.phase.get() {
            Phase::Cutting => (EventKind::Bounce, Phase::Interrupted),
            Phase::Interrupted => (EventKind::Recontact, Phase::Cutting),
        };
        self.events.push(SimEvent { kind, t });
        self.phase.set(next);
        EventAction::Continue
    }
}
