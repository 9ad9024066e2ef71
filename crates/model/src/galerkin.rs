//! Galerkin projection of the cut-surface transport PDE (MODEL.md section 3).
//!
//! The surface on one blade sector, `s = n phi / (2 pi)` in [0, 1], is
//! `Lbar(s) = a0 (1 - s) + a1 s + sum_{k=1}^{N-1} b_k sin(k pi s)`. The unknowns are
//! `q = (a1, b_1 .. b_{N-1})`, with trial and test functions `psi_1 = s`,
//! `psi_{k+1} = sin(k pi s)`. Projecting `Lbar_t + omega Lbar_s - V0 = 0` onto the
//! test functions gives `M_phase q' = r_phase`, with
//!
//! - cutting (`a0 = -x`, `a0' = -v`): `M_c q' = v P - omega ((a1 + x) Q + T b) + V0 Q`
//! - interrupted (`a0 = a1`):          `M_i q' = -omega T b + V0 Q`,
//!   where `M_i = M_c + P e_1^T` (the `a0 = a1` part joins the first column).
//!
//! with `P_j = int (1-s) psi_j`, `Q_j = int psi_j`, `T_jk = int psi_j k pi cos(k pi s)`.
//! All integrals are in closed form below and depend on N alone, so one [`Galerkin`]
//! per N serves every parameter set and every thread.

use std::f64::consts::PI;

/// The Galerkin matrices for one number of modes N, built once and shared read-only.
///
/// Matrices are dense, row-major, with rows indexed by the test function and columns by
/// the unknown. Besides the raw integrals, the products with the inverse mass matrices
/// are stored, since the right-hand side only ever needs `M^-1 r`.
#[derive(Debug, Clone)]
pub struct Galerkin {
    n: usize,
    /// `M_c` (N x N): `int psi_j psi_i`.
    pub mass_cut: Vec<f64>,
    /// `M_i` (N x N): `M_c` plus `P` added to the first column.
    pub mass_int: Vec<f64>,
    /// `T` (N x (N-1)): `int psi_j k pi cos(k pi s)`, the projection of `d/ds sin(k pi s)`.
    pub transport: Vec<f64>,
    /// `P` (N): `int (1 - s) psi_j`, the load of `a0`.
    pub load_a0: Vec<f64>,
    /// `Q` (N): `int psi_j`, the load of a constant.
    pub load_one: Vec<f64>,
    /// `M_c^-1 P` (N).
    pub cut_p: Vec<f64>,
    /// `M_c^-1 Q` (N).
    pub cut_q: Vec<f64>,
    /// `M_c^-1 T` (N x (N-1)), row-major.
    pub cut_t: Vec<f64>,
    /// `M_i^-1 Q` (N).
    pub int_q: Vec<f64>,
    /// `M_i^-1 T` (N x (N-1)), row-major.
    pub int_t: Vec<f64>,
}

/// `(-1)^k` for an integer k.
fn alt(k: usize) -> f64 {
    if k % 2 == 0 {
        1.0
    } else {
        -1.0
    }
}

/// `int_0^1 psi_j psi_i ds` (0-based: index 0 is `s`, index k is `sin(k pi s)`).
pub fn mass_entry(j: usize, i: usize) -> f64 {
    match (j, i) {
        (0, 0) => 1.0 / 3.0,
        (0, k) | (k, 0) => -alt(k) / (k as f64 * PI),
        (j, i) if j == i => 0.5,
        _ => 0.0,
    }
}

/// `int_0^1 psi_j (1 - s) ds`.
pub fn load_a0_entry(j: usize) -> f64 {
    if j == 0 {
        1.0 / 6.0
    } else {
        1.0 / (j as f64 * PI)
    }
}

/// `int_0^1 psi_j ds`.
pub fn load_one_entry(j: usize) -> f64 {
    if j == 0 {
        0.5
    } else {
        (1.0 - alt(j)) / (j as f64 * PI)
    }
}

/// `int_0^1 psi_j d/ds sin(k pi s) ds` for k >= 1.
pub fn transport_entry(j: usize, k: usize) -> f64 {
    debug_assert!(k >= 1);
    if j == 0 {
        -(1.0 - alt(k)) / (k as f64 * PI)
    } else if (j + k) % 2 == 1 {
        let (jf, kf) = (j as f64, k as f64);
        2.0 * jf * kf / (jf * jf - kf * kf)
    } else {
        0.0
    }
}

impl Galerkin {
    /// Builds every matrix for `n >= 1` modes (state dimension `n + 4`).
    ///
    /// # Panics
    /// If `n == 0`; callers validate `modes` first (see [`crate::params::validate_modes`]).
    pub fn new(n: usize) -> Self {
        assert!(n >= 1, "Galerkin needs at least one mode");
        let nb = n - 1;
        let mut mass_cut = vec![0.0; n * n];
        let mut mass_int = vec![0.0; n * n];
        let mut transport = vec![0.0; n * nb];
        let load_a0: Vec<f64> = (0..n).map(load_a0_entry).collect();
        let load_one: Vec<f64> = (0..n).map(load_one_entry).collect();
        for j in 0..n {
            for i in 0..n {
                mass_cut[j * n + i] = mass_entry(j, i);
                mass_int[j * n + i] = mass_entry(j, i) + if i == 0 { load_a0[j] } else { 0.0 };
            }
            for k in 1..n {
                transport[j * nb + (k - 1)] = transport_entry(j, k);
            }
        }
        let inv_c = invert(&mass_cut, n);
        let inv_i = invert(&mass_int, n);
        let cut_p = matmul(&inv_c, &load_a0, n, n, 1);
        let cut_q = matmul(&inv_c, &load_one, n, n, 1);
        let cut_t = matmul(&inv_c, &transport, n, n, nb);
        let int_q = matmul(&inv_i, &load_one, n, n, 1);
        let int_t = matmul(&inv_i, &transport, n, n, nb);
        Galerkin {
            n,
            mass_cut,
            mass_int,
            transport,
            load_a0,
            load_one,
            cut_p,
            cut_q,
            cut_t,
            int_q,
            int_t,
        }
    }

    /// Number of modes N.
    pub fn modes(&self) -> usize {
        self.n
    }

    /// State dimension `N + 4`.
    pub fn dim(&self) -> usize {
        self.n + 4
    }
}

/// Row-major `(r x k) * (k x c)`.
fn matmul(a: &[f64], b: &[f64], r: usize, k: usize, c: usize) -> Vec<f64> {
    let mut out = vec![0.0; r * c];
    for i in 0..r {
        for l in 0..k {
            let ail = a[i * k + l];
            for j in 0..c {
                out[i * c + j] += ail * b[l * c + j];
            }
        }
    }
    out
}

/// Inverse of a small, well-conditioned dense matrix by Gauss-Jordan with partial
/// pivoting. Runs once per N, so clarity beats speed here.
fn invert(a: &[f64], n: usize) -> Vec<f64> {
    let w = 2 * n;
    let mut m = vec![0.0; n * w];
    for i in 0..n {
        m[i * w..i * w + n].copy_from_slice(&a[i * n..i * n + n]);
        m[i * w + n + i] = 1.0;
    }
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&x, &y| m[x * w + col].abs().total_cmp(&m[y * w + col].abs()))
            .unwrap_or(col);
        if piv != col {
            for j in 0..w {
                m.swap(col * w + j, piv * w + j);
            }
        }
        let d = m[col * w + col];
        for j in 0..w {
            m[col * w + j] /= d;
        }
        for r in 0..n {
            if r != col {
                let f = m[r * w + col];
                if f != 0.0 {
                    for j in 0..w {
                        m[r * w + j] -= f * m[col * w + j];
                    }
                }
            }
        }
    }
    let mut inv = vec![0.0; n * n];
    for i in 0..n {
        inv[i * n..i * n + n].copy_from_slice(&m[i * w + n..i * w + w]);
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauss-Legendre nodes and weights on [-1, 1] by Newton on P_m.
    fn gauss_legendre(m: usize) -> Vec<(f64, f64)> {
        (0..m)
            .map(|i| {
                let mut x = (PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
                let mut dp = 0.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=m {
                        let kf = k as f64;
                        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                        p0 = p1;
                        p1 = p2;
                    }
                    dp = m as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-16 {
                        break;
                    }
                }
                (x, 2.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    }

    /// Composite Gauss-Legendre on [0, 1]: 64 panels of 16 points integrate the
    /// products of sines up to sin(63 pi s) to round-off.
    fn quad(f: impl Fn(f64) -> f64) -> f64 {
        let gl = gauss_legendre(16);
        let panels = 64;
        let h = 1.0 / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            let a = p as f64 * h;
            for &(x, wt) in &gl {
                sum += wt * 0.5 * h * f(a + 0.5 * h * (x + 1.0));
            }
        }
        sum
    }

    fn psi(j: usize, s: f64) -> f64 {
        if j == 0 {
            s
        } else {
            (j as f64 * PI * s).sin()
        }
    }

    #[test]
    fn integrals_match_quadrature_up_to_64_modes() {
        let n = 64;
        for j in 0..n {
            let q = quad(|s| psi(j, s) * (1.0 - s));
            assert!((q - load_a0_entry(j)).abs() < 1e-13, "P_{j}");
            let q = quad(|s| psi(j, s));
            assert!((q - load_one_entry(j)).abs() < 1e-13, "Q_{j}");
            for i in 0..n {
                let q = quad(|s| psi(j, s) * psi(i, s));
                assert!((q - mass_entry(j, i)).abs() < 1e-13, "M_{j}{i}");
            }
            for k in 1..n {
                let kf = k as f64 * PI;
                let q = quad(|s| psi(j, s) * kf * (kf * s).cos());
                assert!(
                    (q - transport_entry(j, k)).abs() < 1e-12,
                    "T_{j}{k}: {q} vs {}",
                    transport_entry(j, k)
                );
            }
        }
    }

    #[test]
    fn stored_products_invert_the_mass_matrices() {
        for n in [1, 2, 3, 8, 17, 64] {
            let g = Galerkin::new(n);
            let back = matmul(&g.mass_cut, &g.cut_q, n, n, 1);
            let back_i = matmul(&g.mass_int, &g.int_q, n, n, 1);
            let back_t = matmul(&g.mass_int, &g.int_t, n, n, n - 1);
            for j in 0..n {
                assert!((back[j] - g.load_one[j]).abs() < 1e-12);
                assert!((back_i[j] - g.load_one[j]).abs() < 1e-12);
                for k in 0..n - 1 {
                    assert!((back_t[j * (n - 1) + k] - g.transport[j * (n - 1) + k]).abs() < 1e-11);
                }
            }
        }
    }
}
