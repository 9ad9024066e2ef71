//! The flow over one period and its derivatives: the plain flow `u(T; u0, p)`, and the
//! variational flow that adds the monodromy matrix `M = du(T)/du0` and the parameter
//! sensitivity `psi = du(T)/dp`.
//!
//! Both integrate [`Model::rhs`] with the adaptive 8(5,3) pair from the cutting phase.
//! On the smooth branch that is the cutting field alone (the chip unclipped); through
//! the switches (`switched`) the flow is the drill string's: the contact, bit-speed and
//! slip guards of [`crate::automaton`] are watched on the dense output, and each located event
//! changes the phase as a simulation does. The variational equations `Phi' = J(u) Phi`,
//! `psi' = J(u) psi + df/dW0` use [`Model::tangents`], one transport product per column
//! (see [`variational`]); at each event `Phi` and `psi` jump by the saltation matrix
//! `S = I + (f+ - f-) n^T / (n . f-)` (`n` the event's form, `f-` and `f+` the fields
//! of the phases before and after). `psi` jumps by the same `S`, plus
//! `(f+ - f-) (dh/dp) / (n . f-)` where the guard `h` itself moves with the parameter
//! (the bit-speed guard with Omega0, the slip guard with `kt`; not with W0: see
//! [`Parameter::enters_as_a_constant`]).
//!
//! [`Parameter::enters_as_a_constant`]: crate::parameter::Parameter::enters_as_a_constant

use super::OrbitStats;
use crate::automaton::{form_at, transition_at, Guard, N_GUARDS};
use crate::events::Affine;
use crate::integrate::{
    EventAction, Integrator, Observables, Options, SolveRequest, System, Termination,
};
use crate::simulate::state_scales;
use crate::system::{Model, Phase, W};
use std::cell::RefCell;

/// What a flow over one period went through: the phase entered at each event, in
/// order, with its time (s).
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct PhaseLog {
    pub(super) entries: Vec<(f64, Phase)>,
}

/// The time spent in each phase and the phase sequence of one period.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Segments {
    /// `cutting`, `cutting,stick`, `cutting,interrupted`, ...: the cyclic sequence of
    /// phases from the start (which is cutting), each switch once.
    pub(super) phases: String,
    /// Fraction of the period stuck (-).
    pub(super) stick: f64,
    /// Fraction of the period out of contact (-).
    pub(super) interrupted: f64,
}

impl PhaseLog {
    /// The segments of a period of length `period` (s) that started cutting.
    pub(super) fn segments(&self, period: f64) -> Segments {
        let mut seq = vec![Phase::Cutting];
        let (mut stick, mut interrupted) = (0.0, 0.0);
        let mut from = (0.0, Phase::Cutting);
        let ends = self
            .entries
            .iter()
            .copied()
            .chain([(period, Phase::Cutting)]);
        for (k, (t, phase)) in ends.enumerate() {
            match from.1 {
                Phase::Stick => stick += t - from.0,
                Phase::Interrupted => interrupted += t - from.0,
                Phase::Cutting => {}
            }
            from = (t, phase);
            if k < self.entries.len() && seq.last() != Some(&phase) {
                seq.push(phase);
            }
        }
        if seq.len() > 1 && seq.last() == Some(&Phase::Cutting) {
            seq.pop();
        }
        Segments {
            phases: seq.iter().map(|p| p.as_str()).collect::<Vec<_>>().join(","),
            stick: stick / period,
            interrupted: interrupted / period,
        }
    }
}

/// The phase of a flow through the switches and the way it changes at events (the
/// rules of [`crate::simulate`]).
struct Switches {
    /// Whether the switching functions are watched at all (the smooth branch: not).
    on: bool,
    phase: Phase,
    log: PhaseLog,
    /// Set when the flow had to stop: the bit turned backwards in flight, or an event
    /// crossed its surface tangentially (no saltation exists there).
    stopped: Option<FlowFailure>,
}

/// What an event does to the flow.
enum Switch {
    /// The phase changed from `.0` to `.1`.
    Changed(Phase, Phase),
    /// Nothing (a form made inactive by an event of the same instant, or the bit speed
    /// reaching 0 together with a bounce).
    Ignored,
    /// The flow ends ([`Switches::stopped`] says why).
    Stop,
}

impl Switches {
    fn new(on: bool) -> Self {
        Switches {
            on,
            phase: Phase::Cutting,
            log: PhaseLog::default(),
            stopped: None,
        }
    }

    fn n_events(&self) -> usize {
        if self.on {
            N_GUARDS
        } else {
            0
        }
    }

    /// Applies the event of function `i` at `t` (s) to the phase and to the state `u`
    /// (the bit speed is set to 0 exactly at a stick, as in a simulation).
    fn apply(&mut self, model: &Model, i: usize, t: f64, u: &mut [f64]) -> Switch {
        let phase = self.phase;
        let Some((_, next)) = transition_at(i, phase) else {
            // The bit speed at 0 in flight: with a bounce of the same instant it is the
            // cutting phase's stick touching the bounce (go on, as a simulation does);
            // otherwise the bit turns backwards, where the model ends.
            let same_instant = self.log.entries.last().is_some_and(|e| e.0 == t);
            if i == Guard::BitSpeed.index() && phase == Phase::Interrupted && !same_instant {
                self.stopped = Some(FlowFailure::ReverseRotation);
                return Switch::Stop;
            }
            return Switch::Ignored;
        };
        if next == Phase::Stick {
            u[W] = -model.params.omega0;
        }
        self.phase = next;
        self.log.entries.push((t, next));
        Switch::Changed(phase, next)
    }
}

/// The [`System`] methods that [`Flow`] and [`Variational`] share: the switching
/// functions, their direction and the observables of the current phase, all read from
/// the `model` and `switches` fields (the state is the first `N + 4` entries of both).
macro_rules! switched_system {
    () => {
        fn n_events(&self) -> usize {
            self.switches.n_events()
        }

        fn switching(&self, i: usize) -> Affine {
            form_at(self.model, self.switches.phase, i)
        }

        fn event_direction(&self, _i: usize) -> i8 {
            -1
        }

        fn observables(&self) -> Option<Observables<'_>> {
            Some(self.model.observables(self.switches.phase))
        }

        fn observable_rhs(&self, _t: f64, o: &[f64], levels: usize, d: &mut [f64]) {
            self.model.observable_rhs(self.switches.phase, o, levels, d);
        }
    };
}

/// The flow as an integrator system: the cutting field, or the switched one.
struct Flow<'a> {
    model: &'a Model,
    switches: Switches,
}

impl System for Flow<'_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.rhs(self.switches.phase, y, dy);
    }

    switched_system!();

    fn on_event(&mut self, i: usize, _dir: i8, t: f64, y: &mut [f64]) -> EventAction {
        match self.switches.apply(self.model, i, t, y) {
            Switch::Stop => EventAction::Stop,
            _ => EventAction::Continue,
        }
    }
}

/// The flow with its variational equations: state `[u | Phi (column-major) | psi]`, of
/// length `d (d + 2)` with `d = N + 4`.
struct Variational<'a> {
    model: &'a Model,
    switches: Switches,
    /// `df/dp` of the field.
    df_dp: FieldDerivative<'a>,
    /// Scratch: the transport rate (N values).
    rate: RefCell<Vec<f64>>,
    /// Scratch for the saltation: the fields before and after an event (d values each).
    before: Vec<f64>,
    after: Vec<f64>,
    /// Scratch: the state at the located event (d values).
    located: Vec<f64>,
}

/// `df/dp` of the field (SI units per second per unit of `p`).
enum FieldDerivative<'a> {
    /// The same at every state (W0: it enters the field only through constant terms,
    /// affinely), one vector per phase (cutting, interrupted, stick).
    Constant([Vec<f64>; 3]),
    /// At each state, by a central difference of the model at `p + dp` and `p - dp`
    /// (two fields per right-hand side; the scratch holds them).
    AtState {
        plus: &'a Model,
        minus: &'a Model,
        dp: f64,
        scratch: RefCell<(Vec<f64>, Vec<f64>)>,
    },
}

impl FieldDerivative<'_> {
    /// Adds `df/dp` of `phase` at `u` to `out`.
    fn add_to(&self, phase: Phase, u: &[f64], out: &mut [f64]) {
        match self {
            FieldDerivative::Constant(per_phase) => {
                for (o, c) in out.iter_mut().zip(&per_phase[phase_index(phase)]) {
                    *o += c;
                }
            }
            FieldDerivative::AtState {
                plus,
                minus,
                dp,
                scratch,
            } => {
                let (fp, fm) = &mut *scratch.borrow_mut();
                plus.rhs(phase, u, fp);
                minus.rhs(phase, u, fm);
                for ((o, a), b) in out.iter_mut().zip(fp.iter()).zip(fm.iter()) {
                    *o += (a - b) / (2.0 * dp);
                }
            }
        }
    }

    /// `dh/dp` of guard `i` in `phase` at `u` (0 where the guards do not move with `p`).
    fn guard(&self, phase: Phase, i: usize, u: &[f64]) -> f64 {
        match self {
            FieldDerivative::Constant(_) => 0.0,
            FieldDerivative::AtState {
                plus, minus, dp, ..
            } => {
                let (hp, hm) = (form_at(plus, phase, i), form_at(minus, phase, i));
                (hp.eval(u) - hm.eval(u)) / (2.0 * dp)
            }
        }
    }
}

/// The index of a phase in per-phase tables.
fn phase_index(phase: Phase) -> usize {
    match phase {
        Phase::Cutting => 0,
        Phase::Interrupted => 1,
        Phase::Stick => 2,
    }
}

impl Variational<'_> {
    /// `Phi` and `psi` (the columns after the state in `y`) times the saltation matrix
    /// of the event of form `n` from phase `old` (field `f-` at the located state
    /// `located`) to `new` (at the state after the event, in `y`).
    /// `h_p` is `dh/dp` of the event's guard at the located state.
    #[allow(clippy::too_many_arguments)]
    fn saltation(
        &mut self,
        n: &Affine,
        h_p: f64,
        old: Phase,
        new: Phase,
        located: &[f64],
        y: &mut [f64],
    ) {
        let m = self.model;
        let d = m.dim();
        m.rhs(old, located, &mut self.before);
        m.rhs(new, &y[..d], &mut self.after);
        let across: f64 = n.terms().iter().map(|&(j, c)| c * self.before[j]).sum();
        // A tangential crossing has no saltation: the orbit grazes the surface there.
        if !(across.abs() > 0.0) || !across.is_finite() {
            self.switches.stopped = Some(FlowFailure::Tangential);
            return;
        }
        for (a, b) in self.after.iter_mut().zip(&self.before) {
            *a -= b;
        }
        for (k, col) in y[d..].chunks_exact_mut(d).enumerate() {
            let mut c = n.terms().iter().map(|&(j, w)| w * col[j]).sum::<f64>();
            // The last column is psi: the guard's own move with p shifts the event too.
            if k == d && h_p != 0.0 {
                c += h_p;
            }
            let c = c / across;
            for (x, jump) in col.iter_mut().zip(&self.after) {
                *x += c * jump;
            }
        }
    }
}

impl System for Variational<'_> {
    fn dim(&self) -> usize {
        let d = self.model.dim();
        d * (d + 2)
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let m = self.model;
        let d = m.dim();
        let phase = self.switches.phase;
        let (u, dirs) = y.split_at(d);
        let (du, ddirs) = dy.split_at_mut(d);
        m.rhs(phase, u, du);
        let mut rate = self.rate.borrow_mut();
        m.transport_rate(u, &mut rate);
        m.tangents(phase, u, &rate, dirs, ddirs);
        self.df_dp.add_to(phase, u, &mut ddirs[d * d..]);
    }

    switched_system!();

    fn on_event(&mut self, i: usize, _dir: i8, t: f64, y: &mut [f64]) -> EventAction {
        let d = self.model.dim();
        let n = form_at(self.model, self.switches.phase, i);
        let mut located = std::mem::take(&mut self.located);
        located.copy_from_slice(&y[..d]);
        let h_p = self.df_dp.guard(self.switches.phase, i, &located);
        let switch = self.switches.apply(self.model, i, t, &mut y[..d]);
        if let Switch::Changed(old, new) = switch {
            self.saltation(&n, h_p, old, new, &located, y);
        }
        self.located = located;
        match switch {
            Switch::Stop => EventAction::Stop,
            Switch::Ignored => EventAction::Continue,
            Switch::Changed(..) => match self.switches.stopped {
                Some(_) => EventAction::Stop,
                None => EventAction::Continue,
            },
        }
    }
}

/// `df/dW0` of the field of `phase` at `u` by a central difference of `plus` and
/// `minus` (the model at `W0 +- dp`): exact to rounding, the field being affine in W0.
fn field_w0_derivative(phase: Phase, plus: &Model, minus: &Model, dp: f64, u: &[f64]) -> Vec<f64> {
    let d = u.len();
    let (mut fp, mut fm) = (vec![0.0; d], vec![0.0; d]);
    plus.rhs(phase, u, &mut fp);
    minus.rhs(phase, u, &mut fm);
    fp.iter()
        .zip(&fm)
        .map(|(a, b)| (a - b) / (2.0 * dp))
        .collect()
}

/// Why a flow over one period failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum FlowFailure {
    /// The integration ended early with this termination.
    Integration(Termination),
    /// The bit speed fell through 0 in flight: the model ends there.
    ReverseRotation,
    /// An event crossed its surface tangentially: no saltation matrix exists there.
    Tangential,
}

/// Receives the samples of a flow: time (s) and state.
pub(super) type Observer<'a> = &'a mut dyn FnMut(f64, &[f64]);

/// The integrator for `dim` unknowns watching the switching functions of `switches`,
/// and the state's scales (the entries past the state left 0, for the caller to set).
fn integrator(model: &Model, dim: usize, switches: &Switches) -> (Integrator, Vec<f64>) {
    let mut scale = vec![0.0; dim];
    state_scales(model, &mut scale[..model.dim()]);
    (Integrator::new(dim, switches.n_events()), scale)
}

/// The end of a solve: `Ok` when it reached the period's end.
fn finish(termination: Termination, switches: &Switches) -> Result<PhaseLog, FlowFailure> {
    match (termination, switches.stopped) {
        (_, Some(why)) => Err(why),
        (Termination::ReachedEnd, None) => Ok(switches.log.clone()),
        (t, None) => Err(FlowFailure::Integration(t)),
    }
}

/// Integrates `model` from `u` (in place, starting in the cutting phase) over `period`
/// (s): the cutting field, or the switched one if `switched`. `samples`: if `Some(n)`,
/// `observer` sees `n` equally spaced states of `[0, period)`. Returns the phases gone
/// through.
pub(super) fn flow(
    model: &Model,
    u: &mut [f64],
    (period, switched): (f64, bool),
    opts: &Options,
    samples: Option<(usize, Observer<'_>)>,
    stats: &mut OrbitStats,
) -> Result<PhaseLog, FlowFailure> {
    let switches = Switches::new(switched);
    run_flow(model, u, (switches, period), opts, samples, stats)
}

/// Integrates the field of `phase` alone (no switching functions watched) from `u` (in
/// place) for `duration` (s): one segment of an orbit whose switches are unknowns.
pub(super) fn segment(
    model: &Model,
    u: &mut [f64],
    (phase, duration): (Phase, f64),
    opts: &Options,
    stats: &mut OrbitStats,
) -> Result<(), FlowFailure> {
    if duration == 0.0 {
        return Ok(());
    }
    let switches = Switches {
        phase,
        ..Switches::new(false)
    };
    run_flow(model, u, (switches, duration), opts, None, stats).map(|_| ())
}

/// The plain flow of `model` from `u` (in place) for `duration` (s) with `switches`
/// (its starting phase, and whether it watches the switching functions).
fn run_flow(
    model: &Model,
    u: &mut [f64],
    (switches, duration): (Switches, f64),
    opts: &Options,
    samples: Option<(usize, Observer<'_>)>,
    stats: &mut OrbitStats,
) -> Result<PhaseLog, FlowFailure> {
    let mut sys = Flow { model, switches };
    let (mut integ, scale) = integrator(model, model.dim(), &sys.switches);
    integ.set_atol_scale(Some(&scale));
    let mut none = |_: f64, _: &[f64]| {};
    let (sample_dt, observer): (Option<f64>, Observer<'_>) = match samples {
        Some((n, obs)) => (Some(duration / n as f64), obs),
        None => (None, &mut none),
    };
    let out = integ.solve(
        &mut sys,
        SolveRequest {
            t0: 0.0,
            y: u,
            t_end: duration,
            opts,
            events: &mut Vec::new(),
            sample_dt,
            sample_origin: 0.0,
            observer,
        },
    );
    stats.flow_runs += 1;
    stats.steps += out.stats.accepted + out.stats.rejected;
    stats.rhs_calls += out.stats.rhs_calls;
    finish(out.termination, &sys.switches)
}

/// What [`variational`] returns: the monodromy matrix, `psi` and the field at the end
/// state.
pub(super) struct Linearised {
    /// `M = du(T)/du0`, column-major `d x d` (entry `(i, j)` at `j d + i`; units of
    /// component i over component j).
    pub monodromy: Vec<f64>,
    /// `du(T)/dp` (units of the state per unit of p).
    pub psi: Vec<f64>,
    /// `f(u(T))` (SI units per second).
    pub field: Vec<f64>,
}

/// How much looser than the state the derivatives are controlled (see
/// [`variational`]).
pub(super) const DERIVATIVE_SCALE: f64 = 1e6;

/// The parameter of a variational flow: the model at `p + dp` and `p - dp` (`dp` in
/// units of `p`, `> 0`), and whether `df/dp` is the same at every state
/// ([`crate::parameter::Parameter::enters_as_a_constant`]).
pub(super) struct Sensitivity<'a> {
    pub plus: &'a Model,
    pub minus: &'a Model,
    pub dp: f64,
    pub constant: bool,
}

/// The variational flow of `model` from `u0` over `period` (s), through the switches
/// if `switched`, with the sensitivity to the parameter of `sens`; `deriv_scale`
/// loosens the control of the derivatives (normally [`DERIVATIVE_SCALE`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn variational(
    model: &Model,
    sens: Sensitivity<'_>,
    u0: &[f64],
    (period, switched): (f64, bool),
    opts: &Options,
    deriv_scale: f64,
    stats: &mut OrbitStats,
) -> Result<(Linearised, PhaseLog), FlowFailure> {
    let d = model.dim();
    let n = model.modes();
    let sys_dim = d * (d + 2);
    let mut y = vec![0.0; sys_dim];
    y[..d].copy_from_slice(u0);
    for j in 0..d {
        y[d + j * d + j] = 1.0;
    }
    // The derivative entries are in the error norm with their natural scale
    // (`s_i / s_j` for `Phi_ij`) times `deriv_scale`: they must be there, since at
    // these tolerances the state's steps sit at the stability limit of the fast
    // surface modes, where the state's own tiny fast content does not show a step
    // that amplifies them, but `Phi`'s O(1) fast content does (with `Phi` out of the
    // norm the multipliers came out as 1e8). Loosely is enough: the fast modes'
    // multipliers are tiny, and the ones near the unit circle agree with a fully
    // controlled `Phi` to 1e-13 at `deriv_scale = 1e6` (test
    // `loose_derivative_control_keeps_the_multipliers`), and the run then takes the
    // plain flow's steps (a fully controlled `Phi` took 5 times as many).
    let Sensitivity {
        plus,
        minus,
        dp,
        constant,
    } = sens;
    let df_dp = if constant {
        let df = |phase| field_w0_derivative(phase, plus, minus, dp, u0);
        FieldDerivative::Constant([df(Phase::Cutting), df(Phase::Interrupted), df(Phase::Stick)])
    } else {
        FieldDerivative::AtState {
            plus,
            minus,
            dp,
            scratch: RefCell::new((vec![0.0; d], vec![0.0; d])),
        }
    };
    let mut sys = Variational {
        model,
        switches: Switches::new(switched),
        df_dp,
        rate: RefCell::new(vec![0.0; n]),
        before: vec![0.0; d],
        after: vec![0.0; d],
        located: vec![0.0; d],
    };
    let (mut integ, mut scale) = integrator(model, sys_dim, &sys.switches);
    for j in 0..d {
        for i in 0..d {
            scale[d + j * d + i] = deriv_scale * scale[i] / scale[j];
        }
    }
    for i in 0..d {
        scale[d + d * d + i] = deriv_scale * scale[i] / dp;
    }
    integ.set_atol_scale(Some(&scale));
    let out = integ.solve(
        &mut sys,
        SolveRequest {
            t0: 0.0,
            y: &mut y,
            t_end: period,
            opts,
            events: &mut Vec::new(),
            sample_dt: None,
            sample_origin: 0.0,
            observer: &mut |_, _| {},
        },
    );
    stats.variational_runs += 1;
    stats.steps += out.stats.accepted + out.stats.rejected;
    stats.rhs_calls += out.stats.rhs_calls;
    let log = finish(out.termination, &sys.switches)?;
    let mut field = vec![0.0; d];
    model.rhs(sys.switches.phase, &y[..d], &mut field);
    let lin = Linearised {
        monodromy: y[d..d + d * d].to_vec(),
        psi: y[d + d * d..].to_vec(),
        field,
    };
    Ok((lin, log))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;

    /// The phase sequence is cyclic from the cutting start, and the fractions are the
    /// times between the entries.
    #[test]
    fn segments_list_each_switch_once_and_time_each_phase() {
        let log = |e: &[(f64, Phase)]| PhaseLog {
            entries: e.to_vec(),
        };
        let s = log(&[]).segments(2.0);
        assert_eq!(
            (s.phases.as_str(), s.stick, s.interrupted),
            ("cutting", 0.0, 0.0)
        );
        let s = log(&[(0.5, Phase::Stick), (1.0, Phase::Cutting)]).segments(2.0);
        assert_eq!(
            (s.phases.as_str(), s.stick, s.interrupted),
            ("cutting,stick", 0.25, 0.0)
        );
        let s = log(&[
            (0.2, Phase::Interrupted),
            (0.6, Phase::Cutting),
            (1.0, Phase::Stick),
            (1.5, Phase::Interrupted),
        ])
        .segments(2.0);
        assert_eq!(s.phases, "cutting,interrupted,cutting,stick,interrupted");
        assert!((s.stick - 0.25).abs() < 1e-15 && (s.interrupted - 0.45).abs() < 1e-15);
    }

    /// The shortcut of [`Variational`]: `df/dW0` is the same at any state.
    #[test]
    fn field_derivative_in_w0_does_not_depend_on_the_state_in_any_phase() {
        let base = Params {
            omega0: 12.0,
            w0: 50e3,
            ..Params::default()
        };
        let at = |w0| Model::with_modes(Params { w0, ..base }, 12).unwrap();
        let (plus, minus) = (at(50e3 + 5.0), at(50e3 - 5.0));
        let u0 = at(50e3).steady_state();
        let mut u1 = u0.clone();
        for (k, x) in u1.iter_mut().enumerate() {
            *x += 1e-3 * (k as f64 + 1.0).sin();
        }
        for phase in [Phase::Cutting, Phase::Interrupted, Phase::Stick] {
            let (a, b) = (
                field_w0_derivative(phase, &plus, &minus, 5.0, &u0),
                field_w0_derivative(phase, &plus, &minus, 5.0, &u1),
            );
            let big = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(big > 0.0);
            // Entries that vanish in exact arithmetic are rounding noise of the
            // difference quotient, at `eps` of the largest.
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x - y).abs() <= 1e-9 * x.abs() + 1e-12 * big,
                    "{phase:?}: {x} vs {y}"
                );
            }
        }
    }
}
