//! The collocation nodes of one exponential step and their Lagrange bases, in the step's
//! own coordinate `z` in [0, 1] (the angle swept since the step start over the step
//! length).
//!
//! The step collocates at the five Gauss-Lobatto points.

/// The five Gauss-Lobatto nodes on [0, 1]: `0, (1 - sqrt(3/7))/2, 1/2, (1 + sqrt(3/7))/2, 1`.
pub const NODES: usize = 5;

/// The Gauss-Lobatto nodes on [0, 1].
pub fn lobatto() -> [f64; NODES] {
    let d = (3.0f64 / 7.0).sqrt() / 2.0;
    [0.0, 0.5 - d, 0.5, 0.5 + d, 1.0]
}

/// A Lagrange basis on `n` distinct points of [0, 1]: `l_i(z) = sum_p coef[i][p] z^p`.
#[derive(Debug, Clone)]
pub struct Lagrange {
    /// The interpolation points.
    pub points: Vec<f64>,
    /// `coef[i][p]`: the monomial coefficients of `l_i` (degree `n - 1`).
    pub coef: Vec<Vec<f64>>,
}

impl Lagrange {
    /// The basis of `points` (distinct; at most 8 of them, so that the monomial form is
    /// well conditioned on [0, 1]).
    pub fn new(points: &[f64]) -> Self {
        let n = points.len();
        let coef = (0..n)
            .map(|i| {
                // prod_{m != i} (z - z_m) / (z_i - z_m), expanded term by term.
                let mut c = vec![0.0; n];
                c[0] = 1.0;
                let mut deg = 0;
                for (m, &zm) in points.iter().enumerate() {
                    if m == i {
                        continue;
                    }
                    let s = 1.0 / (points[i] - zm);
                    for p in (0..=deg + 1).rev() {
                        let lower = if p > 0 { c[p - 1] } else { 0.0 };
                        c[p] = (lower - zm * c[p]) * s;
                    }
                    deg += 1;
                }
                c
            })
            .collect();
        Lagrange {
            points: points.to_vec(),
            coef,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// `l_i(z)` for every `i` into `out`.
    pub fn values(&self, z: f64, out: &mut [f64]) {
        for (o, c) in out.iter_mut().zip(&self.coef) {
            *o = horner(c, z);
        }
    }

    /// `int_0^z l_i` for every `i` into `out`.
    pub fn integrals(&self, z: f64, out: &mut [f64]) {
        for (o, c) in out.iter_mut().zip(&self.coef) {
            let mut acc = 0.0;
            for (p, &cp) in c.iter().enumerate().rev() {
                acc = acc * z + cp / (p + 1) as f64;
            }
            *o = acc * z;
        }
    }
}

/// `sum_p c[p] z^p`.
pub fn horner(c: &[f64], z: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &cp| acc * z + cp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_basis_is_cardinal_and_integrates_exactly() {
        let five = Lagrange::new(&lobatto());
        for b in [&five] {
            let mut v = vec![0.0; b.len()];
            for (j, &zj) in b.points.iter().enumerate() {
                b.values(zj, &mut v);
                for (i, &vi) in v.iter().enumerate() {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((vi - want).abs() < 1e-13, "l_{i}({zj}) = {vi}");
                }
            }
            // The basis integrates z^3 exactly: sum_i z_i^3 int_0^1 l_i = 1/4.
            b.integrals(1.0, &mut v);
            let s: f64 = v.iter().zip(&b.points).map(|(w, z)| w * z.powi(3)).sum();
            assert!((s - 0.25).abs() < 1e-14);
        }
    }
}
