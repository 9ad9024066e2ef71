//! Mode shapes: where an eigenvector's weight lies (axial, torsional or the cut
//! surface), and the Galerkin state vector of an exact root's eigenfunction.

use crate::charmat::{CharMatrix, C64};
use crate::params::{Derived, Params};
use crate::stability::RootKind;
use crate::system::{Model, A1, B, THETA, V, W, X};
use faer::Mat;
use std::f64::consts::PI;

/// Labels an eigenvector by where its weight lies.
///
/// A physical mode's surface is the transport image of the bit's motion: for `e^{lt}`
/// the linearised PDE gives exactly `Lbar*(s) = -X e^{-l tau0 s} - (d0/2pi) Theta
/// (1 - e^{-l tau0 s})`. The part of the Galerkin surface that is *not* this image is
/// the surface's own weight; when it exceeds the image, the mode is `surface`.
/// Otherwise the axial (`K_a |x|^2 + M |v|^2`) and torsional (`K_t |theta|^2 + I |w|^2`)
/// energies decide. All integrals are in closed form, so this costs O(N) per root.
pub(crate) fn classify(model: &Model, vecs: &Mat<f64>, k: usize, pair: bool, l: C64) -> RootKind {
    let comp = |i: usize| -> C64 {
        if pair {
            C64::new(vecs[(i, k)], vecs[(i, k + 1)])
        } else {
            C64::new(vecs[(i, k)], 0.0)
        }
    };
    let p = &model.params;
    let n = model.modes();
    let (x, th) = (comp(X), comp(THETA));
    let e_ax = p.ka * x.norm_sqr() + p.mass * comp(V).norm_sqr();
    let e_tor = p.kt * th.norm_sqr() + p.inertia * comp(W).norm_sqr();

    // Galerkin surface: a0 (1-s) + a1 s + sum b_k sin(k pi s), a0 = -x (cutting).
    let a0 = -x;
    let a1 = comp(A1);
    // Image: D e^{alpha s} + C with alpha = -l tau0.
    let alpha = -l * model.derived.tau0;
    let c = -th * (model.derived.d0 / (2.0 * PI));
    let dd = -x - c;
    let ex = alpha.exp();
    let one = C64::new(1.0, 0.0);
    let (i0, i1) = if alpha.norm() < 1e-4 {
        (one + alpha / 2.0, C64::new(0.5, 0.0) + alpha / 3.0)
    } else {
        (
            (ex - one) / alpha,
            (ex * (alpha - one) + one) / (alpha * alpha),
        )
    };
    let two_re = 2.0 * alpha.re;
    let i_abs = if two_re.abs() < 1e-4 {
        1.0 + two_re / 2.0
    } else {
        (two_re.exp() - 1.0) / two_re
    };
    // int |G|^2, int conj(G) Lbar*, int |Lbar*|^2.
    let alpha2 = alpha * alpha;
    let mut gg = (a0.norm_sqr() + a1.norm_sqr()) / 3.0 + (a0.conj() * a1).re / 3.0;
    let mut g_img = a0.conj() * (dd * (i0 - i1) + c * 0.5) + a1.conj() * (dd * i1 + c * 0.5);
    for kk in 1..n {
        let b = comp(B + kk - 1);
        let kp = kk as f64 * PI;
        let alt = if kk % 2 == 0 { 1.0 } else { -1.0 };
        gg += 2.0 * (a0.conj() * b).re / kp - 2.0 * alt * (a1.conj() * b).re / kp;
        gg += b.norm_sqr() / 2.0;
        // int_0^1 sin(k pi s) e^{alpha s} ds, with the division done as one real one.
        let z = alpha2 + kp * kp;
        let s_k = (one - ex * alt) * z.conj() * (kp / z.norm_sqr());
        g_img += b.conj() * (dd * s_k + c * ((1.0 - alt) / kp));
    }
    let img = dd.norm_sqr() * i_abs + 2.0 * (c.conj() * dd * i0).re + c.norm_sqr();
    let own = (gg - 2.0 * g_img.re + img).max(0.0);
    if !(own.is_finite() && img.is_finite()) || own > img {
        RootKind::Surface
    } else if e_ax >= e_tor {
        RootKind::Axial
    } else {
        RootKind::Torsional
    }
}

/// The kind of an exact root from its null vector: axial when
/// `(K_a + M |l|^2) |X|^2 >= (K_t + I |l|^2) |Theta|^2`, else torsional.
pub fn exact_kind(cm: &CharMatrix, l: C64) -> RootKind {
    let (ax, tor) = cm.null_energies(l);
    if ax >= tor {
        RootKind::Axial
    } else {
        RootKind::Torsional
    }
}

/// The Galerkin state of the exact eigenfunction of a root `l` of `det Delta`, written
/// as real and imaginary parts into `re` and `im` (length N + 4): `x = X`, `v = l X`,
/// `theta = Theta`, `w = l Theta` from the null vector, and the cut surface
/// `Lbar*(s) = -X e^{-l tau0 s} - (d0 / 2 pi) Theta (1 - e^{-l tau0 s})` (the transport
/// image of the bit's motion, as in the surface label of a Galerkin mode) as `a0 = -x`, `a1 = Lbar*(1)` and the
/// sine coefficients `b_k = 2 int_0^1 (Lbar* - a0 (1 - s) - a1 s) sin(k pi s) ds`, in
/// closed form. Scaled to unit 2-norm.
pub fn exact_eigenvector(
    params: &Params,
    derived: &Derived,
    modes: usize,
    l: C64,
    re: &mut [f64],
    im: &mut [f64],
) {
    let cm = CharMatrix::from_params(params, derived);
    let (x, th) = cm.null_vector(l);
    let lead = derived.d0 / (2.0 * PI);
    let alpha = -l * derived.tau0;
    let ex = alpha.exp();
    let one = C64::new(1.0, 0.0);
    // Lbar* = D e^{alpha s} + C.
    let c = -th * lead;
    let d = -x - c;
    let a0 = -x;
    let a1 = d * ex + c;
    let n = modes;
    let mut put = |i: usize, z: C64| {
        re[i] = z.re;
        im[i] = z.im;
    };
    put(X, x);
    put(V, l * x);
    put(THETA, th);
    put(W, l * th);
    put(A1, a1);
    let alpha2 = alpha * alpha;
    for k in 1..n {
        let kp = k as f64 * PI;
        let alt = if k % 2 == 0 { 1.0 } else { -1.0 };
        let z = alpha2 + kp * kp;
        let s_k = (one - ex * alt) * z.conj() * (kp / z.norm_sqr());
        // int (1-s) sin = 1/(k pi), int s sin = -alt/(k pi), int sin = (1-alt)/(k pi).
        let proj = d * s_k + c * ((1.0 - alt) / kp) - a0 * (1.0 / kp) + a1 * (alt / kp);
        put(B + k - 1, proj * 2.0);
    }
    let norm = re
        .iter()
        .zip(im.iter())
        .map(|(a, b)| a * a + b * b)
        .sum::<f64>()
        .sqrt();
    if norm > 0.0 && norm.is_finite() {
        for v in re.iter_mut().chain(im.iter_mut()) {
            *v /= norm;
        }
    }
}
