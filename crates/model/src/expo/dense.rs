//! Dense output of an exponential step: the state anywhere inside it, from the same
//! exact mode integrals as the step (uniform order 5 between the nodes, for every
//! component, the fast surface included).

use super::basis::NODES;
use super::colloc::{Mech, NodeData, MECH};
use super::integrals::{mode_integrals, ModeIntegrals};
use super::level::Rule;
use super::modal::ModalPhase;
use crate::charmat::C64;

/// The state at `z` (in [0, 1]) of a step of `h` sectors that started at mechanics `m0`
/// and modal surface `c0`, with the converged node `data`: writes the mechanics into
/// `m` and the modal surface into `c`. `ints` is a workspace (one target, the five-node
/// basis: `ModeIntegrals::new(1, NODES)`).
#[allow(clippy::too_many_arguments)] // one step's full description; grouped at the call
pub fn state_at(
    rule: &Rule,
    modal: &ModalPhase,
    mech: &Mech,
    h: f64,
    m0: &[f64; MECH],
    c0: &[C64],
    data: &[NodeData; NODES],
    z: f64,
    m: &mut [f64; MECH],
    c: &mut [C64],
    ints: &mut ModeIntegrals,
) {
    let mut ibar = [0.0; NODES];
    rule.five.integrals(z, &mut ibar);
    // Coupling sums: Re sum_k r_k (W_k c_k) and H Re sum_k r_k vp_k Y_k, r_k vq_k Y_k.
    let mut fr = [0.0; NODES];
    let mut yp = [0.0; NODES * NODES];
    let mut yq = [0.0; NODES * NODES];
    for (k, ck) in c.iter_mut().enumerate() {
        let mu = modal.lambda[k] * h;
        mode_integrals(mu, &rule.five, &[z], ints);
        let (r, vp, vq) = (modal.r[k], modal.vp[k], modal.vq[k]);
        for i in 0..NODES {
            fr[i] += (r * ints.w[i] * c0[k]).re;
        }
        let (rp, rq) = (r * vp * h, r * vq * h);
        for (a, &y) in ints.y.iter().enumerate() {
            yp[a] += (rp * y).re;
            yq[a] += (rq * y).re;
        }
        let mut acc = (-mu * z).exp() * c0[k];
        for (l, d) in data.iter().enumerate() {
            acc += ints.e[l] * h * (vp * d.s1 + vq * d.s2);
        }
        *ck = acc;
    }
    *m = *m0;
    let mut coupling = 0.0;
    for (i, d) in data.iter().enumerate() {
        for (o, &f) in m.iter_mut().zip(&d.f) {
            *o += h * ibar[i] * f;
        }
        let mut forced = fr[i];
        for (l, dl) in data.iter().enumerate() {
            forced += yp[i * NODES + l] * dl.s1 + yq[i * NODES + l] * dl.s2;
        }
        coupling += d.tau * forced;
    }
    for (o, &b) in m.iter_mut().zip(&mech.beta) {
        *o += h * b * coupling;
    }
}

/// The time `t(z) = t0 + H sum_i (int_0^z l_i) tau_i` inside a step (s): exact for the
/// collocation polynomial, since `t' = tau` has no surface term.
pub fn time_at(rule: &Rule, h: f64, t0: f64, data: &[NodeData; NODES], z: f64) -> f64 {
    let mut ibar = [0.0; NODES];
    rule.five.integrals(z, &mut ibar);
    t0 + h * ibar.iter().zip(data).map(|(w, d)| w * d.tau).sum::<f64>()
}

/// The `z` in [0, 1] with `t(z) = t` for a step that contains `t` (bisection to the last
/// bit: `t(z)` is increasing where the bit turns forward).
pub fn z_at_time(rule: &Rule, h: f64, t0: f64, data: &[NodeData; NODES], t: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if time_at(rule, h, t0, data, mid) < t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // The end closer to t.
    let (tl, th) = (
        time_at(rule, h, t0, data, lo),
        time_at(rule, h, t0, data, hi),
    );
    if (t - tl).abs() <= (th - t).abs() {
        lo
    } else {
        hi
    }
}
