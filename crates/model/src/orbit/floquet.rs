//! Floquet multipliers of a periodic orbit from its monodromy matrix.

use crate::charmat::C64;
use crate::stability::evd_params;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Col, Mat, Par};

/// The multipliers of an orbit: the trivial one (nearest 1) apart.
#[derive(Debug, Clone, PartialEq)]
pub struct Multipliers {
    /// The multiplier nearest 1 (the phase direction); exactly 1 for an exact orbit.
    pub trivial: C64,
    /// The others, largest modulus first.
    pub others: Vec<C64>,
}

/// The eigenvalues of `a` (sequential faer), or `None` if its iteration fails or `a`
/// is not finite.
pub fn eigenvalues(a: &Mat<f64>) -> Option<Vec<C64>> {
    let d = a.nrows();
    if !(0..d).all(|i| (0..d).all(|j| a[(i, j)].is_finite())) {
        return None;
    }
    let (mut re, mut im) = (Col::<f64>::zeros(d), Col::<f64>::zeros(d));
    let req = evd::evd_scratch::<f64>(
        d,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        Par::Seq,
        evd_params(),
    );
    let mut mem = MemBuffer::new(req);
    evd::evd_real(
        a.as_ref(),
        re.as_diagonal_mut(),
        im.as_diagonal_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut mem),
        evd_params(),
    )
    .ok()?;
    Some((0..d).map(|k| C64::new(re[k], im[k])).collect())
}

impl Multipliers {
    /// The multipliers of the column-major `d x d` monodromy matrix `m`, or `None` if
    /// the eigenvalue iteration fails or `m` is not finite.
    pub fn of(m: &[f64], d: usize) -> Option<Self> {
        let mut all = eigenvalues(&Mat::from_fn(d, d, |i, j| m[j * d + i]))?;
        let one = C64::new(1.0, 0.0);
        let k = (0..d).min_by(|&a, &b| (all[a] - one).norm().total_cmp(&(all[b] - one).norm()))?;
        let trivial = all.remove(k);
        all.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        Some(Multipliers {
            trivial,
            others: all,
        })
    }

    /// `|trivial - 1|` (-).
    pub fn trivial_error(&self) -> f64 {
        (self.trivial - C64::new(1.0, 0.0)).norm()
    }

    /// At a fold, where 1 is a double multiplier with a Jordan block, each computed
    /// one is off by the square root of the matrix's error, but their mean keeps the
    /// block's trace: `|mean - 1|` of the trivial multiplier and the other one nearest
    /// 1 (-).
    pub fn fold_trivial_error(&self) -> f64 {
        let one = C64::new(1.0, 0.0);
        self.others
            .iter()
            .min_by(|a, b| (*a - one).norm().total_cmp(&(*b - one).norm()))
            .map_or(self.trivial_error(), |m| {
                ((m + self.trivial) * 0.5 - one).norm()
            })
    }

    /// Largest nontrivial modulus (0 when there is none).
    pub fn max_modulus(&self) -> f64 {
        self.others.first().map_or(0.0, |m| m.norm())
    }

    /// Nontrivial multipliers outside the unit circle.
    pub fn n_unstable(&self) -> u32 {
        self.others.iter().filter(|m| m.norm() > 1.0).count() as u32
    }

    /// Outside the unit circle by class: (real > 1, real < -1, complex).
    pub fn unstable_classes(&self) -> (u32, u32, u32) {
        let mut c = (0, 0, 0);
        for m in self.others.iter().filter(|m| m.norm() > 1.0) {
            if m.im != 0.0 {
                c.2 += 1;
            } else if m.re > 0.0 {
                c.0 += 1;
            } else {
                c.1 += 1;
            }
        }
        c
    }

    /// `|mu| - 1` of the largest real negative multiplier (or -1 if there is none): it
    /// changes sign at a period doubling.
    pub fn period_doubling_test(&self) -> f64 {
        self.others
            .iter()
            .filter(|m| m.im == 0.0 && m.re < 0.0)
            .map(|m| m.norm() - 1.0)
            .fold(-1.0, f64::max)
    }

    /// `|mu| - 1` of the largest complex multiplier (or -1 if there is none): it
    /// changes sign at a torus bifurcation.
    pub fn torus_test(&self) -> f64 {
        self.others
            .iter()
            .filter(|m| m.im != 0.0)
            .map(|m| m.norm() - 1.0)
            .fold(-1.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multipliers_of_a_known_matrix() {
        // Block diagonal: 1 (trivial), a rotation by 0.3 scaled by 1.2, and -0.5.
        let (c, s) = (0.3f64.cos() * 1.2, 0.3f64.sin() * 1.2);
        let rows = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, c, -s, 0.0],
            [0.0, s, c, 0.0],
            [0.0, 0.0, 0.0, -0.5],
        ];
        let m: Vec<f64> = (0..16).map(|k| rows[k % 4][k / 4]).collect();
        let f = Multipliers::of(&m, 4).unwrap();
        assert!((f.trivial - C64::new(1.0, 0.0)).norm() < 1e-14);
        assert!((f.max_modulus() - 1.2).abs() < 1e-14);
        assert_eq!(f.n_unstable(), 2);
        assert_eq!(f.unstable_classes(), (0, 0, 2));
        assert!((f.torus_test() - 0.2).abs() < 1e-14);
        assert!((f.period_doubling_test() + 0.5).abs() < 1e-14);
    }
}
