//! The exact characteristic matrix of the linearised state-dependent delay equation
//! (docs/model.md section 4), its determinant, and Newton's method on it.
//!
//! With `E(l) = 1 - exp(-l tau0)`:
//!
//! ```text
//! Delta(l) = [ M l^2 + C_a l + K_a + k_c E      -k_c (d0 / 2pi) E          ]
//!            [ k_q E                            I l^2 + C_t l + K_t - k_q (d0 / 2pi) E ]
//! ```
//!
//! where `k_c = zeta eps a n` and `k_q = eps a^2 n / 2`. This 2 x 2 matrix acts on the
//! amplitudes `(X, Theta)`; the first-order 4 x 4 form in `(x, v, theta, w)` has the
//! same roots (its determinant is `det Delta / (M I)`), so the 2 x 2 form is used.

use crate::system::Model;
use std::f64::consts::PI;

/// Complex double: faer's `c64`, which is `num_complex::Complex<f64>`.
pub type C64 = faer::c64;

/// A 2 x 2 complex matrix, row-major: `m[row][col]`.
pub type Mat2 = [[C64; 2]; 2];

/// The coefficients of `Delta(l)` for one parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CharMatrix {
    mass: f64,
    c_a: f64,
    ka: f64,
    inertia: f64,
    c_t: f64,
    kt: f64,
    tau0: f64,
    k_cut: f64,
    k_torque: f64,
    /// `d0 / (2 pi)` (m/rad): chip change per radian of twist change.
    lead: f64,
}

/// How a Newton polish on `det Delta` ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOutcome {
    /// Last iterate (1/s).
    pub root: C64,
    /// Number of Newton steps taken.
    pub iterations: u32,
    /// Whether the step fell below the tolerance.
    pub converged: bool,
    /// `|det Delta(root)|` relative to the sum of the magnitudes of its terms.
    pub residual: f64,
}

impl CharMatrix {
    /// The characteristic matrix of `model`'s parameters (it does not depend on N).
    pub fn new(model: &Model) -> Self {
        Self::from_params(&model.params, &model.derived)
    }

    /// The characteristic matrix of parameters `p` with derived quantities `d`
    /// (`d = p.derived()`; `p` should be valid).
    pub fn from_params(p: &crate::params::Params, d: &crate::params::Derived) -> Self {
        CharMatrix {
            mass: p.mass,
            c_a: d.c_a,
            ka: p.ka,
            inertia: p.inertia,
            c_t: d.c_t,
            kt: p.kt,
            tau0: d.tau0,
            k_cut: d.k_cut,
            k_torque: d.k_torque,
            lead: d.d0 / (2.0 * PI),
        }
    }

    /// Blade-passing delay `tau0` (s).
    pub fn tau0(&self) -> f64 {
        self.tau0
    }

    #[inline]
    fn parts(&self, l: C64) -> Parts {
        let e_m = (-l * self.tau0).exp();
        let e = C64::new(1.0, 0.0) - e_m;
        let de = e_m * self.tau0;
        let px = (l * self.mass + self.c_a) * l + self.ka;
        let dpx = l * (2.0 * self.mass) + self.c_a;
        let pt = (l * self.inertia + self.c_t) * l + self.kt;
        let dpt = l * (2.0 * self.inertia) + self.c_t;
        Parts {
            e,
            de,
            px,
            dpx,
            pt,
            dpt,
        }
    }

    /// `Delta(l)` as a 2 x 2 complex matrix (rows: axial, torsional; columns: X, Theta).
    pub fn matrix(&self, l: C64) -> Mat2 {
        let q = self.parts(l);
        [
            [q.px + q.e * self.k_cut, -q.e * (self.k_cut * self.lead)],
            [
                q.e * self.k_torque,
                q.pt - q.e * (self.k_torque * self.lead),
            ],
        ]
    }

    /// `d det Delta(l) / d lead`, where `lead = d0 / (2 pi)` (m/rad) is the only place
    /// where the weight on bit enters (`d lead / d W0 = lead / (W0 - F_f)`).
    pub fn det_lead_derivative(&self, l: C64) -> C64 {
        let q = self.parts(l);
        -(q.e * q.px * self.k_torque)
    }

    /// `d0 / (2 pi)` (m/rad).
    pub fn lead(&self) -> f64 {
        self.lead
    }

    /// `det Delta(l)` (N^2 m / rad units; only its zeros matter).
    pub fn det(&self, l: C64) -> C64 {
        self.det_and_derivative(l).0
    }

    /// `det Delta(l)` and `d det Delta / dl`.
    ///
    /// The `E^2` terms cancel exactly (`k_c * k_q * lead` appears in both products),
    /// so `det = p_x p_t + E (k_c p_t - k_q lead p_x)`; using the cancelled form avoids
    /// a catastrophic subtraction.
    #[inline]
    pub fn det_and_derivative(&self, l: C64) -> (C64, C64) {
        let q = self.parts(l);
        let kc = self.k_cut;
        let kd = self.k_torque * self.lead;
        let mix = q.pt * kc - q.px * kd;
        let det = q.px * q.pt + q.e * mix;
        let ddet = q.dpx * q.pt + q.px * q.dpt + q.de * mix + q.e * (q.dpt * kc - q.dpx * kd);
        (det, ddet)
    }

    /// `|det Delta(l)|` divided by the sum of the magnitudes of its terms: a residual
    /// that is 0 at a root and about machine epsilon for a root found to round-off.
    pub fn relative_residual(&self, l: C64) -> f64 {
        let q = self.parts(l);
        let kc = self.k_cut;
        let kd = self.k_torque * self.lead;
        let det = q.px * q.pt + q.e * (q.pt * kc - q.px * kd);
        // Moduli without hypot: these magnitudes cannot overflow.
        let abs = |z: C64| z.norm_sqr().sqrt();
        let size = abs(q.px * q.pt) + abs(q.e * q.pt * kc) + abs(q.e * q.px * kd);
        if size > 0.0 {
            abs(det) / size
        } else {
            abs(det)
        }
    }

    /// Newton's method on `det Delta` from `l0`. Stops when the step is below
    /// `tol * max(1, |l|)`, after `max_iter` steps, or as soon as the iterate is farther
    /// than `leash` from `l0` (then it is not converged: the start was no root nearby).
    ///
    /// # Example
    /// The unstable reference root of docs/model.md section 4 (W0 = 30 kN,
    /// Omega0 = 4 rad/s): 3.586225 + 19.028099 i (1/s), found from a start 0.1 away. The
    /// characteristic matrix does not depend on N.
    /// ```
    /// use drillsweep_model::charmat::{CharMatrix, C64};
    /// use drillsweep_model::{Model, Params};
    ///
    /// let params = Params { w0: 30e3, omega0: 4.0, ..Params::default() };
    /// let cm = CharMatrix::new(&Model::with_modes(params, 4)?);
    /// let r = cm.newton(C64::new(3.5, 19.05), 1e-15, 50, 1.0);
    /// assert!(r.converged && r.residual < 1e-12, "{r:?}");
    /// assert!((r.root.re - 3.586225).abs() <= 5e-7 && (r.root.im - 19.028099).abs() <= 5e-7);
    /// assert!(cm.relative_residual(r.root) < 1e-12);
    /// # Ok::<(), drillsweep_model::ParamError>(())
    /// ```
    pub fn newton(&self, l0: C64, tol: f64, max_iter: u32, leash: f64) -> NewtonOutcome {
        let mut l = l0;
        let mut converged = false;
        let mut it = 0;
        while it < max_iter {
            let (f, df) = self.det_and_derivative(l);
            if f == C64::new(0.0, 0.0) {
                converged = true;
                break;
            }
            let step = f / df;
            if !(step.re.is_finite() && step.im.is_finite()) {
                break;
            }
            l -= step;
            it += 1;
            if (l - l0).norm() > leash {
                break;
            }
            if step.norm() <= tol * l.norm().max(1.0) {
                converged = true;
                break;
            }
        }
        NewtonOutcome {
            root: l,
            iterations: it,
            converged,
            residual: self.relative_residual(l),
        }
    }

    /// A null vector `(X, Theta)` of `Delta(l)` at a root `l`, from the row of larger
    /// norm (so that it is well defined whichever entry vanishes).
    pub fn null_vector(&self, l: C64) -> (C64, C64) {
        let m = self.matrix(l);
        let r0 = m[0][0].norm_sqr() + m[0][1].norm_sqr();
        let r1 = m[1][0].norm_sqr() + m[1][1].norm_sqr();
        let (a, b) = if r0 >= r1 {
            (m[0][0], m[0][1])
        } else {
            (m[1][0], m[1][1])
        };
        // a X + b Theta = 0.
        if a.norm() + b.norm() == 0.0 {
            (C64::new(1.0, 0.0), C64::new(0.0, 0.0))
        } else {
            (b, -a)
        }
    }
}

/// `det Delta` and its derivative at one point, with bounds of their rounding errors
/// (used by the certified root count, [`crate::count`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eval {
    /// `det Delta(l)`.
    pub f: C64,
    /// `d det Delta / dl`.
    pub df: C64,
    /// A bound of the rounding error of `f` (same units): 64 machine epsilons times
    /// the sum of the magnitudes of its terms plus `|l|` times those of `df` (the phase
    /// `l tau0` of the exponential is itself rounded, relative to `|l|`).
    pub slack_f: f64,
    /// Likewise for `df`.
    pub slack_df: f64,
}

/// The relative rounding factor of [`Eval`]'s slacks: 64 machine epsilons is
/// generous for the dozen operations of each term.
const SLACK: f64 = 64.0 * f64::EPSILON;

impl CharMatrix {
    /// `det Delta(l)`, its derivative and their rounding bounds.
    #[inline]
    pub fn eval(&self, l: C64) -> Eval {
        // exp(-l tau0) by hand: its modulus is needed too.
        let m = (-l.re * self.tau0).exp();
        let (sn, cs) = (l.im * self.tau0).sin_cos();
        let e_m = C64::new(m * cs, -m * sn);
        let e = C64::new(1.0 - e_m.re, -e_m.im);
        let px = (l * self.mass + self.c_a) * l + self.ka;
        let dpx = l * (2.0 * self.mass) + self.c_a;
        let pt = (l * self.inertia + self.c_t) * l + self.kt;
        let dpt = l * (2.0 * self.inertia) + self.c_t;
        let kc = self.k_cut;
        let kd = self.k_torque * self.lead;
        let mix = pt * kc - px * kd;
        let dmix = dpt * kc - dpx * kd;
        let f = px * pt + e * mix;
        let de = e_m * self.tau0;
        let df = dpx * pt + px * dpt + de * mix + e * dmix;
        // Magnitude bounds from |l| (cheaper than the moduli, and never smaller).
        let r = l.norm_sqr().sqrt();
        let apx = (self.mass * r + self.c_a) * r + self.ka;
        let apt = (self.inertia * r + self.c_t) * r + self.kt;
        let adpx = 2.0 * self.mass * r + self.c_a;
        let adpt = 2.0 * self.inertia * r + self.c_t;
        let ae = 1.0 + m;
        let amix = kc * apt + kd * apx;
        let admix = kc * adpt + kd * adpx;
        let size_f = apx * apt + ae * amix;
        let size_df = adpx * apt + apx * adpt + self.tau0 * m * amix + ae * admix;
        Eval {
            f,
            df,
            slack_f: SLACK * (size_f + r * size_df),
            slack_df: SLACK * size_df * (1.0 + r * self.tau0),
        }
    }

    /// The value `G(l) = (p_x p_t + mix) / mix` that `exp(-l tau0)` must take at a
    /// root (`mix = k_c p_t - k_q lead p_x`): `det Delta = mix (G - exp(-l tau0))`.
    pub fn chain_target(&self, l: C64) -> C64 {
        let px = (l * self.mass + self.c_a) * l + self.ka;
        let pt = (l * self.inertia + self.c_t) * l + self.kt;
        let mix = pt * self.k_cut - px * (self.k_torque * self.lead);
        (px * pt + mix) / mix
    }

    /// Undamped natural frequencies (rad/s): torsional `sqrt(K_t / I)`, axial
    /// `sqrt(K_a / M)`, and axial with the regenerative stiffness `k_c E` for `E = 1,
    /// 1.5, 2` (the range of `|1 - exp(-i omega tau0)|` that matters).
    pub fn natural_frequencies(&self) -> [f64; 5] {
        [
            (self.kt / self.inertia).sqrt(),
            (self.ka / self.mass).sqrt(),
            ((self.ka + self.k_cut) / self.mass).sqrt(),
            ((self.ka + 1.5 * self.k_cut) / self.mass).sqrt(),
            ((self.ka + 2.0 * self.k_cut) / self.mass).sqrt(),
        ]
    }

    /// The real root of the small-delay expansion `K_a K_t + l tau0 mix(0)` (1/s): a
    /// start for the slow real root of long delays; `None` when `mix(0) <= 0`.
    pub fn slow_real_seed(&self) -> Option<f64> {
        let mix0 = self.kt * self.k_cut - self.ka * self.k_torque * self.lead;
        (mix0 > 0.0).then(|| -self.ka * self.kt / (self.tau0 * mix0))
    }

    /// The energies `((K_a + M |l|^2) |X|^2, (K_t + I |l|^2) |Theta|^2)` of the null
    /// vector of `Delta(l)` (J per unit amplitude squared): which of axial and
    /// torsional motion a root is.
    pub fn null_energies(&self, l: C64) -> (f64, f64) {
        let (x, th) = self.null_vector(l);
        let l2 = l.norm_sqr();
        (
            (self.ka + self.mass * l2) * x.norm_sqr(),
            (self.kt + self.inertia * l2) * th.norm_sqr(),
        )
    }

    /// `exp(-s tau0)`: the bound of `|exp(-l tau0)|` for `Re l >= s`.
    #[inline]
    pub fn decay_bound(&self, s: f64) -> f64 {
        (-s * self.tau0).exp()
    }

    /// An upper bound of `|d^2 det Delta / dl^2|` over every `l` with `|l| <= r` and
    /// `Re l >= s`, from the closed form term by term:
    ///
    /// ```text
    /// f'' = p_x'' p_t + 2 p_x' p_t' + p_x p_t'' - tau0^2 e mix + 2 tau0 e mix' + E mix''
    /// ```
    ///
    /// with `e = exp(-l tau0)`, `|e| <= exp(-s tau0)`, `|E| <= 1 + exp(-s tau0)`,
    /// `|p_x| <= M r^2 + C_a r + K_a`, `|p_x'| <= 2 M r + C_a`, `p_x'' = 2 M` (likewise
    /// for `p_t`), `mix = k_c p_t - k_q lead p_x`.
    pub fn second_derivative_bound(&self, r: f64, s: f64) -> f64 {
        self.second_derivative_bound_e(r, self.decay_bound(s))
    }

    /// [`CharMatrix::second_derivative_bound`] with `eb = exp(-s tau0)` given.
    #[inline]
    pub fn second_derivative_bound_e(&self, r: f64, eb: f64) -> f64 {
        let big_e = 1.0 + eb;
        let px = (self.mass * r + self.c_a) * r + self.ka;
        let dpx = 2.0 * self.mass * r + self.c_a;
        let pt = (self.inertia * r + self.c_t) * r + self.kt;
        let dpt = 2.0 * self.inertia * r + self.c_t;
        let kd = self.k_torque * self.lead;
        let mix = self.k_cut * pt + kd * px;
        let dmix = self.k_cut * dpt + kd * dpx;
        let ddmix = 2.0 * (self.k_cut * self.inertia + kd * self.mass);
        let t = self.tau0;
        2.0 * self.mass * pt
            + 2.0 * dpx * dpt
            + 2.0 * self.inertia * px
            + eb * (t * t * mix + 2.0 * t * dmix)
            + big_e * ddmix
    }

    /// A radius `R` (1/s) such that `det Delta` has no root with `Re l >= sigma` and
    /// `|l| >= R`, with the margin `q` in (0, 1) (see [`crate::count`] for the
    /// derivation): the smallest `R` found by bisection with
    /// `(1 + exp(-sigma tau0)) (k_c / d_x(R) + k_q lead / d_t(R)) <= q`, where
    /// `d_x(r) = M r^2 - C_a r - K_a` and `d_t(r) = I r^2 - C_t r - K_t` are lower
    /// bounds of `|p_x|` and `|p_t|` at `|l| = r`, taken beyond both of their roots.
    pub fn radius_bound(&self, sigma: f64, q: f64) -> f64 {
        let big_e = 1.0 + (-sigma * self.tau0).exp();
        let kd = self.k_torque * self.lead;
        let root = |a: f64, b: f64, c: f64| (b + (b * b + 4.0 * a * c).sqrt()) / (2.0 * a);
        let r0 = root(self.mass, self.c_a, self.ka).max(root(self.inertia, self.c_t, self.kt));
        let h = |r: f64| {
            let dx = (self.mass * r - self.c_a) * r - self.ka;
            let dt = (self.inertia * r - self.c_t) * r - self.kt;
            if dx <= 0.0 || dt <= 0.0 {
                f64::INFINITY
            } else {
                big_e * (self.k_cut / dx + kd / dt)
            }
        };
        // h decreases beyond r0, from +inf to 0. Since d_x(r) < M r^2 and d_t(r) < I
        // r^2, h(r) > q at r_est = sqrt(E (k_c / M + k_q lead / I) / q): bracket from
        // there.
        let r_est = (big_e * (self.k_cut / self.mass + kd / self.inertia) / q).sqrt();
        let lo0 = r0.max(r_est);
        let (mut lo, mut hi) = (lo0, 1.25 * lo0.max(1.0));
        while !(h(hi) <= q) {
            lo = hi;
            hi *= 2.0;
            if !hi.is_finite() {
                return f64::INFINITY;
            }
        }
        // A radius 1 % too large costs 1 % more walk; bisect to that.
        while hi - lo > 1e-2 * hi {
            let mid = 0.5 * (lo + hi);
            if h(mid) <= q {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

struct Parts {
    e: C64,
    de: C64,
    px: C64,
    dpx: C64,
    pt: C64,
    dpt: C64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn cm(w0: f64, omega0: f64) -> CharMatrix {
        let p = Params {
            w0,
            omega0,
            ..Params::default()
        };
        CharMatrix::new(&Model::with_modes(p, 1).unwrap())
    }

    #[test]
    fn determinant_equals_matrix_determinant() {
        let c = cm(30e3, 9.425);
        for l in [
            C64::new(-0.05, 2.18),
            C64::new(3.0, 19.0),
            C64::new(-10.0, 100.0),
        ] {
            let d1 = c.det(l);
            let m = c.matrix(l);
            let d2 = m[0][0] * m[1][1] - m[1][0] * m[0][1];
            assert!(
                (d1 - d2).norm() <= 1e-9 * d1.norm().max(d2.norm()),
                "{d1} vs {d2}"
            );
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let c = cm(20e3, 31.416);
        let l = C64::new(-0.3, 2.0);
        let h = 1e-6;
        let fd = (c.det(l + h) - c.det(l - h)) / (2.0 * h);
        let (_, d) = c.det_and_derivative(l);
        assert!((fd - d).norm() < 1e-6 * d.norm());
    }

    #[test]
    fn newton_finds_public_reference_roots() {
        for (w0, om, re, im) in [
            (30e3, 9.425, -0.051701, 2.185860),
            (20e3, 31.416, -0.044315, 2.256036),
            (30e3, 4.0, 3.586225, 19.028099),
        ] {
            let c = cm(w0, om);
            let r = c.newton(C64::new(re, im), 1e-15, 50, 1.0);
            assert!(r.converged);
            assert!(
                (r.root.re - re).abs() < 5e-7 && (r.root.im - im).abs() < 5e-7,
                "{}",
                r.root
            );
            assert!(r.residual < 1e-13);
            let (x, th) = c.null_vector(r.root);
            let m = c.matrix(r.root);
            // |Delta (X, Theta)| and the Frobenius norm of Delta.
            let res = (0..2)
                .map(|i| (m[i][0] * x + m[i][1] * th).norm_sqr())
                .sum::<f64>()
                .sqrt();
            let m_norm = m.iter().flatten().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            assert!(res < 1e-9 * m_norm * (x.norm() + th.norm()));
        }
    }
}
