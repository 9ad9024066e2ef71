//! The exact integrals of one surface mode over one step: the weights that make the
//! exponential collocation exact for the fast surface.
//!
//! A mode `c' = -mu c + g(z)` (in the step coordinate `z` in [0, 1], `mu = lambda H`) is
//! driven by a polynomial forcing, the Lagrange interpolant of node data. With `l_i` the
//! basis, three integrals give everything the step needs, at each target point `Z`:
//! - `e_l(Z) = int_0^Z exp(-mu (Z - s)) l_l(s) ds`: the mode's response to `l_l`;
//! - `W_i(Z) = int_0^Z l_i(z) exp(-mu z) dz`: the free transient seen by the mechanics;
//! - `Y_il(Z) = int_0^Z l_i(z) e_l(z) dz`: the forced response seen by the mechanics.
//!
//! Two evaluations, chosen by `|mu|`, both exact up to rounding:
//! - `|mu| > MU_CLOSED`: the closed forms by repeated integration by parts,
//!   `e_l = P_l(Z) - P_l(0) exp(-mu Z)` with `P_l = sum_m (-1)^m l_l^(m) / mu^(m+1)`, and
//!   likewise for `W` and `Y`. The series is finite (the basis is polynomial), and it is
//!   well conditioned only where `|mu|` is above the growth of the Lagrange derivatives,
//!   about `(n - 1)^2` per order: hence the threshold `2 (n - 1)^2` (32 for the five
//!   nodes, 50 for the six points). Measured against the panels, in units of `1/|mu|`:
//!   five nodes 2e-14 from `|mu| = 5` up, 7e-13 at 2, 2e-10 at 1; six points 3e-13 from
//!   5 up, 7e-10 at 2.
//! - otherwise: Taylor panels. [0, Z] is cut into panels on which `|mu| h <= 2`; on each
//!   the exponential, the responses and the moments are Taylor series in the local
//!   coordinate, of the order that makes the remainder `(|mu| h)^(K+1)/(K+1)!` below
//!   1e-19 (at most 30; no cancellation since the terms fall from the second on),
//!   summed exactly against the polynomial basis.
//!   At most `|mu| / 2 + 4` panels, so at most 29.

use super::basis::Lagrange;
use crate::charmat::C64;

/// Above `MU_CLOSED (n - 1)^2` the closed forms are used (see the module docs).
pub const MU_CLOSED: f64 = 2.0;

/// Largest `|mu| h` of a Taylor panel.
const PANEL: f64 = 2.0;

/// Taylor order on a panel.
const ORDER: usize = 30;

/// Maximum basis size.
pub const MAX_BASIS: usize = 6;

/// Maximum number of targets per call.
pub const MAX_TARGETS: usize = 8;

/// The integrals of one mode at some target points, for one basis of `n` points.
/// Row-major: `w[t * n + i]`, `e[t * n + l]`, `y[(t * n + i) * n + l]`.
#[derive(Debug, Clone, Default)]
pub struct ModeIntegrals {
    /// `W_i(Z_t)`.
    pub w: Vec<C64>,
    /// `e_l(Z_t)`.
    pub e: Vec<C64>,
    /// `Y_il(Z_t)`.
    pub y: Vec<C64>,
}

impl ModeIntegrals {
    /// Storage for `targets` points of a basis of `n`.
    pub fn new(targets: usize, n: usize) -> Self {
        let z = C64::new(0.0, 0.0);
        ModeIntegrals {
            w: vec![z; targets * n],
            e: vec![z; targets * n],
            y: vec![z; targets * n * n],
        }
    }
}

/// Fills `out` with the integrals of the mode `mu` for `basis` at `targets` (each in
/// [0, 1], any order, at most [`MAX_TARGETS`]).
pub fn mode_integrals(mu: C64, basis: &Lagrange, targets: &[f64], out: &mut ModeIntegrals) {
    let n = basis.len();
    let closed_from = MU_CLOSED * ((n - 1) * (n - 1)) as f64;
    if mu.norm() > closed_from {
        closed(mu, basis, targets, out);
    } else {
        panels(mu, basis, targets, out);
    }
}

/// The particular solutions of one mode for every basis function: `P_l` with
/// `P_l = sum_m (-1)^m l_l^(m) / mu^(m+1)` (so that
/// `P_l' + mu P_l = l_l`), and `Q_l = sum_m l_l^(m) / mu^(m+1)` (so that
/// `(-exp(-mu z) Q_l)' = exp(-mu z) l_l`), as complex coefficients in `z`; and the sum of
/// the magnitudes of all terms, which bounds their rounding (`abs`).
pub struct Particular {
    /// `P_l` coefficients, `pc[l][p]`.
    pub pc: [[C64; MAX_BASIS]; MAX_BASIS],
    /// `Q_l` coefficients.
    pub qc: [[C64; MAX_BASIS]; MAX_BASIS],
    /// `sum` over `l`, `m`, `p` of `|l_l^(m)|_p / |mu|^(m+1)`.
    pub abs: f64,
}

/// The particular solutions of the mode `mu` (nonzero) for `basis`.
pub fn particular(mu: C64, basis: &Lagrange) -> Particular {
    let n = basis.len();
    let zero = C64::new(0.0, 0.0);
    let mut pc = [[zero; MAX_BASIS]; MAX_BASIS];
    let mut qc = [[zero; MAX_BASIS]; MAX_BASIS];
    let mut abs = 0.0;
    let inv = C64::new(1.0, 0.0) / mu;
    let inv_abs = 1.0 / mu.norm();
    for l in 0..n {
        let mut d = [0.0; MAX_BASIS];
        d[..n].copy_from_slice(&basis.coef[l]);
        let mut scale = inv;
        let mut scale_abs = inv_abs;
        for m in 0..n {
            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
            for p in 0..n - m {
                pc[l][p] += scale * (sign * d[p]);
                qc[l][p] += scale * d[p];
                abs += scale_abs * d[p].abs();
            }
            // d <- d'
            for p in 0..n - m - 1 {
                d[p] = d[p + 1] * (p + 1) as f64;
            }
            d[n - m - 1] = 0.0;
            scale *= inv;
            scale_abs *= inv_abs;
        }
    }
    Particular { pc, qc, abs }
}

/// The closed forms (large `|mu|`).
fn closed(mu: C64, basis: &Lagrange, targets: &[f64], out: &mut ModeIntegrals) {
    let n = basis.len();
    let zero = C64::new(0.0, 0.0);
    let Particular { pc, qc, .. } = particular(mu, basis);
    // int l_i P_l as a polynomial of degree 2n - 1 (coefficient of z^(a+b+1)).
    for (t, &zt) in targets.iter().enumerate() {
        let decay = (-mu * zt).exp();
        for i in 0..n {
            let q0 = qc[i][0];
            let qz = cpoly(&qc[i][..n], zt);
            out.w[t * n + i] = q0 - decay * qz;
        }
        for l in 0..n {
            out.e[t * n + l] = cpoly(&pc[l][..n], zt) - pc[l][0] * decay;
        }
        for i in 0..n {
            let wi = out.w[t * n + i];
            for l in 0..n {
                // int_0^Z l_i P_l by 6-point Gauss-Legendre, exact for the degree
                // 2n - 2 <= 10 of the product. (The monomial product's coefficients
                // cancel to 1e-13 relative; the values at points do not.)
                let mut acc = zero;
                for (&x, &wg) in GAUSS6_X.iter().zip(&GAUSS6_W) {
                    let s = zt * x;
                    acc += cpoly(&pc[l][..n], s) * (wg * super::basis::horner(&basis.coef[i], s));
                }
                out.y[(t * n + i) * n + l] = acc * zt - pc[l][0] * wi;
            }
        }
    }
}

/// Gauss-Legendre nodes on [0, 1], 6 points.
const GAUSS6_X: [f64; 6] = [
    0.03376524289842403,
    0.16939530676686776,
    0.38069040695840156,
    0.6193095930415985,
    0.8306046932331322,
    0.9662347571015759,
];
/// Gauss-Legendre weights on [0, 1], 6 points.
const GAUSS6_W: [f64; 6] = [
    0.08566224618958514,
    0.18038078652406936,
    0.23395696728634552,
    0.23395696728634552,
    0.18038078652406936,
    0.08566224618958514,
];

/// `sum_p c[p] z^p` for complex coefficients.
pub fn cpoly(c: &[C64], z: f64) -> C64 {
    c.iter()
        .rev()
        .fold(C64::new(0.0, 0.0), |acc, &cp| acc * z + cp)
}

/// Taylor panels (small and moderate `|mu|`). One march over the targets, each panel's
/// series and moments inline: split up, the parts would pass a dozen arrays around.
fn panels(mu: C64, basis: &Lagrange, targets: &[f64], out: &mut ModeIntegrals) {
    let n = basis.len();
    let zero = C64::new(0.0, 0.0);
    // The targets in increasing order (at most MAX_TARGETS of them; no allocation).
    let mut order = [0usize; MAX_TARGETS];
    let order = &mut order[..targets.len()];
    for (i, o) in order.iter_mut().enumerate() {
        *o = i;
    }
    order.sort_unstable_by(|&a, &b| targets[a].total_cmp(&targets[b]).then(a.cmp(&b)));
    // State at the panel start a.
    let mut a = 0.0f64;
    let mut e0 = C64::new(1.0, 0.0); // exp(-mu a)
    let mut e = [zero; MAX_BASIS];
    let mut w = [zero; MAX_BASIS];
    let mut y = [[zero; MAX_BASIS]; MAX_BASIS];
    let mut ser_e0 = [zero; ORDER + 1];
    let mut ser_e = [[zero; ORDER + 1]; MAX_BASIS];
    for &t in order.iter() {
        let zt = targets[t];
        let span = zt - a;
        let count = ((mu.norm() * span / PANEL).ceil() as usize).max(1);
        let h = span / count as f64;
        let order = taylor_order(mu.norm() * h);
        for step in 0..count {
            let start = a + h * step as f64;
            // Local coefficients of each l at `start`: lc[i][q].
            let mut lc = [[0.0; MAX_BASIS]; MAX_BASIS];
            for i in 0..n {
                shift(&basis.coef[i], start, &mut lc[i][..n]);
            }
            // Series of exp(-mu s) e0 and of the responses e_l(start + s).
            ser_e0[0] = e0;
            for k in 0..order {
                ser_e0[k + 1] = ser_e0[k] * (-mu) / (k + 1) as f64;
            }
            for l in 0..n {
                ser_e[l][0] = e[l];
                for k in 0..order {
                    let f = if k < n { lc[l][k] } else { 0.0 };
                    ser_e[l][k + 1] = (ser_e[l][k] * (-mu) + f) / (k + 1) as f64;
                }
            }
            // Moments int_0^h s^p series(s) ds, p < n.
            let mut hp = [0.0; ORDER + MAX_BASIS + 2];
            hp[0] = 1.0;
            for k in 1..hp.len() {
                hp[k] = hp[k - 1] * h;
            }
            let moment = |ser: &[C64; ORDER + 1], p: usize| -> C64 {
                let mut acc = zero;
                for k in (0..=order).rev() {
                    acc += ser[k] * (hp[k + p + 1] / (k + p + 1) as f64);
                }
                acc
            };
            let mut m0 = [zero; MAX_BASIS];
            let mut me = [[zero; MAX_BASIS]; MAX_BASIS];
            for p in 0..n {
                m0[p] = moment(&ser_e0, p);
                for l in 0..n {
                    me[l][p] = moment(&ser_e[l], p);
                }
            }
            for i in 0..n {
                for p in 0..n {
                    let c = lc[i][p];
                    if c == 0.0 {
                        continue;
                    }
                    w[i] += m0[p] * c;
                    for l in 0..n {
                        y[i][l] += me[l][p] * c;
                    }
                }
            }
            for l in 0..n {
                let mut acc = zero;
                for k in (0..=order).rev() {
                    acc = acc * h + ser_e[l][k];
                }
                e[l] = acc;
            }
            // The exponential itself from exp, not from the series, so that long
            // marches do not accumulate.
            e0 = (-mu * (start + h)).exp();
        }
        a = zt;
        for i in 0..n {
            out.w[t * n + i] = w[i];
            out.e[t * n + i] = e[i];
            for l in 0..n {
                out.y[(t * n + i) * n + l] = y[i][l];
            }
        }
    }
}

/// The Taylor order of a panel with `|mu| h = x <= PANEL`: the smallest `K >= MAX_BASIS`
/// (the forcing's degree must be reached) with `x^(K+1) / (K+1)! < 1e-19`, the
/// remainder's bound per unit coefficient (the series' terms fall from the second on).
fn taylor_order(x: f64) -> usize {
    let mut term = 1.0f64;
    for k in 1..=ORDER {
        term *= x / k as f64;
        if k > MAX_BASIS && term < 1e-19 {
            return k - 1;
        }
    }
    ORDER
}

/// The coefficients of `p(start + s)` in powers of `s`.
fn shift(c: &[f64], start: f64, out: &mut [f64]) {
    out.copy_from_slice(c);
    let n = c.len();
    // Repeated synthetic division (Taylor shift).
    for k in 0..n {
        for j in (k..n - 1).rev() {
            out[j] += start * out[j + 1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::basis::lobatto;
    use super::*;

    /// The five-node basis and a six-point one (the integrals serve any basis).
    fn bases() -> (Lagrange, Lagrange, usize) {
        let six = Lagrange::new(&[0.0, 0.1727, 0.33, 0.5, 0.8273, 1.0]);
        (Lagrange::new(&lobatto()), six, 2)
    }

    /// Composite Simpson with one Richardson step (order 6) on a fine grid: a second,
    /// independent method.
    fn simpson(f: impl Fn(f64) -> C64, a: f64, b: f64, m: usize) -> C64 {
        let rule = |m: usize| {
            let h = (b - a) / (2 * m) as f64;
            let mut acc = f(a) + f(b);
            for k in 1..2 * m {
                acc += f(a + h * k as f64) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            acc * (h / 3.0)
        };
        let (coarse, fine) = (rule(m), rule(2 * m));
        (fine * 16.0 - coarse) / 15.0
    }

    fn lval(b: &Lagrange, i: usize, z: f64) -> f64 {
        super::super::basis::horner(&b.coef[i], z)
    }

    fn reference(mu: C64, b: &Lagrange, zt: f64, i: usize, l: usize) -> (C64, C64, C64) {
        let el = |z: f64| simpson(|s| (-mu * (z - s)).exp() * lval(b, l, s), 0.0, z, 300);
        let w = simpson(|z| (-mu * z).exp() * lval(b, i, z), 0.0, zt, 2000);
        let y = simpson(|z| el(z) * lval(b, i, z), 0.0, zt, 150);
        (w, el(zt), y)
    }

    #[test]
    fn mode_integrals_match_simpson_in_both_regimes() {
        let (five, _, _) = bases();
        let targets = [0.5, 1.0];
        for mu in [C64::new(0.0, 0.0), C64::new(0.7, 3.0), C64::new(2.0, -40.0)] {
            let mut out = ModeIntegrals::new(2, 5);
            mode_integrals(mu, &five, &targets, &mut out);
            for (t, &zt) in targets.iter().enumerate() {
                for (i, l) in [(0, 0), (1, 3), (4, 2)] {
                    let (w, e, y) = reference(mu, &five, zt, i, l);
                    let scale = 1.0 / (1.0 + mu.norm());
                    let ew = (out.w[t * 5 + i] - w).norm();
                    let ee = (out.e[t * 5 + l] - e).norm();
                    let ey = (out.y[(t * 5 + i) * 5 + l] - y).norm();
                    assert!(ew < 1e-9 * scale, "mu {mu}: W err {ew}");
                    assert!(ee < 1e-9 * scale, "mu {mu}: e err {ee}");
                    assert!(ey < 1e-8 * scale, "mu {mu}: Y err {ey}");
                }
            }
        }
    }

    #[test]
    fn closed_forms_and_taylor_panels_agree_across_the_threshold() {
        let (five, six, _) = bases();
        for b in [&five, &six] {
            let n = b.len();
            let targets = [0.1727, 0.33, 1.0];
            for mu in [
                C64::new(3.0, 210.0),
                C64::new(0.2, -60.0),
                C64::new(0.5, 33.0),
                C64::new(40.0, 0.0) * 6.0,
            ] {
                let mut c = ModeIntegrals::new(3, n);
                let mut p = ModeIntegrals::new(3, n);
                closed(mu, b, &targets, &mut c);
                panels(mu, b, &targets, &mut p);
                // W and e are ~ 1/mu; smaller values come from cancellation, so the
                // bound is on the natural size. The panels march over ~130 panels here
                // and carry their rounding (checked against 40-digit closed forms: the
                // closed forms are right to 1e-16, the panels to 1.3e-13 of 1/mu).
                let scale = 1.0 / mu.norm();
                for (x, y) in c.w.iter().zip(&p.w).chain(c.e.iter().zip(&p.e)) {
                    assert!((x - y).norm() < 5e-13 * scale, "{x} vs {y} at {mu}");
                }
                // Y ~ 1/mu^2 is a difference of terms ~ 1/mu: rounding of the latter.
                for (x, y) in c.y.iter().zip(&p.y) {
                    assert!((x - y).norm() < 5e-13 * scale, "{x} vs {y} at {mu}");
                }
            }
        }
    }
}
