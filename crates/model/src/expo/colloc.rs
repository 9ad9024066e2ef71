//! One exponential collocation step in the angle clock.
//!
//! Over a step of `H` blade sectors (`z` in [0, 1], angle `z H` since the step start) the
//! mechanics `m = (x, v, theta, w, t)` obey `dm/dz = H tau (F0(m) + beta a1)`, with
//! `tau = 1/omega` (s per sector), `F0` the mechanics without the `a1` terms (per second,
//! `t' = 1`) and `beta = (0, -k_cut/M, 0, -k_torque/I, 0)` while cutting (0 while
//! interrupted). The step:
//! - interpolates the slow node data `tau F0`, `tau`, `s1`, `s2` by the Lagrange basis of
//!   the five Gauss-Lobatto nodes;
//! - solves each surface mode exactly for that forcing (the weights of
//!   [`super::level::Level`]);
//! - integrates `tau a1` exactly against the interpolated `tau` (Filon-type: the fast
//!   surface content of `a1` is never sampled);
//! - collocates the mechanics at the four nodes after the start: 20 unknowns, solved by
//!   a simplified Newton iteration with a difference Jacobian.

use super::basis::NODES;
use super::level::{Level, Rule, TARGETS};
use crate::charmat::C64;
use crate::system::{Model, Phase};

/// Mechanics components per node: `x, v, theta, w, t`.
pub const MECH: usize = 5;
/// Unknowns of a step: the mechanics at nodes 1..4.
pub const UNKNOWNS: usize = (NODES - 1) * MECH;

/// The constants of the mechanics of one phase.
#[derive(Debug, Clone, Copy)]
pub struct Mech {
    w0: f64,
    c_a: f64,
    v0: f64,
    ka: f64,
    kt: f64,
    c_t: f64,
    omega0: f64,
    bpr: f64,
    inv_mass: f64,
    inv_inertia: f64,
    k_x: f64,
    f_f: f64,
    kq_x: f64,
    t_f: f64,
    cutting: bool,
    /// `beta` (per second per metre of `a1`).
    pub beta: [f64; MECH],
}

/// The slow data of one node.
#[derive(Debug, Clone, Copy, Default)]
pub struct NodeData {
    /// `tau F0(m)` (per sector).
    pub f: [f64; MECH],
    /// `tau = 1/omega` (s per sector).
    pub tau: f64,
    /// `s1 = tau v` (m per sector).
    pub s1: f64,
    /// `s2 = tau V0 - x` (cutting) or `tau V0` (interrupted) (m).
    pub s2: f64,
}

impl Mech {
    /// The mechanics of `phase` (cutting or interrupted) of `model`.
    pub fn new(model: &Model, phase: Phase) -> Self {
        let p = &model.params;
        let d = &model.derived;
        let cutting = phase != Phase::Interrupted;
        let (k_x, f_f, kq_x, t_f) = if cutting {
            (d.k_cut, d.f_f, d.k_torque, d.t_f)
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        Mech {
            w0: p.w0,
            c_a: d.c_a,
            v0: d.v0,
            ka: p.ka,
            kt: p.kt,
            c_t: d.c_t,
            omega0: p.omega0,
            bpr: d.blades_per_rad,
            inv_mass: d.inv_mass,
            inv_inertia: d.inv_inertia,
            k_x,
            f_f,
            kq_x,
            t_f,
            cutting,
            beta: [0.0, -k_x * d.inv_mass, 0.0, -kq_x * d.inv_inertia, 0.0],
        }
    }

    /// Rotation rate `omega = n (Omega0 + w) / (2 pi)` (sectors per second) of `m`.
    #[inline]
    pub fn omega(&self, m: &[f64; MECH]) -> f64 {
        self.bpr * (self.omega0 + m[3])
    }

    /// The node data of `m`; `None` unless the bit turns forward (`omega > 0`).
    #[inline]
    pub fn node(&self, m: &[f64; MECH]) -> Option<NodeData> {
        let [x, v, th, w, _] = *m;
        let omega = self.omega(m);
        if !(omega > 0.0) {
            return None;
        }
        let tau = 1.0 / omega;
        let dv = (self.w0 - self.c_a * (v + self.v0) - self.ka * x - (self.k_x * x + self.f_f))
            * self.inv_mass;
        let dw = (-self.c_t * (w + self.omega0) - self.kt * th - (self.kq_x * x + self.t_f))
            * self.inv_inertia;
        let (s1, s2) = if self.cutting {
            (tau * v, tau * self.v0 - x)
        } else {
            (0.0, tau * self.v0)
        };
        Some(NodeData {
            f: [tau * v, tau * dv, tau * w, tau * dw, tau],
            tau,
            s1,
            s2,
        })
    }
}

/// Why a step could not be solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepFailure {
    /// Some node had `omega <= 0` (the bit would stop or turn back inside the step).
    NoRotation,
    /// The Newton iteration did not converge.
    Newton,
    /// The Newton iteration contracts too slowly with its matrix: form it anew at the
    /// current iterate.
    Slow,
}

/// The result of a solved step.
#[derive(Debug, Clone)]
pub struct Solved {
    /// The mechanics at the five nodes (node 0 is the start).
    pub nodes: [[f64; MECH]; NODES],
    /// The node data.
    pub data: [NodeData; NODES],
}

/// The per-step "free" sums: `Re sum_k r_k W_k c_k` for every target and basis function.
#[derive(Debug, Clone, Copy)]
pub struct Free {
    /// `j * 5 + i`.
    pub fr: [f64; TARGETS * NODES],
}

impl Free {
    /// The free sums of the modal surface `c` for `level`.
    pub fn new(level: &Level, c: &[C64]) -> Self {
        let mut acc = [C64::new(0.0, 0.0); TARGETS * NODES];
        for (k, &ck) in c.iter().enumerate() {
            for (a, &w) in acc.iter_mut().zip(&level.rw[k]) {
                *a += w * ck;
            }
        }
        let mut fr = [0.0; TARGETS * NODES];
        for (f, a) in fr.iter_mut().zip(&acc) {
            *f = a.re;
        }
        Free { fr }
    }
}

/// The mechanics at target `j` from the node data (five-node rule).
#[inline]
fn target(
    rule: &Rule,
    level: &Level,
    mech: &Mech,
    m0: &[f64; MECH],
    free: &Free,
    data: &[NodeData; NODES],
    j: usize,
) -> [f64; MECH] {
    let h = level.h;
    let mut out = *m0;
    let mut coupling = 0.0;
    for (i, d) in data.iter().enumerate() {
        let a = j * NODES + i;
        let wq = h * rule.ibar[a];
        for (o, &f) in out.iter_mut().zip(&d.f) {
            *o += wq * f;
        }
        let mut forced = free.fr[a];
        let y = &level.yp[a * NODES..(a + 1) * NODES];
        let yq = &level.yq[a * NODES..(a + 1) * NODES];
        for (l, dl) in data.iter().enumerate() {
            forced += y[l] * dl.s1 + yq[l] * dl.s2;
        }
        coupling += d.tau * forced;
    }
    for (o, &b) in out.iter_mut().zip(&mech.beta) {
        *o += h * b * coupling;
    }
    out
}

/// Node data of all five nodes, or the failure.
#[inline]
fn node_data(mech: &Mech, nodes: &[[f64; MECH]; NODES]) -> Result<[NodeData; NODES], StepFailure> {
    let mut d = [NodeData::default(); NODES];
    for (di, m) in d.iter_mut().zip(nodes) {
        *di = mech.node(m).ok_or(StepFailure::NoRotation)?;
    }
    Ok(d)
}

/// A dense LU factorisation with partial pivoting of the 20 x 20 Newton matrix.
#[derive(Debug, Clone)]
pub struct Lu {
    a: [[f64; UNKNOWNS]; UNKNOWNS],
    piv: [usize; UNKNOWNS],
}

impl Lu {
    /// Factors `a`; `None` if it is singular.
    pub fn new(mut a: [[f64; UNKNOWNS]; UNKNOWNS]) -> Option<Self> {
        let mut piv = [0; UNKNOWNS];
        for k in 0..UNKNOWNS {
            let p = (k..UNKNOWNS).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
            if !(a[p][k].abs() > 0.0) {
                return None;
            }
            a.swap(k, p);
            piv[k] = p;
            for i in k + 1..UNKNOWNS {
                let f = a[i][k] / a[k][k];
                a[i][k] = f;
                for j in k + 1..UNKNOWNS {
                    a[i][j] -= f * a[k][j];
                }
            }
        }
        Some(Lu { a, piv })
    }

    /// Solves in place.
    pub fn solve(&self, b: &mut [f64; UNKNOWNS]) {
        for k in 0..UNKNOWNS {
            b.swap(k, self.piv[k]);
        }
        for i in 0..UNKNOWNS {
            let mut s = b[i];
            for j in 0..i {
                s -= self.a[i][j] * b[j];
            }
            b[i] = s;
        }
        for i in (0..UNKNOWNS).rev() {
            let mut s = b[i];
            for j in i + 1..UNKNOWNS {
                s -= self.a[i][j] * b[j];
            }
            b[i] = s / self.a[i][i];
        }
    }
}

/// The solve's inputs for one step.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// The rule.
    pub rule: &'a Rule,
    /// The level (step length and weights).
    pub level: &'a Level,
    /// The phase's mechanics.
    pub mech: &'a Mech,
    /// The mechanics at the step start.
    pub m0: &'a [f64; MECH],
    /// The free sums of the surface at the step start.
    pub free: &'a Free,
    /// Per component, the Newton convergence threshold on the update (same units).
    pub tol: &'a [f64; MECH],
}

impl StepInput<'_> {
    /// The collocation map: the node values implied by `nodes` (node 0 is `m0`).
    fn map(&self, nodes: &[[f64; MECH]; NODES]) -> Result<[[f64; MECH]; NODES], StepFailure> {
        let d = node_data(self.mech, nodes)?;
        let mut out = [*self.m0; NODES];
        for j in 0..TARGETS {
            out[j + 1] = target(self.rule, self.level, self.mech, self.m0, self.free, &d, j);
        }
        Ok(out)
    }

    /// `I - dG/dX` by forward differences at `nodes`, factored.
    pub fn jacobian(&self, nodes: &[[f64; MECH]; NODES]) -> Result<Lu, StepFailure> {
        let g0 = self.map(nodes)?;
        let mut a = [[0.0; UNKNOWNS]; UNKNOWNS];
        for col in 0..UNKNOWNS {
            let (j, c) = (1 + col / MECH, col % MECH);
            let mut x = *nodes;
            // The tolerance scale is the natural size of the component.
            let d = self.tol[c] * 1e3 * (1.0 + x[j][c].abs() / (self.tol[c] * 1e8));
            x[j][c] += d;
            let g = self.map(&x)?;
            for row in 0..UNKNOWNS {
                let (jr, cr) = (1 + row / MECH, row % MECH);
                a[row][col] = if row == col { 1.0 } else { 0.0 } - (g[jr][cr] - g0[jr][cr]) / d;
            }
        }
        Lu::new(a).ok_or(StepFailure::Newton)
    }

    /// Simplified Newton from `nodes` (updated in place) with the factored matrix `lu`.
    /// Returns the iterations, [`StepFailure::Slow`] when an iteration contracts by less
    /// than a factor 4 (the matrix is stale: the bit speed, and so `tau`, moves a lot
    /// over the step), or the failure.
    pub fn newton(
        &self,
        nodes: &mut [[f64; MECH]; NODES],
        lu: &Lu,
        its: &mut u32,
    ) -> Result<(), StepFailure> {
        let mut last = f64::INFINITY;
        for it in 1..=MAX_NEWTON {
            *its += 1;
            let g = self.map(nodes)?;
            let mut r = [0.0; UNKNOWNS];
            for (row, rr) in r.iter_mut().enumerate() {
                let (j, c) = (1 + row / MECH, row % MECH);
                *rr = g[j][c] - nodes[j][c];
            }
            lu.solve(&mut r);
            let mut size = 0.0f64;
            for (row, &dx) in r.iter().enumerate() {
                let (j, c) = (1 + row / MECH, row % MECH);
                nodes[j][c] += dx;
                size = size.max(dx.abs() / self.tol[c]);
            }
            if !size.is_finite() {
                return Err(StepFailure::Newton);
            }
            // Converged (1e-3 of the error tolerance), or stalled at rounding within 3e-2
            // of it.
            if size <= 1.0 || (size > 0.5 * last && size <= 30.0) {
                return Ok(());
            }
            if it >= 2 && size > 0.25 * last {
                return Err(StepFailure::Slow);
            }
            last = size;
        }
        Err(StepFailure::Slow)
    }

    /// The converged step's node data.
    pub fn finish(&self, nodes: [[f64; MECH]; NODES]) -> Result<Solved, StepFailure> {
        let data = node_data(self.mech, &nodes)?;
        Ok(Solved { nodes, data })
    }
}

/// Newton iterations before the matrix is refreshed or the step refused.
pub const MAX_NEWTON: u32 = 10;

/// The surface at the step end: `c <- exp(-mu) c + sum_l (end_p s1_l + end_q s2_l)`.
pub fn advance_surface(level: &Level, data: &[NodeData; NODES], c: &mut [C64]) {
    for (k, ck) in c.iter_mut().enumerate() {
        let mut acc = level.decay[k] * *ck;
        let (p, q) = (&level.end_p[k], &level.end_q[k]);
        for (l, d) in data.iter().enumerate() {
            acc += p[l] * d.s1 + q[l] * d.s2;
        }
        *ck = acc;
    }
}
