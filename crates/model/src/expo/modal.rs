//! The surface in modal coordinates: per phase, `A = V Lambda V^-1`, from which the
//! transport `exp(-Phi A)` is applied exactly.
//!
//! In the angle clock (`Phi` in blade sectors, `dPhi/dt = omega` =
//! [`crate::params::Derived::blades_per_rad`] `(Omega0 + w)`) the surface unknowns
//! `q = (a1, b_1 .. b_{N-1})` obey (docs/model.md section 9)
//! ```text
//! cutting:      dq/dPhi = -A_c q + tau v M_c^-1 P + (tau V0 - x) M_c^-1 Q,   A_c = M_c^-1 [Q | T]
//! interrupted:  dq/dPhi = -A_i q + tau V0 M_i^-1 Q,                          A_i = M_i^-1 [0 | T]
//! ```
//! with `tau = 1/omega` (s per sector). `A` is constant per N and phase; its eigenvalues are
//! per sector. The modal state is `c = V^-1 q`, so `a1 = r . c` with `r` the first row of
//! `V`, and the forcing is `vp s1 + vq s2` with `vp = V^-1 M^-1 P`, `vq = V^-1 M^-1 Q`,
//! `s1 = tau v`, `s2 = tau V0 - x` (cutting) or `s1 = 0`, `s2 = tau V0` (interrupted).

use crate::charmat::C64;
use crate::galerkin::Galerkin;
use crate::system::Phase;
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;

/// The modal form of one phase's surface operator.
#[derive(Debug, Clone)]
pub struct ModalPhase {
    /// Eigenvalues `lambda_k` of `A` (per blade sector), all N of them.
    pub lambda: Vec<C64>,
    /// Eigenvectors, column `k` for `lambda_k` (unit 2-norm).
    pub v: Mat<C64>,
    /// `V^-1`.
    pub v_inv: Mat<C64>,
    /// `r_k = V[0, k]`: `a1 = Re sum_k r_k c_k`.
    pub r: Vec<C64>,
    /// `V^-1 M^-1 P` (zero in the interrupted phase: no contact, no `v` forcing).
    pub vp: Vec<C64>,
    /// `V^-1 M^-1 Q`.
    pub vq: Vec<C64>,
    /// `||V||_F ||V^-1||_F`: a bound on the condition number of the basis, which bounds
    /// the relative error the modal route adds to the surface (measured; see the tests).
    pub condition: f64,
}

/// Why the modal form could not be built.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ModalError {
    /// The eigenvalue iteration failed.
    #[error("the eigendecomposition of the {phase} surface operator failed")]
    Eigen {
        /// The phase name.
        phase: &'static str,
    },
    /// The eigenvectors are numerically dependent.
    #[error(
        "the {phase} surface operator's eigenvectors are ill conditioned (cond {condition:e})"
    )]
    Conditioning {
        /// The phase name.
        phase: &'static str,
        /// `||V||_F ||V^-1||_F`.
        condition: f64,
    },
}

/// Condition bound above which the modal route is refused (it would add more than about
/// `1e-16 * bound` relative error to the surface).
pub const MAX_CONDITION: f64 = 1e8;

/// The dense surface operator `A` of `phase` (cutting or interrupted), row-major N x N.
pub fn surface_operator(g: &Galerkin, phase: Phase) -> Mat<f64> {
    let n = g.modes();
    let nb = n - 1;
    let (col0, t): (&[f64], &[f64]) = match phase {
        Phase::Interrupted => (&[], &g.int_t),
        _ => (&g.cut_q, &g.cut_t),
    };
    Mat::from_fn(n, n, |i, j| {
        if j == 0 {
            col0.get(i).copied().unwrap_or(0.0)
        } else {
            t[i * nb + (j - 1)]
        }
    })
}

impl ModalPhase {
    /// The modal form of `phase` (cutting or interrupted; the stick phase has no
    /// transport and keeps the cutting basis).
    pub fn new(g: &Galerkin, phase: Phase) -> Result<Self, ModalError> {
        let name = phase.as_str();
        let n = g.modes();
        let a = surface_operator(g, phase);
        let eig = a.eigen().map_err(|_| ModalError::Eigen { phase: name })?;
        let v = eig.U().to_owned();
        let lambda: Vec<C64> = (0..n).map(|k| eig.S()[k]).collect();
        if !lambda.iter().all(|l| l.re.is_finite() && l.im.is_finite()) {
            return Err(ModalError::Eigen { phase: name });
        }
        let v_inv = v.partial_piv_lu().inverse();
        let fro = |m: &Mat<C64>| {
            let mut s = 0.0;
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    s += m[(i, j)].norm_sqr();
                }
            }
            s.sqrt()
        };
        let condition = fro(&v) * fro(&v_inv);
        if !(condition <= MAX_CONDITION) {
            return Err(ModalError::Conditioning {
                phase: name,
                condition,
            });
        }
        let project = |x: &[f64]| -> Vec<C64> {
            (0..n)
                .map(|k| (0..n).map(|j| v_inv[(k, j)] * x[j]).sum())
                .collect()
        };
        let zeros = vec![0.0; n];
        let (p, q) = match phase {
            Phase::Interrupted => (&zeros[..], &g.int_q[..]),
            _ => (&g.cut_p[..], &g.cut_q[..]),
        };
        Ok(ModalPhase {
            r: (0..n).map(|k| v[(0, k)]).collect(),
            vp: project(p),
            vq: project(q),
            lambda,
            v,
            v_inv,
            condition,
        })
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.lambda.len()
    }

    /// Whether there are no modes (never for a built basis).
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }

    /// `c = V^-1 q` (q real, N values).
    pub fn to_modal(&self, q: &[f64], c: &mut [C64]) {
        let n = self.len();
        for (k, ck) in c.iter_mut().enumerate().take(n) {
            *ck = (0..n).map(|j| self.v_inv[(k, j)] * q[j]).sum();
        }
    }

    /// `q = Re V c` (N values).
    pub fn to_physical(&self, c: &[C64], q: &mut [f64]) {
        let n = self.len();
        for (i, qi) in q.iter_mut().enumerate().take(n) {
            *qi = (0..n).map(|k| (self.v[(i, k)] * c[k]).re).sum();
        }
    }
}

/// The modal forms of both transport phases for one N.
#[derive(Debug, Clone)]
pub struct Modal {
    /// The cutting (and stick) basis.
    pub cutting: ModalPhase,
    /// The interrupted basis.
    pub interrupted: ModalPhase,
}

impl Modal {
    /// Both bases of `g`.
    pub fn new(g: &Galerkin) -> Result<Self, ModalError> {
        Ok(Modal {
            cutting: ModalPhase::new(g, Phase::Cutting)?,
            interrupted: ModalPhase::new(g, Phase::Interrupted)?,
        })
    }

    /// The basis of `phase` (stick keeps the cutting one).
    pub fn of(&self, phase: Phase) -> &ModalPhase {
        match phase {
            Phase::Interrupted => &self.interrupted,
            _ => &self.cutting,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The modal propagator against a second method: the surface ODE
    /// `dq/dPhi = -A q` integrated by classical RK4 on a fine grid.
    #[test]
    fn modal_propagator_matches_rk4_of_the_surface_operator() {
        // At N = 64 a shorter angle keeps RK4's own error (h |lambda|, |lambda| ~ 190)
        // well below the bound.
        for (n, phi) in [(16, 1.0), (64, 0.2)] {
            let g = Galerkin::new(n);
            for phase in [Phase::Cutting, Phase::Interrupted] {
                let m = ModalPhase::new(&g, phase).unwrap();
                let a = surface_operator(&g, phase);
                let q0: Vec<f64> = (0..n).map(|i| 1e-3 / (1.0 + i as f64)).collect();
                let mut c = vec![C64::new(0.0, 0.0); n];
                m.to_modal(&q0, &mut c);
                for (ck, l) in c.iter_mut().zip(&m.lambda) {
                    *ck *= (-*l * phi).exp();
                }
                let mut q_modal = vec![0.0; n];
                m.to_physical(&c, &mut q_modal);
                let steps = 40_000;
                let h = phi / steps as f64;
                let f = |q: &[f64]| -> Vec<f64> {
                    (0..n)
                        .map(|i| -(0..n).map(|j| a[(i, j)] * q[j]).sum::<f64>())
                        .collect()
                };
                let mut q = q0.clone();
                for _ in 0..steps {
                    let k1 = f(&q);
                    let y: Vec<f64> = q.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
                    let k2 = f(&y);
                    let y: Vec<f64> = q.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
                    let k3 = f(&y);
                    let y: Vec<f64> = q.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
                    let k4 = f(&y);
                    for i in 0..n {
                        q[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                    }
                }
                let err = q
                    .iter()
                    .zip(&q_modal)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let size = q.iter().map(|a| a.abs()).fold(0.0, f64::max);
                // Measured: cond(V) 1.7e2 / 2.8e3 (cutting, N = 16 / 64), ~1e2 interrupted.
                assert!(m.condition < 1e5, "N {n} {phase:?}: cond {}", m.condition);
                assert!(err < 1e-11 * size, "N {n} {phase:?}: {err} of {size}");
            }
        }
    }
}
