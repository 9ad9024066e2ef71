//! The weights of one step length ("level") and phase: everything the exponential step
//! needs from the modes, computed once and reused by every step of that length.
//!
//! Step lengths are quantised to `H = 2^(k/4)` blade sectors, so a run builds a few tens
//! of levels and no step evaluates an exponential.

use super::basis::{lobatto, Lagrange, NODES};
use super::integrals::{mode_integrals, ModeIntegrals};
use super::modal::ModalPhase;
use super::split::SplitLevel;
use crate::charmat::C64;

/// Number of target points of the basis: the nodes 1..4.
pub const TARGETS: usize = NODES - 1;

/// The per-level weights (see [`super::colloc`] for how they are used). `H` is in blade
/// sectors; the weights carry the powers of `H` they need.
#[derive(Debug, Clone)]
pub struct Level {
    /// Step length `H` (blade sectors).
    pub h: f64,
    /// `exp(-mu_k)`, `mu_k = lambda_k H`.
    pub decay: Vec<C64>,
    /// `H e_l(mu_k, 1) vp_k`, l over the five nodes.
    pub end_p: Vec<[C64; NODES]>,
    /// `H e_l(mu_k, 1) vq_k`.
    pub end_q: Vec<[C64; NODES]>,
    /// `r_k W_k(Z_j, l_i)` at the targets `j` (nodes 1..4), `j * 5 + i`.
    pub rw: Vec<[C64; TARGETS * NODES]>,
    /// `H Re sum_k r_k vp_k Y_k(Z_j, i, l)`, index `(j * 5 + i) * 5 + l`.
    pub yp: [f64; TARGETS * NODES * NODES],
    /// `H Re sum_k r_k vq_k Y_k(Z_j, i, l)`.
    pub yq: [f64; TARGETS * NODES * NODES],
    /// The split of the modes for the switching functions.
    pub split: SplitLevel,
}

/// The basis and its quadrature weights, shared by all levels.
#[derive(Debug, Clone)]
pub struct Rule {
    /// The five-node basis.
    pub five: Lagrange,
    /// The target points (nodes 1..4).
    pub targets: [f64; TARGETS],
    /// `int_0^{Z_j} l_i`, `j * 5 + i`.
    pub ibar: [f64; TARGETS * NODES],
}

impl Rule {
    /// The rule of the five Gauss-Lobatto nodes.
    pub fn new() -> Self {
        let z = lobatto();
        let five = Lagrange::new(&z);
        let targets = [z[1], z[2], z[3], z[4]];
        let mut ibar = [0.0; TARGETS * NODES];
        for (j, &zt) in targets.iter().enumerate() {
            five.integrals(zt, &mut ibar[j * NODES..(j + 1) * NODES]);
        }
        Rule {
            five,
            targets,
            ibar,
        }
    }
}

impl Default for Rule {
    fn default() -> Self {
        Self::new()
    }
}

impl Level {
    /// The weights of step length `h` (blade sectors) for the modes of `modal`.
    pub fn new(rule: &Rule, modal: &ModalPhase, h: f64) -> Self {
        let n = modal.len();
        let zero = C64::new(0.0, 0.0);
        let mut five = ModeIntegrals::new(TARGETS, NODES);
        let mut lv = Level {
            h,
            decay: vec![zero; n],
            end_p: vec![[zero; NODES]; n],
            end_q: vec![[zero; NODES]; n],
            rw: vec![[zero; TARGETS * NODES]; n],
            yp: [0.0; TARGETS * NODES * NODES],
            yq: [0.0; TARGETS * NODES * NODES],
            split: SplitLevel::new(rule, modal, h),
        };
        for k in 0..n {
            let mu = modal.lambda[k] * h;
            mode_integrals(mu, &rule.five, &rule.targets, &mut five);
            let (r, vp, vq) = (modal.r[k], modal.vp[k], modal.vq[k]);
            lv.decay[k] = (-mu).exp();
            // The end is the last target (z = 1).
            for l in 0..NODES {
                let e = five.e[(TARGETS - 1) * NODES + l] * h;
                lv.end_p[k][l] = e * vp;
                lv.end_q[k][l] = e * vq;
            }
            for (dst, &w) in lv.rw[k].iter_mut().zip(&five.w) {
                *dst = r * w;
            }
            let (rp, rq) = (r * vp * h, r * vq * h);
            for (a, &y) in five.y.iter().enumerate() {
                lv.yp[a] += (rp * y).re;
                lv.yq[a] += (rq * y).re;
            }
        }
        lv
    }
}
