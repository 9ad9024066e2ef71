//! The switched vector field of docs/model.md sections 3 and 7: one right-hand side and
//! its analytic Jacobian, for the three phases. Integration, the steady state, the Jacobian
//! and the eigenvalues all go through this module.

use crate::galerkin::Galerkin;
use crate::integrate::Observables;
use crate::params::{validate_modes, Derived, ParamError, Params};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Index of the axial displacement `x` (m, positive downward) in the state.
pub const X: usize = 0;
/// Index of the axial velocity `v = x'` (m/s).
pub const V: usize = 1;
/// Index of the twist `theta` (rad) in the frame turning with the top drive.
pub const THETA: usize = 2;
/// Index of the twist rate `w = theta'` (rad/s); the bit speed is `Omega0 + w`.
pub const W: usize = 3;
/// Index of `a1 = Lbar(1)`, the surface height under the next blade (m).
pub const A1: usize = 4;
/// Index of the first sine coefficient `b_1` (m); `b_k` sits at `B + k - 1`.
pub const B: usize = 5;

// `Model::rhs` destructures the state in this order.
const _: () = assert!(X == 0 && V == 1 && THETA == 2 && W == 3 && A1 == 4 && B == 5);

/// The components the observables chain reads directly ([`Model::observables`]).
const OBSERVED: [usize; 5] = [X, V, THETA, W, A1];

/// Which boundary condition the surface PDE has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The bit is in contact and cuts: `a0 = -x`.
    Cutting,
    /// Bit-bounce: no contact, no bit forces, `a0 = a1`.
    Interrupted,
    /// Stick (docs/model.md section 7): in contact, rotation locked by static friction,
    /// `w = -Omega0` and `w' = 0`; the axial and surface equations of the cutting phase
    /// with the bit speed 0 (no transport).
    Stick,
}

impl Phase {
    /// Short name for tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Cutting => "cutting",
            Phase::Interrupted => "interrupted",
            Phase::Stick => "stick",
        }
    }
}

/// A validated parameter set with its derived quantities and the Galerkin matrices of
/// its N: everything needed to evaluate the vector field.
#[derive(Debug, Clone)]
pub struct Model {
    /// The parameters (SI), already validated.
    pub params: Params,
    /// Derived quantities of `params`.
    pub derived: Derived,
    /// Shared Galerkin matrices of N modes.
    pub galerkin: Arc<Galerkin>,
}

impl Model {
    /// Validates `params` and pairs them with the matrices of `galerkin`.
    pub fn new(params: Params, galerkin: Arc<Galerkin>) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Model {
            derived: params.derived(),
            params,
            galerkin,
        })
    }

    /// Convenience: validates `params` and `modes` and builds fresh matrices. Sweeps
    /// should share one [`Galerkin`] per N instead.
    pub fn with_modes(params: Params, modes: usize) -> Result<Self, ParamError> {
        let n = validate_modes(modes as f64)?;
        Self::new(params, Arc::new(Galerkin::new(n)))
    }

    /// The default parameter set (NW2013, [`Params::default`]) at weight on bit `w0`
    /// (N) and top-drive speed `omega0` (rad/s), with `modes` Galerkin modes: the point
    /// of a stability chart.
    pub fn at(w0: f64, omega0: f64, modes: usize) -> Result<Self, ParamError> {
        Self::with_modes(
            Params {
                w0,
                omega0,
                ..Params::default()
            },
            modes,
        )
    }

    /// Number of Galerkin modes N.
    pub fn modes(&self) -> usize {
        self.galerkin.modes()
    }

    /// State dimension N + 4.
    pub fn dim(&self) -> usize {
        self.galerkin.dim()
    }

    /// Contact function `g_c = a1 + x` (m): the chip per blade while positive.
    #[inline]
    pub fn contact(u: &[f64]) -> f64 {
        u[A1] + u[X]
    }

    /// Bit speed `Omega0 + w` (rad/s).
    #[inline]
    pub fn bit_speed(&self, u: &[f64]) -> f64 {
        self.params.omega0 + u[W]
    }

    /// The steady cutting state of docs/model.md section 3, exact for every N:
    /// `x = v = w = 0`, `theta = phi_s`, `a1 = c0`, `b = 0`.
    pub fn steady_state_into(&self, u: &mut [f64]) {
        u.fill(0.0);
        u[THETA] = self.derived.phi_s;
        u[A1] = self.derived.c0;
    }

    /// The steady state as a new vector.
    pub fn steady_state(&self) -> Vec<f64> {
        let mut u = vec![0.0; self.dim()];
        self.steady_state_into(&mut u);
        u
    }

    /// The right-hand side `du = f_phase(u)` (SI units per second). Allocation-free.
    ///
    /// This is the one vector field of the crate: the integrator, the steady state, and
    /// (through [`Model::jacobian`], its exact derivative) the eigenvalues all use it.
    /// The surface equations `M_phase q' = r_phase` are evaluated from their structure
    /// rather than through the dense `M^-1 T`: the transport product touches only the
    /// nonzero half of `T` ([`Galerkin::transport_into`]), and the mass matrix, an
    /// arrowhead, is solved in `O(N)` ([`crate::galerkin::Arrowhead`]).
    ///
    /// On x86-64 with AVX2 it runs a copy compiled for AVX2 without FMA, which gives
    /// bit-identical results (see [`crate::integrate::Integrator::solve`]).
    ///
    /// The dispatch itself is small and always inlined (so that the stepper calls the
    /// chosen copy directly); both copies are out of line.
    #[inline(always)]
    pub fn rhs(&self, phase: Phase, u: &[f64], du: &mut [f64]) {
        self.rhs_with(crate::integrate::Wide::now(), phase, u, du);
    }

    /// [`Model::rhs`] with the choice of copy made by the caller (a run makes it once,
    /// not once per call).
    #[inline(always)]
    pub(crate) fn rhs_with(
        &self,
        wide: crate::integrate::Wide,
        phase: Phase,
        u: &[f64],
        du: &mut [f64],
    ) {
        #[cfg(target_arch = "x86_64")]
        if wide.get() {
            // SAFETY: the CPU supports AVX and AVX2 (a `Wide` that says so proves it).
            return unsafe { self.rhs_avx2(phase, u, du) };
        }
        let _ = wide;
        self.rhs_scalar(phase, u, du)
    }

    /// [`Model::rhs`] for the baseline instruction set.
    #[inline(never)]
    fn rhs_scalar(&self, phase: Phase, u: &[f64], du: &mut [f64]) {
        self.rhs_impl(phase, u, du)
    }

    /// [`Model::rhs`] compiled for AVX2 (no FMA).
    ///
    /// # Safety
    /// The CPU must support AVX and AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2")]
    unsafe fn rhs_avx2(&self, phase: Phase, u: &[f64], du: &mut [f64]) {
        self.rhs_impl(phase, u, du)
    }

    #[inline(always)]
    fn rhs_impl(&self, phase: Phase, u: &[f64], du: &mut [f64]) {
        let p = &self.params;
        let d = &self.derived;
        let g = &*self.galerkin;
        let n = g.modes();
        let (u, du) = (&u[..n + 4], &mut du[..n + 4]);
        // One length check for the five scalars (the state has N + 4 >= 5 entries).
        let &[x, v, th, w, a1, ref b @ ..] = u else {
            unreachable!("the state has N + 4 >= 5 entries")
        };
        // While stuck the bit does not turn: no transport, whatever `w` holds.
        let omega = match phase {
            Phase::Stick => 0.0,
            _ => d.blades_per_rad * (p.omega0 + w),
        };

        // The cutting field is the smooth one for every state: the chip is `a1 + x`,
        // unclipped (a negative chip lies beyond the bounce that ends the phase, and a
        // step that contains the bounce must see no kink). The stick phase has the same
        // axial forces; its torque is whatever holds the bit, so `w' = 0`.
        let (f_bit, t_bit) = match phase {
            Phase::Cutting | Phase::Stick => {
                let chip = a1 + x;
                (d.k_cut * chip + d.f_f, d.k_torque * chip + d.t_f)
            }
            Phase::Interrupted => (0.0, 0.0),
        };
        let [dx, dv, dth, dw, dq @ ..] = du else {
            unreachable!("the state has N + 4 >= 5 entries")
        };
        *dx = v;
        *dv = (p.w0 - d.c_a * (v + d.v0) - p.ka * x - f_bit) * d.inv_mass;
        *dth = w;
        *dw = match phase {
            Phase::Stick => 0.0,
            _ => (-d.c_t * (w + p.omega0) - p.kt * th - t_bit) * d.inv_inertia,
        };

        g.transport_into(omega, b, dq);
        match phase {
            Phase::Cutting | Phase::Stick => {
                // r_c = v P + (V0 - omega (a1 + x)) Q - omega T b.
                let cq = d.v0 - omega * (a1 + x);
                for ((r, &pj), &qj) in dq.iter_mut().zip(&g.load_a0).zip(&g.load_one) {
                    *r += v * pj + cq * qj;
                }
                g.arrow_cut.solve_in_place(dq);
            }
            Phase::Interrupted => {
                // r_i = V0 Q - omega T b.
                for (r, &qj) in dq.iter_mut().zip(&g.load_one) {
                    *r += d.v0 * qj;
                }
                g.arrow_int.solve_in_place(dq);
            }
        }
    }

    /// The observables chain of `phase` for [`crate::integrate::System::observables`]:
    /// the direct components `x, v, theta, w, a1` and the functionals `l_1 .. l_3` of the
    /// surface unknowns ([`Galerkin::cut_chain`], [`Galerkin::int_chain`]).
    pub fn observables(&self, phase: Phase) -> Observables<'_> {
        let g = &*self.galerkin;
        Observables {
            direct: &OBSERVED,
            start: A1,
            len: g.modes(),
            weights: match phase {
                Phase::Cutting | Phase::Stick => &g.cut_chain,
                Phase::Interrupted => &g.int_chain,
            },
        }
    }

    /// The field of [`Model::rhs`] seen through [`Model::observables`]: from the
    /// observables `o = (x, v, theta, w, a1, l_1, .., l_levels)` of a state (SI units),
    /// writes into `d` the derivatives of `x, v, theta, w, a1` and of `l_1 .. l_{levels-1}`
    /// (per second). The terms are those of `rhs`, summed in another order, and the surface
    /// rows use the dense products `M^-1 P`, `M^-1 Q` and the chain instead of the
    /// arrowhead solve, so they agree with `rhs` to rounding.
    #[inline(always)]
    pub fn observable_rhs(&self, phase: Phase, o: &[f64], levels: usize, d: &mut [f64]) {
        let p = &self.params;
        let dv = &self.derived;
        let g = &*self.galerkin;
        let (x, v, th, w, a1) = (o[0], o[1], o[2], o[3], o[4]);
        // The same field as `rhs`, grouped for a short dependency chain (this runs three
        // times in sequence on every step): constants first, then as few dependent
        // operations on the observables as the terms allow.
        let omega = match phase {
            Phase::Stick => 0.0,
            _ => dv.blades_per_rad * (p.omega0 + w),
        };
        let chip = a1 + x;
        let (f_bit, t_bit) = match phase {
            Phase::Cutting | Phase::Stick => {
                (dv.k_cut * chip + dv.f_f, dv.k_torque * chip + dv.t_f)
            }
            Phase::Interrupted => (0.0, 0.0),
        };
        let (c_v, c_w) = (p.w0 - dv.c_a * dv.v0, -dv.c_t * p.omega0);
        d[0] = v;
        d[1] = (((c_v - dv.c_a * v) - p.ka * x) - f_bit) * dv.inv_mass;
        d[2] = w;
        d[3] = match phase {
            Phase::Stick => 0.0,
            _ => (((c_w - dv.c_t * w) - p.kt * th) - t_bit) * dv.inv_inertia,
        };
        match phase {
            Phase::Cutting | Phase::Stick => {
                // l' = v (z.cp) + (V0 - omega chip)(z.cq) - omega l_next
                //    = (v (z.cp) + V0 (z.cq)) - omega (chip (z.cq) + l_next).
                let (cp, cq) = (g.cut_p[0], g.cut_q[0]);
                d[4] = (v * cp + dv.v0 * cq) - omega * (chip * cq + o[5]);
                for k in 1..levels {
                    let (cp, cq) = (g.cut_chain_p[k - 1], g.cut_chain_q[k - 1]);
                    d[4 + k] = (v * cp + dv.v0 * cq) - omega * (chip * cq + o[5 + k]);
                }
            }
            Phase::Interrupted => {
                d[4] = dv.v0 * g.int_q[0] - omega * o[5];
                for k in 1..levels {
                    d[4 + k] = dv.v0 * g.int_chain_q[k - 1] - omega * o[5 + k];
                }
            }
        }
    }

    /// The transport term of the state's surface at unit bit speed, `-T b` (m per
    /// blade sector; N values into `out`): the input of [`Model::tangent`] that depends
    /// on `u` only, computed once for many directions.
    pub fn transport_rate(&self, u: &[f64], out: &mut [f64]) {
        let n = self.galerkin.modes();
        self.galerkin
            .transport_into(1.0, &u[B..n + 4], &mut out[..n]);
    }

    /// The Jacobian applied to a direction: `out = (df_phase/du)(u) dir`, the tangent
    /// map of the variational equation (units of `dir` per second), with `rate` the
    /// [`Model::transport_rate`] of `u`. It follows the structure of [`Model::rhs`]
    /// (transport product, arrowhead solve), so it costs about one right-hand side, not
    /// the `(N + 4)^2` of the dense [`Model::jacobian`]. Allocation-free.
    pub fn tangent(&self, phase: Phase, u: &[f64], rate: &[f64], dir: &[f64], out: &mut [f64]) {
        self.tangents(phase, u, rate, dir, out);
    }

    /// [`Model::tangent`] for several directions at once: `dirs` and `out` hold them one
    /// after the other (`N + 4` values each). On x86-64 with AVX2 it runs a copy
    /// compiled for AVX2 without FMA, bit-identical to the baseline one (as
    /// [`Model::rhs`]).
    pub fn tangents(&self, phase: Phase, u: &[f64], rate: &[f64], dirs: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if crate::integrate::Wide::now().get() {
            // SAFETY: the CPU supports AVX and AVX2 (checked by `Wide::now`).
            return unsafe { self.tangents_avx2(phase, u, rate, dirs, out) };
        }
        self.tangents_impl(phase, u, rate, dirs, out)
    }

    /// [`Model::tangents`] compiled for AVX2 (no FMA).
    ///
    /// # Safety
    /// The CPU must support AVX and AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2")]
    unsafe fn tangents_avx2(
        &self,
        phase: Phase,
        u: &[f64],
        rate: &[f64],
        dirs: &[f64],
        out: &mut [f64],
    ) {
        self.tangents_impl(phase, u, rate, dirs, out)
    }

    #[inline(always)]
    fn tangents_impl(&self, phase: Phase, u: &[f64], rate: &[f64], dirs: &[f64], out: &mut [f64]) {
        let d = self.dim();
        for (dir, o) in dirs.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            self.tangent_one(phase, u, rate, dir, o);
        }
    }

    #[inline(always)]
    fn tangent_one(&self, phase: Phase, u: &[f64], rate: &[f64], dir: &[f64], out: &mut [f64]) {
        let p = &self.params;
        let d = &self.derived;
        let g = &*self.galerkin;
        let n = g.modes();
        let (x, w, a1) = (u[X], u[W], u[A1]);
        let &[ex, ev, eth, ew, ea1, ref eb @ ..] = &dir[..n + 4] else {
            unreachable!("the state has N + 4 >= 5 entries")
        };
        let stuck = phase == Phase::Stick;
        let (omega, domega) = if stuck {
            (0.0, 0.0)
        } else {
            (d.blades_per_rad * (p.omega0 + w), d.blades_per_rad * ew)
        };
        let cutting = phase != Phase::Interrupted;
        let (kc, kq) = if cutting {
            (d.k_cut, d.k_torque)
        } else {
            (0.0, 0.0)
        };
        let echip = ea1 + ex;
        let (mech, dq) = out[..n + 4].split_at_mut(4);
        mech[X] = ev;
        mech[V] = (-d.c_a * ev - p.ka * ex - kc * echip) * d.inv_mass;
        mech[THETA] = ew;
        mech[W] = if stuck {
            0.0
        } else {
            (-d.c_t * ew - p.kt * eth - kq * echip) * d.inv_inertia
        };
        // d(-omega T b) = -omega T db - domega T b: the transport is linear in omega.
        g.transport_into(omega, eb, dq);
        for (r, t) in dq.iter_mut().zip(&rate[..n]) {
            *r += domega * t;
        }
        if cutting {
            let cq = -omega * echip - domega * (a1 + x);
            for ((r, &pj), &qj) in dq.iter_mut().zip(&g.load_a0).zip(&g.load_one) {
                *r += ev * pj + cq * qj;
            }
            g.arrow_cut.solve_in_place(dq);
        } else {
            g.arrow_int.solve_in_place(dq);
        }
    }

    /// The analytic Jacobian `df_phase/du` at `u`, written through `set(row, col, value)`
    /// for every entry (zeros included), so that it can fill any dense matrix type.
    pub fn jacobian(&self, phase: Phase, u: &[f64], mut set: impl FnMut(usize, usize, f64)) {
        let p = &self.params;
        let d = &self.derived;
        let g = &*self.galerkin;
        let n = g.modes();
        let nb = n - 1;
        let dim = n + 4;
        for i in 0..dim {
            for j in 0..dim {
                set(i, j, 0.0);
            }
        }
        let (x, w, a1) = (u[X], u[W], u[A1]);
        let b = &u[B..B + nb];
        let stuck = phase == Phase::Stick;
        // While stuck omega is 0 whatever w holds, and w' = 0.
        let (omega, domega) = if stuck {
            (0.0, 0.0)
        } else {
            (d.blades_per_rad * (p.omega0 + w), d.blades_per_rad)
        };
        let cutting = phase != Phase::Interrupted;
        let (kc, kq) = if cutting {
            (d.k_cut, d.k_torque)
        } else {
            (0.0, 0.0)
        };

        set(X, V, 1.0);
        set(V, X, -(p.ka + kc) / p.mass);
        set(V, V, -d.c_a / p.mass);
        set(V, A1, -kc / p.mass);
        set(THETA, W, 1.0);
        if !stuck {
            set(W, X, -kq / p.inertia);
            set(W, THETA, -p.kt / p.inertia);
            set(W, W, -d.c_t / p.inertia);
            set(W, A1, -kq / p.inertia);
        }

        for j in 0..n {
            let r = A1 + j;
            if cutting {
                let row = &g.cut_t[j * nb..(j + 1) * nb];
                set(r, X, -omega * g.cut_q[j]);
                set(r, V, g.cut_p[j]);
                set(r, W, -domega * ((a1 + x) * g.cut_q[j] + dot(row, b)));
                set(r, A1, -omega * g.cut_q[j]);
                for k in 0..nb {
                    set(r, B + k, -omega * row[k]);
                }
            } else {
                let row = &g.int_t[j * nb..(j + 1) * nb];
                set(r, W, -domega * dot(row, b));
                for k in 0..nb {
                    set(r, B + k, -omega * row[k]);
                }
            }
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn params_strategy() -> impl Strategy<Value = Params> {
        (
            (1e5f64..2e6, 1e4f64..1e5, 100f64..3000.0, 50f64..500.0),
            (0.05f64..0.2, 1e-4f64..3e-3, 1e7f64..2e8, 1e7f64..2e8),
            (0.1f64..0.9, 0.1f64..0.9, 0.005f64..0.2, 0.005f64..0.2),
            (1u32..=12, 1.1f64..4.0, 1.5f64..20.0, 0.5f64..60.0),
        )
            .prop_map(
                |(
                    (ka, mass, kt, inertia),
                    (a, l, eps, sigma),
                    (mu, zeta, xi, kappa),
                    (n, gamma, wf, omega0),
                )| {
                    let f_f = sigma * a * l;
                    Params {
                        ka,
                        mass,
                        kt,
                        inertia,
                        a,
                        l,
                        eps,
                        sigma,
                        mu,
                        zeta,
                        xi,
                        kappa,
                        blades: n as f64,
                        gamma,
                        w0: f_f * wf,
                        omega0,
                    }
                },
            )
            // Only parameter sets with a cutting steady state (the draws with a cut
            // deeper than the bit are not inputs of the model).
            .prop_filter("a valid parameter set", |p| p.validate().is_ok())
    }

    /// The surface part of [`Model::rhs`] against an independent evaluation from the raw
    /// integrals: `M_phase q'` must reproduce `r_phase` of docs/model.md section 3, built from
    /// `mass_cut`/`mass_int`, `transport`, `load_a0` and `load_one` by plain dense
    /// products (none of the structured storage or the arrowhead solve is used), and
    /// `q'` must agree with the dense `M^-1 T` products stored for the Jacobian.
    #[test]
    fn rhs_matches_the_raw_galerkin_integrals() {
        for n in [1usize, 2, 3, 4, 5, 15, 16, 17, 31, 32, 33, 64] {
            let p = Params {
                w0: 30e3,
                omega0: 4.0,
                ..Params::default()
            };
            let m = Model::with_modes(p, n).unwrap();
            let (g, d) = (&*m.galerkin, &m.derived);
            let (dim, nb) = (m.dim(), n - 1);
            let c0 = d.c0;
            let mut u = m.steady_state();
            for (i, ui) in u.iter_mut().enumerate() {
                let s = match i {
                    THETA => 0.1,
                    V => c0 * p.omega0,
                    W => 0.3,
                    _ => c0,
                };
                *ui += 0.3 * s * ((i as f64 * 1.7).sin() + 0.3);
            }
            let (x, v, w, a1) = (u[X], u[V], u[W], u[A1]);
            let b = &u[B..];
            let turning = p.blades * (p.omega0 + w) / (2.0 * std::f64::consts::PI);
            for phase in [Phase::Cutting, Phase::Interrupted, Phase::Stick] {
                // The stick phase is the cutting one with the bit at rest (omega = 0).
                let omega = if phase == Phase::Stick { 0.0 } else { turning };
                let mut du = vec![f64::NAN; dim];
                m.rhs(phase, &u, &mut du);
                if phase == Phase::Stick {
                    assert_eq!(du[W], 0.0, "locked rotation");
                    assert_eq!(du[THETA], u[W], "the string winds at w = -Omega0");
                }
                let dq = &du[A1..];
                let (mass, tinv, qinv) = match phase {
                    Phase::Cutting | Phase::Stick => (&g.mass_cut, &g.cut_t, &g.cut_q),
                    Phase::Interrupted => (&g.mass_int, &g.int_t, &g.int_q),
                };
                for j in 0..n {
                    let tb: f64 = (0..nb).map(|k| g.transport[j * nb + k] * b[k]).sum();
                    let r = match phase {
                        Phase::Cutting | Phase::Stick => {
                            v * g.load_a0[j] - omega * ((a1 + x) * g.load_one[j] + tb)
                                + d.v0 * g.load_one[j]
                        }
                        Phase::Interrupted => -omega * tb + d.v0 * g.load_one[j],
                    };
                    let mq: f64 = (0..n).map(|i| mass[j * n + i] * dq[i]).sum();
                    let scale = d.v0 + omega * c0 * n as f64;
                    assert!(
                        (mq - r).abs() <= 1e-13 * scale,
                        "N={n} {phase:?} row {j}: M q' = {mq} vs r = {r}"
                    );
                    // The dense inverse products (used by the Jacobian) give the same q'.
                    let dense = match phase {
                        Phase::Cutting | Phase::Stick => {
                            v * g.cut_p[j] + (d.v0 - omega * (a1 + x)) * qinv[j]
                                - omega * (0..nb).map(|k| tinv[j * nb + k] * b[k]).sum::<f64>()
                        }
                        Phase::Interrupted => {
                            d.v0 * qinv[j]
                                - omega * (0..nb).map(|k| tinv[j * nb + k] * b[k]).sum::<f64>()
                        }
                    };
                    assert!(
                        (dense - dq[j]).abs() <= 1e-12 * scale,
                        "N={n} {phase:?} q'_{j}: {} vs dense {dense}",
                        dq[j]
                    );
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn steady_state_residual_is_roundoff(p in params_strategy(), n in 1usize..=64) {
            let m = Model::with_modes(p, n).unwrap();
            let u = m.steady_state();
            let mut du = vec![f64::NAN; m.dim()];
            m.rhs(Phase::Cutting, &u, &mut du);
            // Scale of each equation: the largest term that cancels in it.
            let d = &m.derived;
            let sv = p.w0 / p.mass;
            let sw = (p.kt * d.phi_s.abs()) / p.inertia;
            let sq = d.v0 * 4.0;
            prop_assert!(du[X] == 0.0 && du[THETA] == 0.0);
            prop_assert!(du[V].abs() <= 1e-13 * sv, "v' = {} (scale {})", du[V], sv);
            prop_assert!(du[W].abs() <= 1e-13 * sw, "w' = {} (scale {})", du[W], sw);
            for j in 0..n {
                prop_assert!(du[A1 + j].abs() <= 1e-12 * sq, "q'_{} = {} (scale {})", j, du[A1 + j], sq);
            }
        }

        #[test]
        fn jacobian_matches_central_differences(
            p in params_strategy(),
            n in 1usize..=24,
            seed in proptest::collection::vec(-1.0f64..1.0, 80),
            cutting in any::<bool>(),
        ) {
            let m = Model::with_modes(p, n).unwrap();
            let dim = m.dim();
            let phase = if cutting { Phase::Cutting } else { Phase::Interrupted };
            // A state near the steady state, perturbed on every component, with the
            // contact kept open (g_c > 0) so that the cutting field is smooth there.
            let mut u = m.steady_state();
            let c0 = m.derived.c0;
            let scale: Vec<f64> = (0..dim).map(|i| match i {
                X => 0.3 * c0,
                V => 0.3 * c0 * p.omega0,
                THETA => 0.5,
                W => 0.3 * p.omega0,
                _ => 0.3 * c0,
            }).collect();
            for i in 0..dim {
                u[i] += scale[i] * seed[i];
            }
            u[A1] = u[A1].max(-u[X] + 0.2 * c0);
            let mut jac = vec![0.0; dim * dim];
            m.jacobian(phase, &u, |i, j, v| jac[i * dim + j] = v);
            let (mut fp, mut fm) = (vec![0.0; dim], vec![0.0; dim]);
            // Every term of the field is at most bilinear in the state, so central
            // differences are exact up to round-off for any step: a large step keeps
            // the round-off (from terms such as W0 / M that cancel) small.
            for j in 0..dim {
                let h = 1e-3 * scale[j];
                let (mut up, mut um) = (u.clone(), u.clone());
                up[j] += h;
                um[j] -= h;
                m.rhs(phase, &up, &mut fp);
                m.rhs(phase, &um, &mut fm);
                for i in 0..dim {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let an = jac[i * dim + j];
                    // Row scale: the largest analytic entry times its column scale.
                    let row_scale: f64 = (0..dim).map(|k| (jac[i * dim + k] * scale[k]).abs()).fold(0.0, f64::max);
                    prop_assert!(
                        ((fd - an) * scale[j]).abs() <= 1e-7 * row_scale + 1e-300,
                        "J[{}][{}]: analytic {} vs FD {}", i, j, an, fd
                    );
                }
            }
        }
    }

    proptest! {
        #[test]
        fn tangent_is_the_jacobian_times_the_direction(
            p in params_strategy(),
            n in 1usize..12,
            seed in 0u64..1000,
        ) {
            let m = Model::with_modes(p, n).unwrap();
            let dim = m.dim();
            let mut r = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let mut next = || {
                r = r.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let u: Vec<f64> = (0..dim).map(|_| next()).collect();
            let dir: Vec<f64> = (0..dim).map(|_| next()).collect();
            for phase in [Phase::Cutting, Phase::Interrupted, Phase::Stick] {
                let mut jac = vec![0.0; dim * dim];
                m.jacobian(phase, &u, |i, j, v| jac[i * dim + j] = v);
                let mut rate = vec![0.0; n];
                m.transport_rate(&u, &mut rate);
                let mut out = vec![0.0; dim];
                m.tangent(phase, &u, &rate, &dir, &mut out);
                for i in 0..dim {
                    let want: f64 = (0..dim).map(|j| jac[i * dim + j] * dir[j]).sum();
                    let size: f64 = (0..dim).map(|j| (jac[i * dim + j] * dir[j]).abs()).sum();
                    prop_assert!((out[i] - want).abs() <= 1e-12 * size.max(1e-300),
                        "{phase:?} row {i}: {} vs {want}", out[i]);
                }
            }
        }
    }
}
