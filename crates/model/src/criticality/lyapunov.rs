//! The first Lyapunov coefficient of an n-dimensional ODE `u' = f(u)` at a Hopf
//! equilibrium, by Kuznetsov's invariant formula (*Elements of Applied Bifurcation
//! Theory*, 3rd ed., eq. (3.20) of sec. 3.5, restated in sec. 5.4):
//!
//! ```text
//! A q = i w q,   A^T p = -i w p,   <p, q> = 1,   <q, q> = 1,   <p, q> = conj(p)^T q,
//! h11 = A^-1 B(q, qbar),   h20 = (2 i w I - A)^-1 B(q, q),
//! l1  = Re[ <p, C(q, q, qbar)> - 2 <p, B(q, h11)> + <p, B(qbar, h20)> ] / (2 w),
//! ```
//!
//! where `A = Df(u0)`, `B(p, q) = D^2 f(u0)[p, q]` and `C(p, q, r) = D^3 f(u0)[p, q, r]`,
//! both extended complex-*bilinearly* (no conjugation inside `B` and `C`). The solves
//! are unprojected: with `B(q, q)` and `B(q, qbar)` projected off `q`, `qbar` (the
//! centre-manifold coefficients proper) the bracket would lack the term
//! `Re(i g20 g11) / (2 w^2)` of `l1 = Re(i g20 g11 + w g21) / (2 w^2)`; the unprojected
//! solves supply it, which is what makes (3.20) one formula. The centre manifold is
//! `u = u0 + z q + conj(z q) + (1/2)(w20 z^2 + conj(w20 z^2)) + w11 |z|^2 + O(|z|^3)`
//! with `w20 = h20`, `w11 = -h11` (their parts along `q`, `qbar` left by the
//! unprojected solves only reparametrise `z` at second order).
//!
//! With these normalisations the normal form is `z' = (mu + i w) z + c1 z |z|^2 +
//! O(|z|^4)` with `Re c1 = w l1`, so a cycle has `|z|^2 = -mu / (w l1)`.
//!
//! The eigenvectors come from inverse iteration with one complex LU of `A - sigma I`
//! (`sigma` a hair off the eigenvalue, so that an exactly singular `A - lambda I`
//! still factors): its solves give `q`, its adjoint solves `p`, since
//! `(A - sigma I)^H p = 0` is `A^T p = conj(sigma) p`.

use crate::charmat::C64;
use faer::linalg::solvers::Solve;
use faer::{Col, Mat};
use serde::{Deserialize, Serialize};

/// The quadratic form `B(p, q)` (complex-bilinear), written into `out`.
pub type Bilinear<'a> = &'a dyn Fn(&[C64], &[C64], &mut [C64]);
/// The cubic form `C(p, q, r)` (complex-trilinear), written into `out`.
pub type Trilinear<'a> = &'a dyn Fn(&[C64], &[C64], &[C64], &mut [C64]);

/// Why the coefficient could not be computed; a value, never a panic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LyapunovFailure {
    /// A solve gave a non-finite vector: `A` or `2 i w I - A` is singular (a zero
    /// eigenvalue or a 1:2 resonance), or the eigenvalue is not simple.
    SingularSolve,
    /// Inverse iteration did not reach an eigenvector: its residual
    /// `|A q - lambda q| / |A|_F` stayed above [`EIGENVECTOR_TOL`].
    EigenvectorNotConverged,
    /// `<p, q>` vanished or the result is not finite.
    NotFinite,
}

/// Largest accepted eigenvector residual `|A q - lambda q| / (|A|_F |q|)` (-): inverse
/// iteration reaches round-off (~1e-15) in two steps unless the eigenvalue is defective
/// or the shift is no eigenvalue at all.
pub const EIGENVECTOR_TOL: f64 = 1e-10;

/// Work counters of one evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinearAlgebraWork {
    /// Complex LU factorisations (dimension n each).
    pub factorizations: u32,
    /// Solves with one right-hand side.
    pub solves: u32,
}

/// The right and left eigenvectors of a simple eigenvalue, normalised as in the
/// module docs (`<q, q> = 1`, its largest component real and positive; `<p, q> = 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct EigenPair {
    /// The eigenvalue `lambda` (1/s).
    pub lambda: C64,
    /// `A q = lambda q`.
    pub q: Vec<C64>,
    /// `A^T p = conj(lambda) p`.
    pub p: Vec<C64>,
    /// `max` of the relative residuals of `q` and `p` (-).
    pub residual: f64,
}

/// The coefficient and its parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Lyapunov {
    /// The eigenvectors used (`lambda = i w` up to the caller's accuracy).
    pub pair: EigenPair,
    /// `w = Im lambda` (rad/s).
    pub omega: f64,
    /// First Lyapunov coefficient `l1` (1/s per squared unit of `z`, see the module docs).
    pub l1: f64,
    /// The size of the terms that add up to `l1`:
    /// `(|<p, C>| + 2 |<p, B(q, h11)>| + |<p, B(qbar, h20)>|) / (2 w)`, same unit as `l1`.
    /// `|l1| / term_scale` is how far the cancellation among them went.
    pub term_scale: f64,
    /// The three complex terms `<p, C(q,q,qbar)>`, `-2 <p, B(q, h11)>`,
    /// `<p, B(qbar, h20)>`.
    pub terms: [C64; 3],
    /// `w11 = -A^-1 B(q, qbar)`, the `|z|^2` coefficient of the centre manifold.
    pub w11: Vec<C64>,
    /// `w20 = (2 i w I - A)^-1 B(q, q)`: the manifold's `z^2` term is `(1/2) w20 z^2`.
    pub w20: Vec<C64>,
}

/// `<a, b> = conj(a)^T b`.
pub fn inner(a: &[C64], b: &[C64]) -> C64 {
    a.iter().zip(b).map(|(x, y)| x.conj() * y).sum()
}

fn norm(a: &[C64]) -> f64 {
    a.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

fn finite(a: &[C64]) -> bool {
    a.iter().all(|z| z.re.is_finite() && z.im.is_finite())
}

/// `|A|_F` (1/s).
pub fn frobenius(a: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

/// `|A x - lambda x| / (|A|_F |x|)`, with `A` (real) or `A^T` when `transpose`.
fn residual(a: &Mat<f64>, lambda: C64, x: &[C64], transpose: bool) -> f64 {
    let n = a.nrows();
    let mut r = 0.0;
    for i in 0..n {
        let mut s = -lambda * x[i];
        for (j, xj) in x.iter().enumerate() {
            let aij = if transpose { a[(j, i)] } else { a[(i, j)] };
            s += xj * aij;
        }
        r += s.norm_sqr();
    }
    r.sqrt() / (frobenius(a).max(f64::MIN_POSITIVE) * norm(x).max(f64::MIN_POSITIVE))
}

/// `s I - A` or `A - s I` as a complex matrix.
fn shifted(a: &Mat<f64>, s: C64, minus_a: bool) -> Mat<C64> {
    let n = a.nrows();
    Mat::from_fn(n, n, |i, j| {
        let d = if i == j { s } else { C64::new(0.0, 0.0) };
        if minus_a {
            d - a[(i, j)]
        } else {
            C64::new(a[(i, j)], 0.0) - d
        }
    })
}

fn solve(lu: &impl Solve<C64>, b: &[C64], adjoint: bool, work: &mut LinearAlgebraWork) -> Vec<C64> {
    let mut x = Col::from_fn(b.len(), |i| b[i]);
    if adjoint {
        lu.solve_adjoint_in_place(x.as_mat_mut());
    } else {
        lu.solve_in_place(x.as_mat_mut());
    }
    work.solves += 1;
    (0..b.len()).map(|i| x[i]).collect()
}

fn normalised(mut x: Vec<C64>) -> Vec<C64> {
    let n = norm(&x);
    for z in &mut x {
        *z /= n;
    }
    x
}

/// Right and left eigenvectors of the simple eigenvalue `lambda` of the real matrix `a`
/// (square, `lambda` accurate to round-off, e.g. from an eigenvalue solver).
///
/// Inverse iteration, two steps from a fixed start, with the shift
/// `sigma = lambda + 1e-12 |A|_F (1 + i)`: exactly at `lambda` the LU may meet an
/// exact zero pivot (it does for `[[0, -w], [w, 0]]`); the offset changes the vectors
/// by `(1e-12 |A|_F / gap)^2` per step, below round-off after two steps.
pub fn eigenpair(
    a: &Mat<f64>,
    lambda: C64,
    work: &mut LinearAlgebraWork,
) -> Result<EigenPair, LyapunovFailure> {
    let n = a.nrows();
    let scale = frobenius(a).max(lambda.norm()).max(f64::MIN_POSITIVE);
    let sigma = lambda + C64::new(1.0, 1.0) * (1e-12 * scale);
    let lu = shifted(a, sigma, false).partial_piv_lu();
    work.factorizations += 1;
    // A start with no special structure, so that it is not orthogonal to the vector.
    let start: Vec<C64> = (0..n)
        .map(|k| {
            C64::new(
                1.0 + 0.5 * (1.3 * k as f64 + 0.7).sin(),
                0.3 * (0.9 * k as f64).cos(),
            )
        })
        .collect();
    let iterate = |adjoint: bool, work: &mut LinearAlgebraWork| {
        let mut x = start.clone();
        for _ in 0..2 {
            x = solve(&lu, &x, adjoint, work);
            if !finite(&x) || norm(&x) == 0.0 {
                return Err(LyapunovFailure::SingularSolve);
            }
            x = normalised(x);
        }
        Ok(x)
    };
    let mut q = iterate(false, work)?;
    let mut p = iterate(true, work)?;
    let res = residual(a, lambda, &q, false).max(residual(a, lambda.conj(), &p, true));
    if !(res <= EIGENVECTOR_TOL) {
        return Err(LyapunovFailure::EigenvectorNotConverged);
    }
    // Phase: the largest component of q real and positive (a fixed, reproducible choice;
    // nothing below depends on it).
    let big = q
        .iter()
        .copied()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))
        .unwrap_or(C64::new(1.0, 0.0));
    let rot = big.conj() / big.norm();
    for z in &mut q {
        *z *= rot;
    }
    let pq = inner(&p, &q);
    if !(pq.norm() > 0.0 && pq.re.is_finite() && pq.im.is_finite()) {
        return Err(LyapunovFailure::NotFinite);
    }
    // <p / conj(pq), q> = <p, q> / pq = 1.
    let s = pq.conj();
    for z in &mut p {
        *z /= s;
    }
    Ok(EigenPair {
        lambda,
        q,
        p,
        residual: res,
    })
}

/// The first Lyapunov coefficient at an equilibrium with Jacobian `a` and the simple
/// eigenvalue `lambda` (`Re lambda = 0` up to the caller's accuracy, `Im lambda > 0`),
/// with quadratic form `b` and optional cubic form `c` (see the module docs).
pub fn first_lyapunov(
    a: &Mat<f64>,
    lambda: C64,
    b: Bilinear<'_>,
    c: Option<Trilinear<'_>>,
    work: &mut LinearAlgebraWork,
) -> Result<Lyapunov, LyapunovFailure> {
    let pair = eigenpair(a, lambda, work)?;
    first_lyapunov_with(a, pair, b, c, work)
}

/// As [`first_lyapunov`], from eigenvectors already at hand (normalised as
/// [`eigenpair`] returns them).
pub fn first_lyapunov_with(
    a: &Mat<f64>,
    pair: EigenPair,
    b: Bilinear<'_>,
    c: Option<Trilinear<'_>>,
    work: &mut LinearAlgebraWork,
) -> Result<Lyapunov, LyapunovFailure> {
    let n = a.nrows();
    let omega = pair.lambda.im;
    let (q, p) = (&pair.q, &pair.p);
    let qbar: Vec<C64> = q.iter().map(|z| z.conj()).collect();
    let mut tmp = vec![C64::new(0.0, 0.0); n];

    let t1 = match c {
        Some(c) => {
            c(q, q, &qbar, &mut tmp);
            inner(p, &tmp)
        }
        None => C64::new(0.0, 0.0),
    };
    // h11 = A^-1 B(q, qbar).
    b(q, &qbar, &mut tmp);
    let lu_a = shifted(a, C64::new(0.0, 0.0), false).partial_piv_lu();
    work.factorizations += 1;
    let h11 = solve(&lu_a, &tmp, false, work);
    // h20 = (2 i w I - A)^-1 B(q, q).
    b(q, q, &mut tmp);
    let lu_2 = shifted(a, C64::new(0.0, 2.0 * omega), true).partial_piv_lu();
    work.factorizations += 1;
    let h20 = solve(&lu_2, &tmp, false, work);
    if !finite(&h11) || !finite(&h20) {
        return Err(LyapunovFailure::SingularSolve);
    }
    b(q, &h11, &mut tmp);
    let t2 = inner(p, &tmp) * -2.0;
    b(&qbar, &h20, &mut tmp);
    let t3 = inner(p, &tmp);
    let l1 = (t1 + t2 + t3).re / (2.0 * omega);
    let term_scale = (t1.norm() + t2.norm() + t3.norm()) / (2.0 * omega.abs());
    if !(l1.is_finite() && term_scale.is_finite()) {
        return Err(LyapunovFailure::NotFinite);
    }
    Ok(Lyapunov {
        pair,
        omega,
        l1,
        term_scale,
        terms: [t1, t2, t3],
        w11: h11.iter().map(|z| -z).collect(),
        w20: h20,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A planar field `x' = -w y + f(x, y)`, `y' = w x + g(x, y)` with
    /// `f = f20 x^2 + f11 x y + f02 y^2 + f30 x^3 + f21 x^2 y + f12 x y^2 + f03 y^3`
    /// and `g` alike: `[f20, f11, f02, f30, f21, f12, f03]`.
    #[derive(Debug, Clone, Copy)]
    struct Planar {
        w: f64,
        f: [f64; 7],
        g: [f64; 7],
    }

    impl Planar {
        /// Guckenheimer & Holmes (1983), eq. (3.4.11): `r' = a r^3` in the polar form
        /// of the normal form, from the partial derivatives at 0.
        fn gh_a(&self) -> f64 {
            let (f, g, w) = (&self.f, &self.g, self.w);
            let (fxx, fxy, fyy) = (2.0 * f[0], f[1], 2.0 * f[2]);
            let (gxx, gxy, gyy) = (2.0 * g[0], g[1], 2.0 * g[2]);
            let (fxxx, fxyy) = (6.0 * f[3], 2.0 * f[5]);
            let (gxxy, gyyy) = (2.0 * g[4], 6.0 * g[6]);
            (fxxx + fxyy + gxxy + gyyy) / 16.0
                + (fxy * (fxx + fyy) - gxy * (gxx + gyy) - fxx * gxx + fyy * gyy) / (16.0 * w)
        }
    }

    /// `D^2 h [p, q]` of the quadratic part `h20 x^2 + h11 x y + h02 y^2`.
    fn quad2(h: &[f64], p: &[C64], q: &[C64]) -> C64 {
        p[0] * q[0] * (2.0 * h[0]) + (p[0] * q[1] + p[1] * q[0]) * h[1] + p[1] * q[1] * (2.0 * h[2])
    }

    /// `D^3 h [p, q, r]` of the cubic part `h30 x^3 + h21 x^2 y + h12 x y^2 + h03 y^3`.
    fn cube3(h: &[f64], p: &[C64], q: &[C64], r: &[C64]) -> C64 {
        let (p0, p1, q0, q1, r0, r1) = (p[0], p[1], q[0], q[1], r[0], r[1]);
        p0 * q0 * r0 * (6.0 * h[3])
            + (p0 * q0 * r1 + p0 * q1 * r0 + p1 * q0 * r0) * (2.0 * h[4])
            + (p0 * q1 * r1 + p1 * q0 * r1 + p1 * q1 * r0) * (2.0 * h[5])
            + p1 * q1 * r1 * (6.0 * h[6])
    }

    /// Converts Guckenheimer-Holmes' `a` into Kuznetsov's `l1`. Here
    /// `q = (1, -i)/sqrt 2` (`A q = i w q`, `<q, q> = 1`), so `x + i y = sqrt 2 z` and
    /// the polar radius is `r = sqrt 2 |z|`. The normal form `|z|' = Re c1 |z|^3 =
    /// w l1 |z|^3` becomes `r' = (w l1 / 2) r^3`, hence `a = w l1 / 2`.
    fn l1_from_gh(a: f64, w: f64) -> f64 {
        2.0 * a / w
    }

    fn planar_l1(s: &Planar) -> Lyapunov {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => -s.w,
            (1, 0) => s.w,
            _ => 0.0,
        });
        let b = |p: &[C64], q: &[C64], out: &mut [C64]| {
            out[0] = quad2(&s.f, p, q);
            out[1] = quad2(&s.g, p, q);
        };
        let c = |p: &[C64], q: &[C64], r: &[C64], out: &mut [C64]| {
            out[0] = cube3(&s.f, p, q, r);
            out[1] = cube3(&s.g, p, q, r);
        };
        let mut work = LinearAlgebraWork::default();
        first_lyapunov(&a, C64::new(0.0, s.w), &b, Some(&c), &mut work).unwrap()
    }

    #[test]
    fn cubic_normal_form_has_its_textbook_coefficient() {
        // x' = -w y - x (x^2 + y^2), y' = w x - y (x^2 + y^2): r' = -r^3, so a = -1 and,
        // with z = (x + i y)/sqrt 2, z' = i w z - 2 |z|^2 z: c1 = -2, l1 = -2 / w.
        let w = 1.7;
        let s = Planar {
            w,
            f: [0.0, 0.0, 0.0, -1.0, 0.0, -1.0, 0.0],
            g: [0.0, 0.0, 0.0, 0.0, -1.0, 0.0, -1.0],
        };
        assert_eq!(s.gh_a(), -1.0);
        let l = planar_l1(&s);
        assert!((l.l1 - -2.0 / w).abs() < 1e-14, "{}", l.l1);
        // q = (1, -i)/sqrt 2 up to its phase.
        let inv2 = std::f64::consts::FRAC_1_SQRT_2;
        let q = &l.pair.q;
        assert!((q[0].norm() - inv2).abs() < 1e-14 && (q[1].norm() - inv2).abs() < 1e-14);
        assert!((q[1] / q[0] - C64::new(0.0, -1.0)).norm() < 1e-14);
        assert!((inner(&l.pair.p, &l.pair.q) - 1.0).norm() < 1e-14);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn planar_l1_matches_the_guckenheimer_holmes_formula(
            w in 0.1f64..10.0,
            f in proptest::array::uniform7(-3.0f64..3.0),
            g in proptest::array::uniform7(-3.0f64..3.0),
        ) {
            let s = Planar { w, f, g };
            let l = planar_l1(&s);
            let want = l1_from_gh(s.gh_a(), w);
            // The terms are O(|coefficients|^2 / w^2) and are summed to round-off.
            prop_assert!(
                (l.l1 - want).abs() <= 1e-12 * (l.term_scale + want.abs()),
                "l1 {} vs GH {}", l.l1, want
            );
        }
    }

    /// The planar system of `s`, embedded in 3-D with a stable direction `z' = -k z +
    /// h(x, y)` (h quadratic) that feeds back quadratically through `x' += e1 x z`,
    /// `y' += e2 y z`, and then rotated by the orthogonal `r` (`u = R v`), so that the
    /// Jacobian is full. Returns `(A, B, C)` in the rotated coordinates.
    struct Embedded {
        s: Planar,
        k: f64,
        h: [f64; 3],
        e: [f64; 2],
        r: [[f64; 3]; 3],
    }

    impl Embedded {
        /// The field in the unrotated coordinates `(x, y, z)`: second and third
        /// derivatives applied to `p, q (, r)`.
        fn b_raw(&self, p: &[C64], q: &[C64]) -> [C64; 3] {
            let [e1, e2] = self.e;
            [
                quad2(&self.s.f, p, q) + (p[0] * q[2] + p[2] * q[0]) * e1,
                quad2(&self.s.g, p, q) + (p[1] * q[2] + p[2] * q[1]) * e2,
                quad2(&self.h, p, q),
            ]
        }

        fn c_raw(&self, p: &[C64], q: &[C64], r: &[C64]) -> [C64; 3] {
            [
                cube3(&self.s.f, p, q, r),
                cube3(&self.s.g, p, q, r),
                C64::new(0.0, 0.0),
            ]
        }

        fn rot(&self, v: &[C64], transpose: bool) -> [C64; 3] {
            let mut out = [C64::new(0.0, 0.0); 3];
            for (i, o) in out.iter_mut().enumerate() {
                for (j, vj) in v.iter().enumerate() {
                    let rij = if transpose {
                        self.r[j][i]
                    } else {
                        self.r[i][j]
                    };
                    *o += vj * rij;
                }
            }
            out
        }

        fn l1(&self) -> Lyapunov {
            let (w, k) = (self.s.w, self.k);
            let raw = [[0.0, -w, 0.0], [w, 0.0, 0.0], [0.0, 0.0, -k]];
            // A = R A_raw R^T.
            let a = Mat::from_fn(3, 3, |i, j| {
                let mut s = 0.0;
                for m in 0..3 {
                    for n in 0..3 {
                        s += self.r[i][m] * raw[m][n] * self.r[j][n];
                    }
                }
                s
            });
            // f(u) = R f_raw(R^T u): D^2 f [p, q] = R B_raw(R^T p, R^T q).
            let b = |p: &[C64], q: &[C64], out: &mut [C64]| {
                let v = self.b_raw(&self.rot(p, true), &self.rot(q, true));
                out.copy_from_slice(&self.rot(&v, false));
            };
            let c = |p: &[C64], q: &[C64], r: &[C64], out: &mut [C64]| {
                let v = self.c_raw(&self.rot(p, true), &self.rot(q, true), &self.rot(r, true));
                out.copy_from_slice(&self.rot(&v, false));
            };
            let mut work = LinearAlgebraWork::default();
            first_lyapunov(&a, C64::new(0.0, w), &b, Some(&c), &mut work).unwrap()
        }

        /// The reference: reduce to the centre manifold `z = Z(x, y) = z20 x^2 +
        /// z11 x y + z02 y^2` (to second order, which is all that reaches the cubic
        /// terms) and apply the planar formula. `Z` solves the invariance equation
        /// `Z_x (-w y) + Z_y (w x) = -k Z + h(x, y)` order by order:
        /// `x^2: w z11 = -k z20 + h20`, `x y: 2 w (z02 - z20) = -k z11 + h11`,
        /// `y^2: -w z11 = -k z02 + h02`. On the manifold the couplings add the cubic
        /// terms `e1 x Z` to `f` and `e2 y Z` to `g`.
        fn centre_manifold_l1(&self) -> f64 {
            let (w, k, h) = (self.s.w, self.k, self.h);
            // Unknowns (z20, z11, z02).
            let rows = [[k, w, 0.0], [-2.0 * w, k, 2.0 * w], [0.0, -w, k]];
            let m = Mat::from_fn(3, 3, |i, j| rows[i][j]);
            let z = m.partial_piv_lu().solve(Col::from_fn(3, |i| h[i]));
            let (z20, z11, z02) = (z[0], z[1], z[2]);
            let [e1, e2] = self.e;
            let mut red = self.s;
            // e1 x Z = e1 (z20 x^3 + z11 x^2 y + z02 x y^2).
            red.f[3] += e1 * z20;
            red.f[4] += e1 * z11;
            red.f[5] += e1 * z02;
            // e2 y Z = e2 (z20 x^2 y + z11 x y^2 + z02 y^3).
            red.g[4] += e2 * z20;
            red.g[5] += e2 * z11;
            red.g[6] += e2 * z02;
            l1_from_gh(red.gh_a(), w)
        }
    }

    /// A rotation from three angles (z-y-x).
    fn rotation(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
        let (sa, ca, sb, cb, sc, cc) = (a.sin(), a.cos(), b.sin(), b.cos(), c.sin(), c.cos());
        [
            [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
            [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
            [-sb, cb * sc, cb * cc],
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn embedded_l1_matches_the_centre_manifold_reduction(
            w in 0.3f64..5.0,
            k in 0.2f64..5.0,
            f in proptest::array::uniform7(-2.0f64..2.0),
            g in proptest::array::uniform7(-2.0f64..2.0),
            h in proptest::array::uniform3(-2.0f64..2.0),
            e in proptest::array::uniform2(-2.0f64..2.0),
            ang in proptest::array::uniform3(-3.0f64..3.0),
        ) {
            let sys = Embedded { s: Planar { w, f, g }, k, h, e, r: rotation(ang[0], ang[1], ang[2]) };
            let l = sys.l1();
            let want = sys.centre_manifold_l1();
            prop_assert!(
                (l.l1 - want).abs() <= 1e-11 * (l.term_scale + want.abs()),
                "l1 {} vs centre manifold {}", l.l1, want
            );
        }
    }

    #[test]
    fn eigenpair_satisfies_its_normalisation() {
        // A non-normal 4 x 4 with the pair +/- 2i and two stable real eigenvalues.
        let raw = [
            [0.0, -2.0, 0.5, 0.1],
            [2.0, 0.0, -0.3, 0.7],
            [0.0, 0.0, -1.0, 3.0],
            [0.0, 0.0, 0.0, -0.5],
        ];
        let a = Mat::from_fn(4, 4, |i, j| raw[i][j]);
        let mut work = LinearAlgebraWork::default();
        let e = eigenpair(&a, C64::new(0.0, 2.0), &mut work).unwrap();
        assert!(e.residual < 1e-14, "{}", e.residual);
        assert!((inner(&e.q, &e.q) - 1.0).norm() < 1e-14);
        assert!((inner(&e.p, &e.q) - 1.0).norm() < 1e-14);
        // A^T p = -2i p.
        for i in 0..4 {
            let s: C64 = (0..4).map(|j| e.p[j] * raw[j][i]).sum();
            assert!((s - e.p[i] * C64::new(0.0, -2.0)).norm() < 1e-13);
        }
        assert_eq!(work.factorizations, 1);
        assert_eq!(work.solves, 4);
        // No eigenvalue at 3i: the residual test refuses it.
        let no = eigenpair(&a, C64::new(0.0, 3.0), &mut work);
        assert_eq!(no.unwrap_err(), LyapunovFailure::EigenvectorNotConverged);
    }
}
