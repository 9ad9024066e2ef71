//! Galerkin projection of the cut-surface transport PDE (docs/model.md section 3).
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
    /// The nonzero half of `T`, in register tiles for [`Galerkin::transport_into`].
    /// `T_jk = 0` when `j + k` is even (for `j >= 1` by parity of the integrand about
    /// `s = 1/2`; for `j = 0` since `T_0k ~ 1 - (-1)^k`), so an even row only meets the
    /// odd columns and an odd row the even ones. Tile `t` covers the rows
    /// `j = 2 TILE t .. 2 TILE (t + 1)` (zero padded past N); within it, for each column
    /// pair `p` (`k = 2p + 1` and `k = 2p + 2`, the latter zero past N - 1) come TILE
    /// entries `T_{2 TILE t + 2i, 2p+1}` then TILE entries `T_{2 TILE t + 2i + 1, 2p+2}`
    /// (-). Length `tiles * pairs * 2 * TILE`.
    pub transport_tiles: Vec<f64>,
    /// Number of column pairs per tile, `ceil((N - 1) / 2)`.
    pub tile_pairs: usize,
    /// Number of row tiles, `ceil(N / (2 TILE))`.
    pub tiles: usize,
    /// The arrowhead form of `M_c` (first row and column dense, diagonal 1/2 below).
    pub arrow_cut: Arrowhead,
    /// The arrowhead form of `M_i`.
    pub arrow_int: Arrowhead,
    /// The observables chain of the cutting phase ([`crate::integrate::Observables`]):
    /// [`CHAIN_LEVELS`] functionals over `q = (a1, b)`, row-major (N each), `z_1 = (0,
    /// C^T e_0)` and `z_{k+1} = (0, C^T z_k)` with `C = M_c^-1 T` (-; entry 0, the weight
    /// of `a1`, is 0). Then `l_k(q') = v (z_k.cp) + (V0 - omega g)(z_k.cq) - omega
    /// l_{k+1}(q)`.
    pub cut_chain: Vec<f64>,
    /// `z_k . cut_p` for the cutting chain (-).
    pub cut_chain_p: [f64; CHAIN_LEVELS],
    /// `z_k . cut_q` for the cutting chain (-).
    pub cut_chain_q: [f64; CHAIN_LEVELS],
    /// The chain of the interrupted phase, with `C = M_i^-1 T`: `l_k(q') = V0 (z_k.iq) -
    /// omega l_{k+1}(q)`.
    pub int_chain: Vec<f64>,
    /// `z_k . int_q` for the interrupted chain (-).
    pub int_chain_q: [f64; CHAIN_LEVELS],
}

/// Functionals of the observables chain per phase (the three sequential extra stages of
/// 8(5,3) need three).
pub const CHAIN_LEVELS: usize = 3;

/// The chain `z_1 .. z_L` of `c` (N x (N-1), row-major): see [`Galerkin::cut_chain`].
fn chain(c: &[f64], n: usize) -> Vec<f64> {
    let nb = n - 1;
    let mut out = vec![0.0; CHAIN_LEVELS * n];
    let mut z = vec![0.0; n];
    z[0] = 1.0;
    for k in 0..CHAIN_LEVELS {
        let mut next = vec![0.0; n];
        for i in 0..n {
            for m in 0..nb {
                next[1 + m] += z[i] * c[i * nb + m];
            }
        }
        out[k * n..(k + 1) * n].copy_from_slice(&next);
        z = next;
    }
    out
}

/// `z_k . v` for every functional of `chain`.
fn chain_dot(chain: &[f64], v: &[f64]) -> [f64; CHAIN_LEVELS] {
    let n = v.len();
    std::array::from_fn(|k| (0..n).map(|i| chain[k * n + i] * v[i]).sum())
}

/// Rows of one parity per register tile of the structured transport product: a tile
/// holds `2 TILE` consecutive rows, whose sixteen f64 accumulators fill eight of the
/// sixteen SSE2 registers, and N = 16 is exactly one tile with no padding.
pub const TILE: usize = 8;

/// A mass matrix of arrowhead shape, `[[m00, r^T], [c, D]]` with `D = I / 2` (exact
/// for both phases: the sines are orthogonal with norm 1/2), prepared for an `O(N)`
/// solve by eliminating the border (the Schur complement of `D` is a scalar).
///
/// The solve of `M y = f` is `y_0 = schur_inv (f_0 - sum_k r2_k f_k)`,
/// `y_k = 2 f_k - c2_k y_0` for `k >= 1`; index 0 of `r2` and `c2` is 0.
#[derive(Debug, Clone)]
pub struct Arrowhead {
    /// `r_k / D_kk = 2 r_k` (N, entry 0 unused and 0) (-).
    pub r2: Vec<f64>,
    /// `c_k / D_kk = 2 c_k` (N, entry 0 unused and 0) (-).
    pub c2: Vec<f64>,
    /// `1 / (m00 - sum_k r_k c_k / D_kk)` (-). The complement tends to 0 like
    /// `2 / (pi^2 N)` (the border nearly completes the sine series of `s`), so `M` has
    /// condition ~N; the sum costs ~N ulp of it, far below the tolerances of any use.
    pub schur_inv: f64,
}

impl Arrowhead {
    /// Extracts the border of the dense `n x n` row-major `m`, whose block below the
    /// first row and column must be `I / 2` (checked in debug builds).
    fn new(m: &[f64], n: usize) -> Self {
        let mut r2 = vec![0.0; n];
        let mut c2 = vec![0.0; n];
        let mut schur = m[0];
        for k in 1..n {
            for i in 1..n {
                debug_assert_eq!(m[k * n + i], if i == k { 0.5 } else { 0.0 });
            }
            r2[k] = 2.0 * m[k];
            c2[k] = 2.0 * m[k * n];
            schur -= m[k] * c2[k];
        }
        Arrowhead {
            r2,
            c2,
            schur_inv: 1.0 / schur,
        }
    }

    /// Overwrites `f` (length N) with `M^-1 f`. Allocation-free, `O(N)`.
    // Always inlined: `Model::rhs` has an AVX2 copy, and only code inlined into it is
    // compiled for AVX2 (an out-of-line call would run the baseline SSE2 code).
    #[inline(always)]
    pub fn solve_in_place(&self, f: &mut [f64]) {
        let n = f.len();
        let (r2, c2) = (&self.r2[..n], &self.c2[..n]);
        // Four partial sums (lane l takes k = l mod 4) break the serial dependency of
        // one accumulator and vectorise; the order is fixed, so the result is
        // deterministic. Entry 0 of r2 is 0 and adds an exact zero.
        let mut acc = [0.0f64; 4];
        let (fc, rc) = (f.chunks_exact(4), r2.chunks_exact(4));
        let (f_tail, r_tail) = (fc.remainder(), rc.remainder());
        for (fk, rk) in fc.zip(rc) {
            for l in 0..4 {
                acc[l] += rk[l] * fk[l];
            }
        }
        for (l, (fk, rk)) in f_tail.iter().zip(r_tail).enumerate() {
            acc[l] += rk * fk;
        }
        let y0 = self.schur_inv * (f[0] - ((acc[0] + acc[1]) + (acc[2] + acc[3])));
        f[0] = y0;
        for (fk, &ck) in f[1..].iter_mut().zip(&c2[1..]) {
            *fk = 2.0 * *fk - ck * y0;
        }
    }
}

/// `(-1)^k` for an integer k.
fn alt(k: usize) -> f64 {
    if k.is_multiple_of(2) {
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
        let tile_pairs = nb.div_ceil(2);
        let tiles = n.div_ceil(2 * TILE);
        let mut transport_tiles = vec![0.0; tiles * tile_pairs * 2 * TILE];
        for t in 0..tiles {
            for p in 0..tile_pairs {
                let at = (t * tile_pairs + p) * 2 * TILE;
                for i in 0..TILE {
                    let (je, jo) = (2 * TILE * t + 2 * i, 2 * TILE * t + 2 * i + 1);
                    let (ko, ke) = (2 * p + 1, 2 * p + 2);
                    if je < n {
                        transport_tiles[at + i] = transport_entry(je, ko);
                    }
                    if jo < n && ke <= nb {
                        transport_tiles[at + TILE + i] = transport_entry(jo, ke);
                    }
                }
            }
        }
        let arrow_cut = Arrowhead::new(&mass_cut, n);
        let arrow_int = Arrowhead::new(&mass_int, n);
        let cut_chain = chain(&cut_t, n);
        let int_chain = chain(&int_t, n);
        Galerkin {
            cut_chain_p: chain_dot(&cut_chain, &cut_p),
            cut_chain_q: chain_dot(&cut_chain, &cut_q),
            int_chain_q: chain_dot(&int_chain, &int_q),
            cut_chain,
            int_chain,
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
            transport_tiles,
            tile_pairs,
            tiles,
            arrow_cut,
            arrow_int,
        }
    }

    /// `out = -omega T b` (m/s): the transport term of the surface equations before
    /// the mass solve, with `b = (b_1 .. b_{N-1})` (m) and `omega` (1/s); writes N
    /// entries.
    ///
    /// Only the nonzero half of `T` is touched, in tiles of `2 TILE` rows held in
    /// registers (see [`Galerkin::transport_tiles`]): per column pair, one broadcast of
    /// `b_{2p+1}` and of `b_{2p+2}` and a vectorised multiply-add over each parity, with
    /// one load per stored entry. Each row is summed in the order of k, as a dense
    /// product would. Allocation-free.
    // Always inlined, for the AVX2 copy of `Model::rhs` (see `Arrowhead::solve_in_place`).
    #[inline(always)]
    pub fn transport_into(&self, omega: f64, b: &[f64], out: &mut [f64]) {
        let n = self.n;
        let nb = n - 1;
        let (b, out) = (&b[..nb], &mut out[..n]);
        let width = self.tile_pairs * 2 * TILE;
        if width == 0 {
            // N = 1: no sine modes, no transport term.
            out.fill(0.0);
            return;
        }
        for (t, blk) in self.transport_tiles.chunks_exact(width).enumerate() {
            let mut ae = [0.0f64; TILE];
            let mut ao = [0.0f64; TILE];
            let full = nb / 2;
            for (col, bp) in blk.chunks_exact(2 * TILE).zip(b.chunks_exact(2)) {
                let (ce, co) = col.split_at(TILE);
                let (b_odd, b_even) = (bp[0], bp[1]);
                for i in 0..TILE {
                    ae[i] += ce[i] * b_odd;
                    ao[i] += co[i] * b_even;
                }
            }
            // An odd N - 1 leaves k = N - 1 (odd) without its even partner.
            if nb % 2 == 1 {
                let col = &blk[full * 2 * TILE..full * 2 * TILE + TILE];
                let b_odd = b[nb - 1];
                for i in 0..TILE {
                    ae[i] += col[i] * b_odd;
                }
            }
            let j0 = 2 * TILE * t;
            if j0 + 2 * TILE <= n {
                let o = &mut out[j0..j0 + 2 * TILE];
                for i in 0..TILE {
                    o[2 * i] = -omega * ae[i];
                    o[2 * i + 1] = -omega * ao[i];
                }
            } else {
                for i in 0..TILE {
                    let j = j0 + 2 * i;
                    if j < n {
                        out[j] = -omega * ae[i];
                    }
                    if j + 1 < n {
                        out[j + 1] = -omega * ao[i];
                    }
                }
            }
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
