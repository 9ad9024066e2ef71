//! Independent references shared by the model's integration tests.
#![allow(dead_code)]

use drillsweep_model::charmat::C64;
use drillsweep_model::Params;
use faer::Mat;
use std::f64::consts::PI;

/// Polynomial product (coefficients in increasing degree).
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

fn add(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    let mut c = vec![0.0; a.len().max(b.len())];
    for (i, x) in a.iter().enumerate() {
        c[i] += x;
    }
    for (i, y) in b.iter().enumerate() {
        c[i] += s * y;
    }
    c
}

fn eval(p: &[f64], l: C64) -> C64 {
    p.iter()
        .rev()
        .fold(C64::new(0.0, 0.0), |acc, &c| acc * l + c)
}

/// `(P, Q)` of `det Delta = P - Q exp(-l tau0)` as polynomials in `l`.
pub fn quasi_polynomial(p: &Params) -> (Vec<f64>, Vec<f64>) {
    let d = p.derived();
    let px = [p.ka, d.c_a, p.mass];
    let pt = [p.kt, d.c_t, p.inertia];
    let kd = d.k_torque * d.d0 / (2.0 * PI);
    let mix = add(
        &pt.iter().map(|c| c * d.k_cut).collect::<Vec<_>>(),
        &px,
        -kd,
    );
    (add(&mul(&px, &pt), &mix, 1.0), mix)
}

/// `|A(i omega)|^2` as a polynomial in `s = omega^2`.
fn modulus_squared(a: &[f64]) -> Vec<f64> {
    // A(i omega) = sum a_k i^k omega^k: real part in even k, imaginary in odd k.
    let mut re = vec![0.0; a.len().div_ceil(2)];
    let mut im = vec![0.0; a.len() / 2];
    for (k, &c) in a.iter().enumerate() {
        let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 0 {
            re[k / 2] = sign * c;
        } else {
            im[k / 2] = sign * c;
        }
    }
    // |A|^2 = re(s)^2 + s im(s)^2.
    let mut out = mul(&re, &re);
    if !im.is_empty() {
        let s_im2 = [vec![0.0], mul(&im, &im)].concat();
        out = add(&out, &s_im2, 1.0);
    }
    out
}

/// Real roots `s > 0` of a polynomial, by faer's eigenvalues of its companion matrix,
/// polished by Newton in real arithmetic.
fn positive_roots(c: &[f64]) -> Vec<f64> {
    let n = c.len() - 1;
    let lead = c[n];
    let mut m = Mat::<f64>::zeros(n, n);
    for i in 1..n {
        m[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        m[(i, n - 1)] = -c[i] / lead;
    }
    let horner = |x: f64| c.iter().rev().fold(0.0, |a, &k| a * x + k);
    let dc: Vec<f64> = (1..=n).map(|k| k as f64 * c[k]).collect();
    let dh = |x: f64| dc.iter().rev().fold(0.0, |a, &k| a * x + k);
    let mut out = Vec::new();
    for z in m.eigenvalues().expect("companion eigenvalues") {
        if z.re > 0.0 && z.im.abs() <= 1e-7 * z.re {
            let mut s = z.re;
            for _ in 0..8 {
                let d = dh(s);
                if d != 0.0 {
                    s -= horner(s) / d;
                }
            }
            out.push(s);
        }
    }
    out
}

/// The number of roots with `Re > tol` by the crossing-delay count. Crossings far
/// from `tau0` leave their roots far from the axis; for a crossing at `tau_c` within
/// 1e-6 of `tau0` the root is `i omega + (dl/dtau) (tau0 - tau_c)` to first order (the
/// implicit function theorem on `P - Q exp(-l tau)`), which decides whether its real
/// part exceeds `tol`. `None` when that real part is within 1e-12 + 1e-3 of itself of
/// 0 or of `tol`: then the count is not decidable by this reference.
pub fn crossing_count_above(p: &Params, tol: f64) -> Option<usize> {
    let (pp, qq) = quasi_polynomial(p);
    let dp: Vec<f64> = (1..pp.len()).map(|k| k as f64 * pp[k]).collect();
    let dq: Vec<f64> = (1..qq.len()).map(|k| k as f64 * qq[k]).collect();
    let f = add(&modulus_squared(&pp), &modulus_squared(&qq), -1.0);
    let df: Vec<f64> = (1..f.len()).map(|k| k as f64 * f[k]).collect();
    let tau = p.derived().tau0;
    let mut n: i64 = 0;
    for s in positive_roots(&f) {
        let slope = df.iter().rev().fold(0.0, |a, &k| a * s + k);
        let om = s.sqrt();
        let l = C64::new(0.0, om);
        // exp(-i omega tau) = P / Q.
        let ratio = eval(&pp, l) / eval(&qq, l);
        let base = (-ratio.arg()).rem_euclid(2.0 * PI);
        let period = 2.0 * PI / om;
        let first = base / om;
        let mut m = 0.0;
        loop {
            let tc = first + m * period;
            if tc > tau * (1.0 + 1e-6) {
                break;
            }
            if tc <= tau {
                n += 2 * slope.signum() as i64;
            }
            if (tc - tau).abs() <= 1e-6 * tau {
                // dl/dtau = -D_tau / D_l with D = P - Q e^{-l tau}.
                let e = C64::new(0.0, -om * tc).exp();
                let d_tau = eval(&qq, l) * e * l;
                let d_l = eval(&dp, l) - eval(&dq, l) * e + eval(&qq, l) * e * tc;
                let re = (-d_tau / d_l).re * (tau - tc);
                let unsure = |x: f64| (re - x).abs() <= 1e-12 + 1e-3 * re.abs();
                if unsure(0.0) || unsure(tol) {
                    return None;
                }
                // In the right half-plane but not right of the tolerance: not counted.
                if re > 0.0 && re <= tol {
                    n -= 2;
                }
            }
            m += 1.0;
        }
    }
    assert!(
        n >= 0,
        "a negative count: the crossing bookkeeping is broken ({n})"
    );
    Some(n as usize)
}

/// [`crossing_count_above`] with the default tolerance of the stability analysis,
/// 1e-9 1/s.
pub fn crossing_count(p: &Params) -> Option<usize> {
    crossing_count_above(p, 1e-9)
}
