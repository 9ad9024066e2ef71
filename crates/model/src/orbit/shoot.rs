//! The flow of the cutting field over one period and its derivatives: the plain flow
//! `u(T; u0, p)`, and the variational flow that adds the monodromy matrix
//! `M = du(T)/du0` and the parameter sensitivity `psi = du(T)/dp`.
//!
//! Both integrate [`Model::rhs`] of [`Phase::Cutting`] (the smooth field, with the chip
//! unclipped) with the adaptive 8(5,3) pair. The variational equations
//! `Phi' = J(u) Phi`, `psi' = J(u) psi + df/dW0` use [`Model::tangents`], one transport
//! product per column (see [`variational`]).

use super::OrbitStats;
use crate::integrate::{Event, Integrator, Options, SolveRequest, System, Termination};
use crate::simulate::state_scales;
use crate::system::{Model, Phase};
use std::cell::RefCell;

/// The cutting field as an integrator system.
struct Flow<'a> {
    model: &'a Model,
}

impl System for Flow<'_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.rhs(Phase::Cutting, y, dy);
    }
}

/// The cutting field with its variational equations: state `[u | Phi (column-major) |
/// psi]`, of length `d (d + 2)` with `d = N + 4`.
struct Variational<'a> {
    model: &'a Model,
    /// `df/dW0` (SI units per second per N): constant, since W0 enters the cutting
    /// field only through `W0` and `V0`, both affinely and not multiplied by the state.
    df_dp: Vec<f64>,
    /// Scratch: the transport rate (N values).
    rate: RefCell<Vec<f64>>,
}

impl System for Variational<'_> {
    fn dim(&self) -> usize {
        let d = self.model.dim();
        d * (d + 2)
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let m = self.model;
        let d = m.dim();
        let (u, dirs) = y.split_at(d);
        let (du, ddirs) = dy.split_at_mut(d);
        m.rhs(Phase::Cutting, u, du);
        let mut rate = self.rate.borrow_mut();
        m.transport_rate(u, &mut rate);
        m.tangents(Phase::Cutting, u, &rate, dirs, ddirs);
        for (o, c) in ddirs[d * d..].iter_mut().zip(&self.df_dp) {
            *o += c;
        }
    }
}

/// `df/dW0` of the cutting field at `u` by a central difference of `plus` and `minus`
/// (the model at `W0 +- dp`): exact to rounding, the field being affine in W0.
fn field_w0_derivative(plus: &Model, minus: &Model, dp: f64, u: &[f64]) -> Vec<f64> {
    let d = u.len();
    let (mut fp, mut fm) = (vec![0.0; d], vec![0.0; d]);
    plus.rhs(Phase::Cutting, u, &mut fp);
    minus.rhs(Phase::Cutting, u, &mut fm);
    fp.iter()
        .zip(&fm)
        .map(|(a, b)| (a - b) / (2.0 * dp))
        .collect()
}

/// Why a flow over one period failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FlowFailure(pub Termination);

/// Receives the samples of a flow: time (s) and state.
pub(super) type Observer<'a> = &'a mut dyn FnMut(f64, &[f64]);

/// Integrates the cutting field of `model` from `u` (in place) over `period` (s).
/// `samples`: if `Some(n)`, `observer` sees `n` equally spaced states of `[0, period)`.
pub(super) fn flow(
    model: &Model,
    u: &mut [f64],
    period: f64,
    opts: &Options,
    samples: Option<(usize, Observer<'_>)>,
    stats: &mut OrbitStats,
) -> Result<(), FlowFailure> {
    let d = model.dim();
    let mut integ = Integrator::new(d, 0);
    let mut scale = vec![0.0; d];
    state_scales(model, &mut scale);
    integ.set_atol_scale(Some(&scale));
    let mut events: Vec<Event> = Vec::new();
    let mut none = |_: f64, _: &[f64]| {};
    let (sample_dt, observer): (Option<f64>, Observer<'_>) = match samples {
        Some((n, obs)) => (Some(period / n as f64), obs),
        None => (None, &mut none),
    };
    let out = integ.solve(
        &mut Flow { model },
        SolveRequest {
            t0: 0.0,
            y: u,
            t_end: period,
            opts,
            events: &mut events,
            sample_dt,
            observer,
        },
    );
    stats.flow_runs += 1;
    stats.steps += out.stats.accepted + out.stats.rejected;
    stats.rhs_calls += out.stats.rhs_calls;
    match out.termination {
        Termination::ReachedEnd => Ok(()),
        t => Err(FlowFailure(t)),
    }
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

/// The variational flow of `model` from `u0` over `period` (s). `plus` and `minus` are
/// the model at `p + dp` and `p - dp` (`dp` in units of p, `> 0`); `deriv_scale`
/// loosens the control of the derivatives (normally [`DERIVATIVE_SCALE`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn variational(
    model: &Model,
    (plus, minus, dp): (&Model, &Model, f64),
    u0: &[f64],
    period: f64,
    opts: &Options,
    deriv_scale: f64,
    stats: &mut OrbitStats,
) -> Result<Linearised, FlowFailure> {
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
    let mut scale = vec![0.0; sys_dim];
    state_scales(model, &mut scale[..d]);
    for j in 0..d {
        for i in 0..d {
            scale[d + j * d + i] = deriv_scale * scale[i] / scale[j];
        }
    }
    for i in 0..d {
        scale[d + d * d + i] = deriv_scale * scale[i] / dp;
    }
    let mut integ = Integrator::new(sys_dim, 0);
    integ.set_atol_scale(Some(&scale));
    let mut events: Vec<Event> = Vec::new();
    let mut sys = Variational {
        model,
        df_dp: field_w0_derivative(plus, minus, dp, u0),
        rate: RefCell::new(vec![0.0; n]),
    };
    let out = integ.solve(
        &mut sys,
        SolveRequest {
            t0: 0.0,
            y: &mut y,
            t_end: period,
            opts,
            events: &mut events,
            sample_dt: None,
            observer: &mut |_, _| {},
        },
    );
    stats.variational_runs += 1;
    stats.steps += out.stats.accepted + out.stats.rejected;
    stats.rhs_calls += out.stats.rhs_calls;
    if out.termination != Termination::ReachedEnd {
        return Err(FlowFailure(out.termination));
    }
    let mut field = vec![0.0; d];
    model.rhs(Phase::Cutting, &y[..d], &mut field);
    Ok(Linearised {
        monodromy: y[d..d + d * d].to_vec(),
        psi: y[d + d * d..].to_vec(),
        field,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;

    /// The shortcut of [`Variational`]: `df/dW0` is the same at any state.
    #[test]
    fn field_derivative_in_w0_does_not_depend_on_the_state() {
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
        let (a, b) = (
            field_w0_derivative(&plus, &minus, 5.0, &u0),
            field_w0_derivative(&plus, &minus, 5.0, &u1),
        );
        assert!(a.iter().any(|x| x.abs() > 0.0));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-9), "{x} vs {y}");
        }
    }
}
