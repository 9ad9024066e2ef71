//! The hybrid automaton of the drill-string model (docs/model.md sections 5 and 7): its
//! guards (the contact, bit-speed and slip switching functions) in their
//! phase-oriented affine forms, and the phase change at each located event. The
//! simulator, the exponential method and the orbit flows all watch these guards and
//! apply these transitions; none of them writes the automaton out itself.
//!
//! The integrators number the switching functions of a system; [`Guard::index`] is
//! that number, and [`form_at`] and [`transition_at`] are the automaton seen through it.

use crate::events::Affine;
use crate::system::{Model, Phase, A1, THETA, W, X};
use serde::{Deserialize, Serialize};

/// The kind of a located event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Contact lost: `g_c = a1 + x` fell through 0 while cutting.
    Bounce,
    /// Contact regained: `g_c` rose through 0 while interrupted.
    Recontact,
    /// Stick onset: the bit speed `Omega0 + w` fell through 0 while cutting. Ends a run
    /// with [`crate::simulate::Until::FirstStick`]; otherwise the stick phase begins.
    Stick,
    /// The end of a stick: the string torque `-K_t theta` rose through the bit's torque
    /// capacity `T_c(c) + T_f`; cutting resumes from zero bit speed.
    Slip,
    /// Contact lost while stuck: `g_c` fell through 0 in the stick phase; the bit,
    /// free of the rock, is interrupted.
    LiftOff,
}

impl EventKind {
    /// The label used in tables, JSON and Parquet.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Bounce => "bounce",
            EventKind::Recontact => "recontact",
            EventKind::Stick => "stick",
            EventKind::Slip => "slip",
            EventKind::LiftOff => "lift_off",
        }
    }
}

/// A guard of the automaton: a switching function whose fall through zero is an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Guard {
    /// The contact `g_c = a1 + x` (m).
    Contact,
    /// The bit speed `g_s = Omega0 + w` (rad/s).
    BitSpeed,
    /// The slip margin of a stuck bit, `T_c(a1 + x) + T_f + K_t theta` (N m).
    Slip,
}

/// The number of guards.
pub const N_GUARDS: usize = 3;

impl Guard {
    /// Every guard, in the order of [`Guard::index`].
    pub const ALL: [Guard; N_GUARDS] = [Guard::Contact, Guard::BitSpeed, Guard::Slip];

    /// The guard's number among a system's switching functions.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The guard of number `i`, if `i` is one.
    pub fn from_index(i: usize) -> Option<Guard> {
        Guard::ALL.get(i).copied()
    }
}

/// The phase-oriented form of `guard` in `phase`, so that every event is a fall through
/// zero and after a switch the new form is provably positive at the restart state:
/// - contact `g_c = a1 + x` while cutting or stuck, `-g_c` while interrupted
///   (evaluated as `(0 + a1) + x`, bit for bit [`Model::contact`]);
/// - bit speed `g_s = Omega0 + w` while cutting or interrupted (inactive while
///   stuck, where it is 0 by construction);
/// - slip, while stuck only: `-g_slip = K_t theta + T_c(a1 + x) + T_f`, the bit's
///   torque capacity minus the string torque `-K_t theta`.
pub fn form(model: &Model, phase: Phase, guard: Guard) -> Affine {
    match guard {
        Guard::Contact => {
            let gc = Affine::new(0.0, &[(A1, 1.0), (X, 1.0)]);
            match phase {
                Phase::Cutting | Phase::Stick => gc,
                Phase::Interrupted => gc.negated(),
            }
        }
        Guard::BitSpeed => match phase {
            Phase::Stick => Affine::inactive(),
            _ => Affine::new(model.params.omega0, &[(W, 1.0)]),
        },
        Guard::Slip => match phase {
            Phase::Stick => {
                let (p, d) = (&model.params, &model.derived);
                Affine::new(d.t_f, &[(THETA, p.kt), (A1, d.k_torque), (X, d.k_torque)])
            }
            _ => Affine::inactive(),
        },
    }
}

/// The phase change of a located event of `guard` that interrupted `phase`: the event's
/// kind and the next phase. `None` for a guard made inactive by an event of the same
/// instant, and for the bit speed reaching 0 while interrupted (the caller decides: a
/// stick together with a bounce, or a reverse rotation).
pub fn transition(guard: Guard, phase: Phase) -> Option<(EventKind, Phase)> {
    match (guard, phase) {
        (Guard::Contact, Phase::Cutting) => Some((EventKind::Bounce, Phase::Interrupted)),
        (Guard::Contact, Phase::Interrupted) => Some((EventKind::Recontact, Phase::Cutting)),
        (Guard::Contact, Phase::Stick) => Some((EventKind::LiftOff, Phase::Interrupted)),
        (Guard::BitSpeed, Phase::Cutting) => Some((EventKind::Stick, Phase::Stick)),
        (Guard::Slip, Phase::Stick) => Some((EventKind::Slip, Phase::Cutting)),
        _ => None,
    }
}

/// [`form`] of the guard of number `i`; an inactive function for a number that is no
/// guard.
pub fn form_at(model: &Model, phase: Phase, i: usize) -> Affine {
    Guard::from_index(i).map_or_else(Affine::inactive, |g| form(model, phase, g))
}

/// [`transition`] of the guard of number `i`; `None` for a number that is no guard.
pub fn transition_at(i: usize, phase: Phase) -> Option<(EventKind, Phase)> {
    Guard::from_index(i).and_then(|g| transition(g, phase))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_event_leads_to_the_phase_in_which_its_guard_is_watched_again() {
        // After an event the next phase watches the guard that undoes it (a bounce is
        // undone by a recontact, a stick by a slip), and a guard fires only in a phase
        // where it is active.
        let m = Model::at(30e3, 9.425, 4).unwrap();
        for phase in [Phase::Cutting, Phase::Interrupted, Phase::Stick] {
            for g in Guard::ALL {
                assert_eq!(Guard::from_index(g.index()), Some(g));
                if let Some((_, next)) = transition(g, phase) {
                    assert!(!form(&m, phase, g).is_constant(), "{g:?} in {phase:?}");
                    assert_ne!(next, phase);
                }
            }
        }
        assert_eq!(Guard::from_index(N_GUARDS), None);
        assert!(form_at(&m, Phase::Cutting, N_GUARDS).is_constant());
    }
}
